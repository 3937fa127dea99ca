#include "damprig/acquisition/recording_writer.hpp"

#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <regex>

#include <fmt/format.h>

#include "damprig/acquisition/channel_summary.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/version.hpp"
#include "h5_support.hpp"
#include "hdf5_layout.hpp"

namespace damprig::acquisition {

using h5::Hid;

struct RecordingWriter::Impl {
  std::filesystem::path path;
  std::string where;  // file name used in messages
  RecordingWriterOptions options;
  std::size_t n_channels = 0;
  double rate = 0.0;
  std::int64_t first_index = 0;
  std::string software_version;
  std::string start_time_utc;

  Hid file;
  Hid samples;
  Hid gaps;
  Hid counters;
  Hid blocks;
  bool open = false;
  // Set by the first failed write: the file keeps what was committed before it, and nothing
  // more is written (HDF5 cannot flush or close a file whose writes fail; another attempt
  // only repeats the failure).
  std::string broken;
  std::string broken_cause;

  // Staging buffer: one chunk of frame-major rows starting at row buffer_row0, in the file's
  // sample type (only one of the two is used), so a commit writes without conversion.
  std::vector<float> buffer32;
  std::vector<double> buffer64;
  bool f64 = false;
  std::int64_t chunk = 0;
  std::int64_t buffer_row0 = 0;
  std::int64_t buffer_rows = 0;     // rows staged in the buffer
  std::int64_t buffer_written = 0;  // of which already written to the file
  std::int64_t rows = 0;            // rows appended in total
  std::int64_t committed = 0;
  std::int64_t gaps_written = 0;
  // Block-table rows whose samples are all staged, written at the next commit.
  std::vector<hdf5::BlockRow> pending_blocks;
  std::int64_t blocks_written = 0;
  std::int64_t blocks_committed = 0;
  std::int64_t frames_lost = 0;
  std::int64_t commits = 0;
  std::int64_t syncs = 0;
  std::vector<ChannelAccumulator> stats;

  void create(const RecordingMeta& meta_in, const std::vector<ChannelInfo>& channels);
  void stage_row_nan();
  void append(const SignalBlock& block, const BlockTime* time);
  void write_pending();
  void write_blocks();
  void commit();
  void finish();
  // Runs a step that writes to the file; a failure marks the writer broken and becomes one
  // message naming the cause and what the file keeps.
  template <typename F>
  void guarded(F&& step);
  [[noreturn]] void fail_broken() const { throw StorageError(broken, broken_cause, committed); }
  void abandon() noexcept;
};

namespace {

// What an errno in HDF5's message means for a recording, in words a rig operator acts on.
std::string write_cause(const std::string& hdf5_message) {
  static const std::regex errno_re("errno = ([0-9]+)");
  std::smatch m;
  if (!std::regex_search(hdf5_message, m, errno_re)) return "the write failed";
  const int e = std::stoi(m[1].str());
  switch (e) {
    case ENOSPC:
      return "no space left on device";
    case EFBIG:
      return "the file-size limit was reached (File too large)";
    case EDQUOT:
      return "the disk quota is exceeded";
    case EIO:
      return "input/output error (the disk or its connection failed)";
    default:
      return fmt::format("{} (errno {})", std::strerror(e), e);
  }
}

}  // namespace

template <typename F>
void RecordingWriter::Impl::guarded(F&& step) {
  if (!broken.empty()) fail_broken();
  try {
    step();
  } catch (const IoError& e) {
    broken_cause = write_cause(e.what());
    broken = fmt::format(
        "{}: recording stopped: {}. The file keeps the {} frames ({:.1f} s) committed before "
        "the failure; `damprig recover {} -o RECOVERED.h5` copies them into a clean file",
        where, broken_cause, committed, static_cast<double>(committed) / rate, where);
    abandon();
    fail_broken();
  }
}

// Releases every handle without another write. The file handle itself may refuse to close
// (its metadata cannot be flushed); it is then left to the process's end, where the CLI has
// told HDF5 not to tear itself down (acquisition::prepare_hdf5_for_process).
void RecordingWriter::Impl::abandon() noexcept {
  h5::QuietErrors quiet;
  open = false;
  samples.reset();
  gaps.reset();
  blocks.reset();
  counters.reset();
  file.reset();
  H5Eclear2(H5E_DEFAULT);
}

namespace {

hid_t create_group(hid_t loc, const char* name, const std::string& where) {
  return h5::check(H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), where,
                   fmt::format("cannot create group '{}'", name));
}

}  // namespace

void RecordingWriter::Impl::create(const RecordingMeta& meta_in,
                                   const std::vector<ChannelInfo>& channels) {
  h5::QuietErrors quiet;
  // Superblock v3 (libver latest) is required for SWMR and adds metadata checksums.
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  file = Hid(h5::check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), where,
                       "cannot create the recording file"));

  h5::write_string(file.get(), "format", hdf5::kFormatName, where);
  h5::write_i64(file.get(), "schema_version", hdf5::kSchemaVersion, where);
  h5::write_string(file.get(), "writer_version", kVersion, where);
  h5::write_string(file.get(), "writer_git_hash", kGitHash, where);
  h5::write_string(file.get(), "created_utc", utc_now().first, where);

  Hid data_group(create_group(file.get(), "data", where));
  Hid acq_group(create_group(file.get(), "acq", where));
  Hid summary(create_group(file.get(), "summary", where));
  h5::write_i64(summary.get(), "clean_close", 0, where);

  // Samples: (rows, channels) float32 or float64, extendible along rows, one chunk = `chunk`
  // rows.
  {
    const hsize_t dims[2] = {0, n_channels};
    const hsize_t maxdims[2] = {H5S_UNLIMITED, n_channels};
    const hsize_t chunk_dims[2] = {static_cast<hsize_t>(chunk), n_channels};
    Hid space(H5Screate_simple(2, dims, maxdims));
    Hid dcpl(H5Pcreate(H5P_DATASET_CREATE));
    H5Pset_chunk(dcpl.get(), 2, chunk_dims);
    const double nan = std::nan("");
    H5Pset_fill_value(dcpl.get(), H5T_NATIVE_DOUBLE, &nan);
    if (options.deflate_level > 0) {
      H5Pset_shuffle(dcpl.get());
      H5Pset_deflate(dcpl.get(), static_cast<unsigned>(options.deflate_level));
    }
    samples = Hid(h5::check(H5Dcreate2(file.get(), hdf5::kSamples,
                                       f64 ? H5T_IEEE_F64LE : H5T_IEEE_F32LE, space.get(),
                                       H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                            where, "cannot create /data/accel"));
  }
  // Gap table: extendible compound rows.
  {
    const hsize_t dims[1] = {0};
    const hsize_t maxdims[1] = {H5S_UNLIMITED};
    const hsize_t chunk_dims[1] = {64};
    Hid space(H5Screate_simple(1, dims, maxdims));
    Hid dcpl(H5Pcreate(H5P_DATASET_CREATE));
    H5Pset_chunk(dcpl.get(), 1, chunk_dims);
    Hid type(hdf5::gap_row_type());
    gaps = Hid(h5::check(H5Dcreate2(file.get(), hdf5::kGaps, type.get(), space.get(), H5P_DEFAULT,
                                    dcpl.get(), H5P_DEFAULT),
                         where, "cannot create /acq/gaps"));
    std::vector<std::string> causes;
    for (int c = 0; c <= 5; ++c) causes.emplace_back(to_string(static_cast<GapCause>(c)));
    h5::write_strings(gaps.get(), "cause_names", causes, where);
  }
  // Block table: one extendible compound row per block read from the driver.
  {
    const hsize_t dims[1] = {0};
    const hsize_t maxdims[1] = {H5S_UNLIMITED};
    const hsize_t chunk_dims[1] = {hdf5::kBlockChunkRows};
    Hid space(H5Screate_simple(1, dims, maxdims));
    Hid dcpl(H5Pcreate(H5P_DATASET_CREATE));
    H5Pset_chunk(dcpl.get(), 1, chunk_dims);
    Hid type(hdf5::block_row_type());
    blocks = Hid(h5::check(H5Dcreate2(file.get(), hdf5::kBlocks, type.get(), space.get(),
                                      H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                           where, "cannot create /acq/blocks"));
    h5::write_i64(blocks.get(), "source_paced", options.source_paced ? 1 : 0, where);
  }
  // Counters: fixed (4,) int64, overwritten in place at every commit.
  {
    const hsize_t dims[1] = {hdf5::kCounterCount};
    Hid space(H5Screate_simple(1, dims, nullptr));
    Hid dcpl(H5Pcreate(H5P_DATASET_CREATE));
    // Chunked so that H5Dflush under SWMR covers it like the samples.
    H5Pset_chunk(dcpl.get(), 1, dims);
    counters = Hid(h5::check(H5Dcreate2(file.get(), hdf5::kCounters, H5T_STD_I64LE, space.get(),
                                        H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                             where, "cannot create /acq/counters"));
    h5::write_strings(counters.get(), "fields",
                      {"frames_committed", "frames_lost", "n_gaps", "n_blocks"}, where);
    const std::array<std::int64_t, hdf5::kCounterCount> zero{};
    h5::check(
        H5Dwrite(counters.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, zero.data()),
        where, "cannot write /acq/counters");
  }

  RecordingMeta meta = meta_in;
  const bool stamp = options.stamp_provenance;
  if (stamp && meta.software_version.empty()) meta.software_version = kVersion;
  if (stamp && meta.git_hash.empty()) meta.git_hash = kGitHash;
  if (stamp && meta.start_time_utc.empty()) {
    auto [iso, ns] = utc_now();
    meta.start_time_utc = iso;
    meta.start_time_unix_ns = ns;
  }
  start_time_utc = meta.start_time_utc;
  hdf5::write_meta(file.get(), samples.get(), meta, channels, rate, first_index, where);

  // A file killed before its first flush is unreadable: flush the complete layout first.
  h5::check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), where, "cannot flush the new layout");
  if (options.swmr) {
    h5::check(H5Fstart_swmr_write(file.get()), where, "cannot start SWMR writing");
  }
  open = true;
}

void RecordingWriter::Impl::write_pending() {
  const std::int64_t n = buffer_rows - buffer_written;
  if (n <= 0) return;
  h5::QuietErrors quiet;
  const hsize_t new_dims[2] = {static_cast<hsize_t>(buffer_row0 + buffer_rows), n_channels};
  h5::check(H5Dset_extent(samples.get(), new_dims), where, "cannot extend /data/accel");
  Hid fspace(H5Dget_space(samples.get()));
  const hsize_t start[2] = {static_cast<hsize_t>(buffer_row0 + buffer_written), 0};
  const hsize_t count[2] = {static_cast<hsize_t>(n), n_channels};
  H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
  Hid mspace(H5Screate_simple(2, count, nullptr));
  const std::size_t off = static_cast<std::size_t>(buffer_written) * n_channels;
  const void* src = f64 ? static_cast<const void*>(buffer64.data() + off)
                        : static_cast<const void*>(buffer32.data() + off);
  h5::check(H5Dwrite(samples.get(), f64 ? H5T_NATIVE_DOUBLE : H5T_NATIVE_FLOAT, mspace.get(),
                     fspace.get(), H5P_DEFAULT, src),
            where, "cannot write samples");
  buffer_written = buffer_rows;
  if (buffer_rows == chunk) {
    buffer_row0 += chunk;
    buffer_rows = 0;
    buffer_written = 0;
  }
}

void RecordingWriter::Impl::write_blocks() {
  if (pending_blocks.empty()) return;
  h5::QuietErrors quiet;
  const hsize_t n = pending_blocks.size();
  const hsize_t dims[1] = {static_cast<hsize_t>(blocks_written) + n};
  h5::check(H5Dset_extent(blocks.get(), dims), where, "cannot extend /acq/blocks");
  Hid fspace(H5Dget_space(blocks.get()));
  const hsize_t start[1] = {static_cast<hsize_t>(blocks_written)};
  const hsize_t count[1] = {n};
  H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
  Hid mspace(H5Screate_simple(1, count, nullptr));
  Hid type(hdf5::block_row_type());
  h5::check(H5Dwrite(blocks.get(), type.get(), mspace.get(), fspace.get(), H5P_DEFAULT,
                     pending_blocks.data()),
            where, "cannot write /acq/blocks");
  blocks_written += static_cast<std::int64_t>(n);
  pending_blocks.clear();  // keeps its capacity
}

void RecordingWriter::Impl::commit() {
  write_pending();
  // Every pending block row describes samples written just above (rows are staged only
  // once their block's last sample is).
  write_blocks();
  h5::QuietErrors quiet;
  const bool swmr = options.swmr;
  // Rows first, counter second: a crash between the two leaves counter <= rows on disk.
  if (swmr) {
    h5::check(H5Dflush(samples.get()), where, "cannot flush samples");
    h5::check(H5Dflush(gaps.get()), where, "cannot flush gaps");
    h5::check(H5Dflush(blocks.get()), where, "cannot flush the block table");
  }
  const std::array<std::int64_t, hdf5::kCounterCount> c{rows, frames_lost, gaps_written,
                                                        blocks_written};
  h5::check(H5Dwrite(counters.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.data()),
            where, "cannot write /acq/counters");
  if (swmr) h5::check(H5Dflush(counters.get()), where, "cannot flush counters");
  committed = rows;
  blocks_committed = blocks_written;
  ++commits;
  if (options.fdatasync_every > 0 && commits % options.fdatasync_every == 0) {
    int* fd = nullptr;
    h5::check(H5Fget_vfd_handle(file.get(), H5P_DEFAULT, reinterpret_cast<void**>(&fd)), where,
              "cannot get the file descriptor");
    if (fd == nullptr || ::fdatasync(*fd) != 0) {
      throw IoError(fmt::format("{}: fdatasync failed", where));
    }
    ++syncs;
  }
}

void RecordingWriter::Impl::stage_row_nan() {
  const std::size_t off = static_cast<std::size_t>(buffer_rows) * n_channels;
  for (std::size_t c = 0; c < n_channels; ++c) {
    if (f64) {
      buffer64[off + c] = std::nan("");
    } else {
      buffer32[off + c] = std::nanf("");
    }
    stats[c].add(std::nan(""));
  }
  ++buffer_rows;
  ++rows;
  if (buffer_rows == chunk) guarded([&] { commit(); });
}

void RecordingWriter::Impl::finish() {
  if (!open) return;
  commit();
  open = false;
  samples.reset();
  gaps.reset();
  blocks.reset();
  counters.reset();
  h5::QuietErrors quiet;
  if (file.reset() < 0) h5::fail(where, "cannot close the recording");

  // SWMR cannot be switched off in place: reopen normally to write the summary.
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  Hid f(h5::check(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get()), where,
                  "cannot reopen the recording to write its summary"));
  Hid s(h5::check(H5Gopen2(f.get(), "summary", H5P_DEFAULT), where, "cannot open /summary"));
  std::vector<double> rms, peak, mn, mx;
  std::vector<std::int64_t> nan_count;
  for (const auto& acc : stats) {
    const auto sum = acc.summary();
    rms.push_back(sum.rms);
    peak.push_back(sum.peak);
    mn.push_back(sum.min);
    mx.push_back(sum.max);
    nan_count.push_back(sum.nan_count);
  }
  h5::write_i64(s.get(), "n_frames", rows, where);
  h5::write_f64(s.get(), "duration_s", static_cast<double>(rows) / rate, where);
  h5::write_i64(s.get(), "frames_lost", frames_lost, where);
  h5::write_string(s.get(), "end_time_utc", utc_now().first, where);
  h5::write_f64s(s.get(), "rms", rms, where);
  h5::write_f64s(s.get(), "peak", peak, where);
  h5::write_f64s(s.get(), "min", mn, where);
  h5::write_f64s(s.get(), "max", mx, where);
  h5::write_i64s(s.get(), "nan_count", nan_count, where);
  // Last, so that clean_close = 1 implies a complete summary.
  h5::write_i64(s.get(), "clean_close", 1, where);
  s.reset();
  if (f.reset() < 0) h5::fail(where, "cannot close the recording after its summary");
}

RecordingWriter::RecordingWriter(const std::filesystem::path& path, const RecordingMeta& meta,
                                 std::vector<ChannelInfo> channels, double sample_rate_hz,
                                 std::int64_t first_sample_index, RecordingWriterOptions options)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.path = path;
  m.where = path.string();
  m.options = options;
  if (!(std::isfinite(sample_rate_hz) && sample_rate_hz > 0)) {
    throw DataError(
        fmt::format("{}: sample rate {} Hz: must be finite and > 0", m.where, sample_rate_hz));
  }
  if (channels.empty()) throw DataError(fmt::format("{}: a recording needs a channel", m.where));
  if (options.chunk_frames < 0 || options.chunk_frames > (1 << 24)) {
    throw ConfigError(fmt::format("{}: chunk_frames = {}: must be in [0, 16777216]", m.where,
                                  options.chunk_frames));
  }
  if (options.fdatasync_every < 0) {
    throw ConfigError(
        fmt::format("{}: fdatasync_every = {}: must be >= 0", m.where, options.fdatasync_every));
  }
  if (options.deflate_level < 0 || options.deflate_level > 9) {
    throw ConfigError(
        fmt::format("{}: deflate_level = {}: must be in [0, 9]", m.where, options.deflate_level));
  }
  m.n_channels = channels.size();
  m.f64 = options.sample_type == SampleType::kFloat64;
  m.rate = sample_rate_hz;
  m.first_index = first_sample_index;
  m.chunk = options.chunk_frames > 0 ? options.chunk_frames
                                     : std::max<std::int64_t>(1, std::llround(sample_rate_hz));
  if (m.f64) {
    m.buffer64.assign(static_cast<std::size_t>(m.chunk) * m.n_channels, 0.0);
  } else {
    m.buffer32.assign(static_cast<std::size_t>(m.chunk) * m.n_channels, 0.0f);
  }
  m.stats.resize(m.n_channels);
  m.pending_blocks.reserve(256);
  m.create(meta, channels);
}

RecordingWriter::~RecordingWriter() {
  if (!impl_ || !impl_->open || !impl_->broken.empty()) return;
  try {
    impl_->finish();
  } catch (const std::exception& e) {
    log_warning(fmt::format("closing recording: {}", e.what()));
  }
}

void RecordingWriter::add_gap(const Gap& gap) {
  auto& m = *impl_;
  if (!m.broken.empty()) m.fail_broken();
  DAMPRIG_CHECK(m.open, "add_gap on a closed RecordingWriter");
  const std::int64_t next = m.first_index + m.rows;
  if (gap.length <= 0) {
    throw DataError(fmt::format("{}: gap at sample {} has length {}: must be > 0", m.where,
                                gap.start_index, gap.length));
  }
  const bool fills = gap.start_index == next;
  const bool inside = gap.start_index >= m.first_index && gap.start_index + gap.length <= next;
  if (!fills && !inside) {
    throw DataError(fmt::format(
        "{}: gap [{}, {}) must start at the next sample {} or lie within [{}, {})", m.where,
        gap.start_index, gap.start_index + gap.length, next, m.first_index, next));
  }
  m.guarded([&] {
    h5::QuietErrors quiet;
    const hsize_t dims[1] = {static_cast<hsize_t>(m.gaps_written + 1)};
    h5::check(H5Dset_extent(m.gaps.get(), dims), m.where, "cannot extend /acq/gaps");
    Hid fspace(H5Dget_space(m.gaps.get()));
    const hsize_t start[1] = {static_cast<hsize_t>(m.gaps_written)};
    const hsize_t count[1] = {1};
    H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
    Hid mspace(H5Screate_simple(1, count, nullptr));
    Hid type(hdf5::gap_row_type());
    const hdf5::GapRow row{gap.start_index, gap.length, static_cast<std::uint8_t>(gap.cause)};
    h5::check(H5Dwrite(m.gaps.get(), type.get(), mspace.get(), fspace.get(), H5P_DEFAULT, &row),
              m.where, "cannot write /acq/gaps");
  });
  ++m.gaps_written;
  m.frames_lost += gap.length;
  if (fills) {
    for (std::int64_t i = 0; i < gap.length; ++i) m.stage_row_nan();
  }
}

void RecordingWriter::Impl::append(const SignalBlock& block, const BlockTime* time) {
  auto& m = *this;
  if (!m.broken.empty()) m.fail_broken();
  DAMPRIG_CHECK(m.open, "append on a closed RecordingWriter");
  const std::int64_t next = m.first_index + m.rows;
  if (block.n_channels() != m.n_channels) {
    throw DataError(fmt::format("{}: block has {} channels, the recording {}", m.where,
                                block.n_channels(), m.n_channels));
  }
  if (block.sample_rate_hz() != m.rate) {
    throw DataError(fmt::format("{}: block rate {} Hz differs from the recording's {} Hz", m.where,
                                block.sample_rate_hz(), m.rate));
  }
  if (block.first_sample_index() != next) {
    throw DataError(fmt::format(
        "{}: block starts at sample {} but the next sample is {}; declare lost samples with "
        "add_gap first",
        m.where, block.first_sample_index(), next));
  }
  const std::size_t n = block.n_samples();
  const std::size_t nc = m.n_channels;
  for (std::size_t c = 0; c < nc; ++c) m.stats[c].add(block.channel(c));
  std::size_t i = 0;
  while (i < n) {
    // Transpose channel-major doubles into frame-major float rows, one chunk at a time.
    const std::size_t room = static_cast<std::size_t>(m.chunk - m.buffer_rows);
    const std::size_t take = std::min(room, n - i);
    const std::size_t off = static_cast<std::size_t>(m.buffer_rows) * nc;
    for (std::size_t c = 0; c < nc; ++c) {
      const double* src = block.channel(c).data() + i;
      if (m.f64) {
        double* dst = m.buffer64.data() + off;
        for (std::size_t k = 0; k < take; ++k) dst[k * nc + c] = src[k];
      } else {
        float* dst = m.buffer32.data() + off;
        for (std::size_t k = 0; k < take; ++k) dst[k * nc + c] = static_cast<float>(src[k]);
      }
    }
    m.buffer_rows += static_cast<std::int64_t>(take);
    m.rows += static_cast<std::int64_t>(take);
    i += take;
    // The row is staged with the block's last sample, so the commit that writes that sample
    // writes the row too.
    if (i == n && time != nullptr) {
      m.pending_blocks.push_back({block.first_sample_index(), static_cast<std::int64_t>(n),
                                  time->host_utc_ns, time->host_mono_ns, time->device_time_ns,
                                  time->flags});
    }
    if (m.buffer_rows == m.chunk) m.guarded([&] { m.commit(); });
  }
}

void RecordingWriter::append(const SignalBlock& block) { impl_->append(block, nullptr); }

void RecordingWriter::append(const SignalBlock& block, const BlockTime& time) {
  impl_->append(block, &time);
}

void RecordingWriter::flush() {
  if (!impl_->broken.empty()) impl_->fail_broken();
  DAMPRIG_CHECK(impl_->open, "flush on a closed RecordingWriter");
  impl_->guarded([&] { impl_->commit(); });
}

void RecordingWriter::close() {
  if (!impl_->broken.empty()) impl_->fail_broken();
  impl_->guarded([&] { impl_->finish(); });
}

std::int64_t RecordingWriter::next_sample_index() const noexcept {
  return impl_->first_index + impl_->rows;
}
std::int64_t RecordingWriter::frames_appended() const noexcept { return impl_->rows; }
std::int64_t RecordingWriter::frames_committed() const noexcept { return impl_->committed; }
std::int64_t RecordingWriter::blocks_committed() const noexcept { return impl_->blocks_committed; }
ChannelSummary RecordingWriter::channel_summary(std::size_t c) const {
  return impl_->stats.at(c).summary();
}
std::int64_t RecordingWriter::fdatasync_count() const noexcept { return impl_->syncs; }
const std::filesystem::path& RecordingWriter::path() const noexcept { return impl_->path; }

}  // namespace damprig::acquisition
