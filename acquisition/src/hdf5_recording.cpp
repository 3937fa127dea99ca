// Metadata mapping and reading of the HDF5 recording layout (docs/file-format.md).
#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>

#include <regex>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "h5_support.hpp"
#include "hdf5_layout.hpp"

namespace damprig::acquisition::hdf5 {

using h5::Hid;

hid_t gap_row_type() {
  hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(GapRow));
  H5Tinsert(t, "start_index", HOFFSET(GapRow, start_index), H5T_NATIVE_INT64);
  H5Tinsert(t, "length", HOFFSET(GapRow, length), H5T_NATIVE_INT64);
  H5Tinsert(t, "cause", HOFFSET(GapRow, cause), H5T_NATIVE_UINT8);
  return t;
}

hid_t block_row_type() {
  hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(BlockRow));
  H5Tinsert(t, "start_index", HOFFSET(BlockRow, start_index), H5T_NATIVE_INT64);
  H5Tinsert(t, "length", HOFFSET(BlockRow, length), H5T_NATIVE_INT64);
  H5Tinsert(t, "host_utc_ns", HOFFSET(BlockRow, host_utc_ns), H5T_NATIVE_INT64);
  H5Tinsert(t, "host_mono_ns", HOFFSET(BlockRow, host_mono_ns), H5T_NATIVE_INT64);
  H5Tinsert(t, "device_time_ns", HOFFSET(BlockRow, device_time_ns), H5T_NATIVE_INT64);
  H5Tinsert(t, "flags", HOFFSET(BlockRow, flags), H5T_NATIVE_UINT32);
  return t;
}

namespace {

std::string axis_string(char c) { return std::string(1, c); }
char axis_char(const std::string& s) { return s.empty() ? '-' : s[0]; }

void write_text_dataset(hid_t loc, const char* name, const std::string& text,
                        const std::string& where) {
  Hid t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  Hid space(H5Screate(H5S_SCALAR));
  Hid d(
      h5::check(H5Dcreate2(loc, name, t.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                where, fmt::format("cannot create '{}'", name)));
  const char* p = text.c_str();
  h5::check(H5Dwrite(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), where,
            fmt::format("cannot write '{}'", name));
}

std::string read_text_dataset(hid_t loc, const char* name, const std::string& where) {
  if (H5Lexists(loc, name, H5P_DEFAULT) <= 0) return {};
  Hid d(h5::check(H5Dopen2(loc, name, H5P_DEFAULT), where, fmt::format("cannot open '{}'", name)));
  Hid t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  char* p = nullptr;
  h5::check(H5Dread(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), where,
            fmt::format("cannot read '{}'", name));
  std::string out = p ? p : "";
  Hid space(H5Screate(H5S_SCALAR));
  H5Dvlen_reclaim(t.get(), space.get(), H5P_DEFAULT, &p);
  return out;
}

}  // namespace

void write_meta(hid_t file, hid_t samples, const RecordingMeta& m,
                const std::vector<ChannelInfo>& channels, double sample_rate_hz,
                std::int64_t first_sample_index, const std::string& where) {
  // Time base and channel table live on the samples, where an analyst looks first.
  h5::write_f64(samples, "sample_rate_hz", sample_rate_hz, where);
  h5::write_i64(samples, "first_sample_index", first_sample_index, where);
  h5::write_string(samples, "start_time_utc", m.start_time_utc, where);
  h5::write_i64(samples, "start_time_unix_ns", m.start_time_unix_ns, where);
  h5::write_string(samples, "layout", "rows = samples, columns = channels", where);
  std::vector<std::string> names, axes, units, sensors;
  std::vector<double> sens, scale, offset, full, ppr;
  bool any_tacho = false;
  for (const auto& c : channels) {
    names.push_back(c.name);
    axes.push_back(axis_string(c.axis));
    units.push_back(c.unit);
    sensors.push_back(c.sensor_id);
    sens.push_back(c.sensitivity_mv_per_g);
    scale.push_back(c.scale);
    offset.push_back(c.offset);
    full.push_back(c.full_scale);
    ppr.push_back(c.pulses_per_rev);
    any_tacho = any_tacho || c.pulses_per_rev > 0;
  }
  h5::write_strings(samples, "channel_names", names, where);
  h5::write_strings(samples, "axis_names", axes, where);
  h5::write_strings(samples, "units", units, where);
  h5::write_strings(samples, "sensor_id", sensors, where);
  h5::write_f64s(samples, "sensitivity_mv_per_g", sens, where);
  h5::write_f64s(samples, "scale", scale, where);
  h5::write_f64s(samples, "offset", offset, where);
  h5::write_f64s(samples, "full_scale", full, where);
  // Written only when a tacho channel exists, so files without one stay as they were.
  if (any_tacho) h5::write_f64s(samples, "pulses_per_rev", ppr, where);

  Hid g(h5::check(H5Gcreate2(file, "recording", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), where,
                  "cannot create /recording"));
  const hid_t r = g.get();
  h5::write_string(r, "start_time_utc", m.start_time_utc, where);
  h5::write_i64(r, "start_time_unix_ns", m.start_time_unix_ns, where);
  h5::write_string(r, "rig_id", m.rig_id, where);
  h5::write_string(r, "campaign", m.campaign, where);
  h5::write_string(r, "condition_id", m.condition_id, where);
  h5::write_i64(r, "trial", m.trial, where);
  h5::write_string(r, "operator", m.operator_name, where);
  h5::write_string(r, "notes", m.notes, where);
  h5::write_string(r, "source", m.source, where);
  h5::write_f64(r, "rpm", m.operating_point.rpm, where);
  h5::write_f64(r, "load_n_m", m.operating_point.load_n_m, where);
  h5::write_f64(r, "power_w", m.operating_point.power_w, where);
  h5::write_string(r, "damper_kind", m.damper.kind, where);
  h5::write_string(r, "damper_material", m.damper.material, where);
  h5::write_f64(r, "damper_bead_diameter_m", m.damper.bead_diameter_m, where);
  h5::write_f64(r, "damper_fill_ratio", m.damper.fill_ratio, where);
  h5::write_i64(r, "damper_holes", m.damper.holes, where);
  h5::write_i64(r, "pinion_teeth", m.gears.pinion_teeth, where);
  h5::write_i64(r, "gear_teeth", m.gears.gear_teeth, where);
  h5::write_string(r, "rpm_shaft", m.gears.rpm_shaft, where);
  h5::write_string(r, "axis_horizontal", axis_string(m.axes.horizontal), where);
  h5::write_string(r, "axis_vertical", axis_string(m.axes.vertical), where);
  h5::write_string(r, "axis_axial", axis_string(m.axes.axial), where);
  h5::write_string(r, "software_version", m.software_version, where);
  h5::write_string(r, "git_hash", m.git_hash, where);
  // The config text can exceed the 64 KiB compact-attribute limit: a dataset has none.
  write_text_dataset(r, "config_toml", m.config_toml, where);
  Hid extra(h5::check(H5Gcreate2(r, "extra", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), where,
                      "cannot create /recording/extra"));
  for (const auto& [k, v] : m.extra) h5::write_string(extra.get(), k.c_str(), v, where);
}

MetaRead read_meta(hid_t file, hid_t samples, std::size_t n_channels, const std::string& where) {
  MetaRead out;
  const std::string sw = where + ": /data/accel";
  out.sample_rate_hz = h5::read_f64(samples, "sample_rate_hz", sw);
  out.first_sample_index = h5::read_i64(samples, "first_sample_index", sw);
  const auto names = h5::read_strings(samples, "channel_names", sw);
  const auto axes = h5::read_strings(samples, "axis_names", sw);
  const auto units = h5::read_strings(samples, "units", sw);
  const auto sensors = h5::read_strings(samples, "sensor_id", sw);
  const auto sens = h5::read_f64s(samples, "sensitivity_mv_per_g", sw);
  const auto scale = h5::read_f64s(samples, "scale", sw);
  const auto offset = h5::read_f64s(samples, "offset", sw);
  const auto full = h5::read_f64s(samples, "full_scale", sw);
  // No default list for a file without tacho channels: n_channels is the dataset's extent,
  // which a damaged header can make anything, and a list of that length would be allocated
  // before the stored attributes below had been compared with it.
  const bool has_ppr = h5::has_attr(samples, "pulses_per_rev");
  const auto ppr = has_ppr ? h5::read_f64s(samples, "pulses_per_rev", sw) : std::vector<double>();
  for (std::size_t n : {names.size(), axes.size(), units.size(), sensors.size(), sens.size(),
                        scale.size(), offset.size(), full.size(),
                        has_ppr ? ppr.size() : n_channels}) {
    if (n != n_channels) {
      throw IoError(
          fmt::format("{}: channel attributes list {} entries for {} columns", sw, n, n_channels));
    }
  }
  for (std::size_t c = 0; c < n_channels; ++c) {
    ChannelInfo ci;
    ci.name = names[c];
    ci.axis = axis_char(axes[c]);
    ci.unit = units[c];
    ci.sensor_id = sensors[c];
    ci.sensitivity_mv_per_g = sens[c];
    ci.scale = scale[c];
    ci.offset = offset[c];
    ci.full_scale = full[c];
    ci.pulses_per_rev = has_ppr ? ppr[c] : 0.0;
    out.channels.push_back(std::move(ci));
  }

  if (H5Lexists(file, "recording", H5P_DEFAULT) <= 0) {
    throw IoError(fmt::format("{}: group /recording is missing", where));
  }
  Hid g(h5::check(H5Gopen2(file, "recording", H5P_DEFAULT), where, "cannot open /recording"));
  const hid_t r = g.get();
  const std::string rw = where + ": /recording";
  auto& m = out.meta;
  m.start_time_utc = h5::read_string(r, "start_time_utc", rw);
  m.start_time_unix_ns = h5::read_i64(r, "start_time_unix_ns", rw);
  m.rig_id = h5::read_string(r, "rig_id", rw);
  m.campaign = h5::read_string(r, "campaign", rw);
  m.condition_id = h5::read_string(r, "condition_id", rw);
  m.trial = static_cast<int>(h5::read_i64(r, "trial", rw));
  m.operator_name = h5::read_string(r, "operator", rw);
  m.notes = h5::read_string(r, "notes", rw);
  m.source = h5::read_string(r, "source", rw);
  m.operating_point.rpm = h5::read_f64(r, "rpm", rw);
  // Recordings before the unit-suffix rename hold the load as `load_nm`; they stay readable.
  const bool old_load = h5::has_attr(r, "load_nm") && !h5::has_attr(r, "load_n_m");
  m.operating_point.load_n_m = h5::read_f64(r, old_load ? "load_nm" : "load_n_m", rw);
  m.operating_point.power_w = h5::read_f64(r, "power_w", rw);
  m.damper.kind = h5::read_string(r, "damper_kind", rw);
  m.damper.material = h5::read_string(r, "damper_material", rw);
  m.damper.bead_diameter_m = h5::read_f64(r, "damper_bead_diameter_m", rw);
  m.damper.fill_ratio = h5::read_f64(r, "damper_fill_ratio", rw);
  m.damper.holes = static_cast<int>(h5::read_i64(r, "damper_holes", rw));
  m.gears.pinion_teeth = static_cast<int>(h5::read_i64(r, "pinion_teeth", rw));
  m.gears.gear_teeth = static_cast<int>(h5::read_i64(r, "gear_teeth", rw));
  m.gears.rpm_shaft = h5::read_string(r, "rpm_shaft", rw);
  m.axes.horizontal = axis_char(h5::read_string(r, "axis_horizontal", rw));
  m.axes.vertical = axis_char(h5::read_string(r, "axis_vertical", rw));
  m.axes.axial = axis_char(h5::read_string(r, "axis_axial", rw));
  m.software_version = h5::read_string(r, "software_version", rw);
  m.git_hash = h5::read_string(r, "git_hash", rw);
  m.config_toml = read_text_dataset(r, "config_toml", rw);
  if (H5Lexists(r, "extra", H5P_DEFAULT) > 0) {
    Hid extra(h5::check(H5Gopen2(r, "extra", H5P_DEFAULT), rw, "cannot open extra"));
    for (const auto& k : h5::attr_names(extra.get())) {
      m.extra[k] = h5::read_string(extra.get(), k.c_str(), rw + "/extra");
    }
  }
  return out;
}

namespace {

/// Opens a recording read-only. A file whose writer is still running or was killed carries
/// superblock consistency flags; a plain open refuses it with "already open for write".
/// Such a file is opened as a SWMR reader, which HDF5 guarantees consistent up to the last
/// flush, instead of clearing the flags (`h5clear -s` truncates a SWMR file to a stale EOA).
Hid open_file(const std::filesystem::path& path, bool& swmr_opened) {
  const std::string where = path.string();
  swmr_opened = false;
  // Strong close degree: a file whose metadata turns out damaged still closes fully.
  Hid strong(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_fclose_degree(strong.get(), H5F_CLOSE_STRONG);
  const hid_t plain = H5Fopen(path.c_str(), H5F_ACC_RDONLY, strong.get());
  if (plain >= 0) return Hid(plain);
  // Read the stack now: the next API call clears it.
  const std::string first_error = h5::error_stack();
  const bool flagged = first_error.find("already open for write") != std::string::npos ||
                       first_error.find("SWMR") != std::string::npos;
  if (!flagged) {
    static const std::regex truncated("truncated file: eof = ([0-9]+).*stored_eof = ([0-9]+)");
    std::smatch m;
    if (std::regex_search(first_error, m, truncated)) {
      throw IoError(fmt::format(
          "{}: truncated: the file ends at byte {} where its HDF5 structure expects {} (a full "
          "disk, a file-size limit or a crash while writing); `damprig recover {} -o "
          "RECOVERED.h5` salvages its committed samples",
          where, m[1].str(), m[2].str(), where));
    }
    throw IoError(fmt::format("{}: not a readable HDF5 recording (corrupt: {}); `damprig recover "
                              "{} -o RECOVERED.h5` salvages what can be read",
                              where, first_error, where));
  }
  Hid fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  // A damaged SWMR file can make the reader retry a bad checksum many times.
  H5Pset_metadata_read_attempts(fapl.get(), 10);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl.get());
  if (f < 0) {
    h5::fail(where, "the file was left open by its writer and cannot be read as SWMR either");
  }
  swmr_opened = true;
  return Hid(f);
}

/// /acq/counters, of which files before the block table hold 3 entries; missing entries
/// are 0, extra ones are ignored. Without the dataset every row counts as committed.
std::array<std::int64_t, kCounterCount> read_counters(hid_t file, std::int64_t rows,
                                                      const std::string& where) {
  std::array<std::int64_t, kCounterCount> counters{};
  if (H5Lexists(file, kCounters, H5P_DEFAULT) <= 0) {
    counters[kCounterCommitted] = rows;
    return counters;
  }
  Hid cd(h5::check(H5Dopen2(file, kCounters, H5P_DEFAULT), where, "cannot open /acq/counters"));
  Hid cs(H5Dget_space(cd.get()));
  hsize_t n = 0;
  if (H5Sget_simple_extent_ndims(cs.get()) != 1 ||
      H5Sget_simple_extent_dims(cs.get(), &n, nullptr) < 0 || n < 1) {
    throw IoError(fmt::format("{}: /acq/counters must be a 1-D array of counters", where));
  }
  const hsize_t start[1] = {0};
  const hsize_t count[1] = {std::min<hsize_t>(n, kCounterCount)};
  H5Sselect_hyperslab(cs.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
  Hid ms(H5Screate_simple(1, count, nullptr));
  h5::check(H5Dread(cd.get(), H5T_NATIVE_INT64, ms.get(), cs.get(), H5P_DEFAULT, counters.data()),
            where, "cannot read /acq/counters");
  return counters;
}

bool read_clean_close(hid_t file, const std::string& where) {
  if (H5Lexists(file, "summary", H5P_DEFAULT) <= 0) return false;
  Hid s(h5::check(H5Gopen2(file, "summary", H5P_DEFAULT), where, "cannot open /summary"));
  return h5::has_attr(s.get(), "clean_close") &&
         h5::read_i64(s.get(), "clean_close", where + ": /summary") == 1;
}

}  // namespace

namespace {

// Opens a damprig recording for reading (SWMR when a writer may still hold it) after the
// checks every reader needs: a regular file, the HDF5 signature, an intact root header, the
// format attribute, a schema this build reads, and the sample dataset.
Hid open_recording(const std::filesystem::path& path, bool& swmr_opened) {
  const std::string where = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw IoError(fmt::format("{}: no such file", where));
  }
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw IoError(fmt::format("{}: not an HDF5 file (no HDF5 signature)", where));
  }
  Hid file = open_file(path, swmr_opened);
  // The root object header is read here first: a negative answer means it is damaged.
  const htri_t has_format = H5Aexists(file.get(), "format");
  if (has_format < 0) h5::fail(where, "corrupt HDF5 metadata (root group header)");
  if (has_format == 0 || h5::read_string(file.get(), "format", where) != kFormatName) {
    throw IoError(
        fmt::format("{}: an HDF5 file but not a damprig recording (attribute "
                    "format = \"{}\" is missing)",
                    where, kFormatName));
  }
  const auto schema = h5::read_i64(file.get(), "schema_version", where);
  if (schema > kSchemaVersion) {
    throw IoError(fmt::format("{}: schema_version {} is newer than this damprig reads ({})", where,
                              schema, kSchemaVersion));
  }
  if (H5Lexists(file.get(), "data", H5P_DEFAULT) <= 0 ||
      H5Lexists(file.get(), kSamples, H5P_DEFAULT) <= 0) {
    throw IoError(fmt::format("{}: dataset {} is missing", where, kSamples));
  }
  return file;
}

// The first n rows of a 1-D compound dataset (gaps, blocks); `type` is adopted and closed.
template <typename Row>
std::vector<Row> read_first_rows(hid_t dataset, hid_t space, std::int64_t n, hid_t type,
                                 const std::string& where, const char* what) {
  Hid t(type);
  std::vector<Row> rows(static_cast<std::size_t>(n));
  const hsize_t start[1] = {0};
  const hsize_t count[1] = {static_cast<hsize_t>(n)};
  H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
  Hid ms(H5Screate_simple(1, count, nullptr));
  h5::check(H5Dread(dataset, t.get(), ms.get(), space, H5P_DEFAULT, rows.data()), where, what);
  return rows;
}

// The sample dataset and its (rows, channels) extent; it must be 2-D.
Hid open_samples(hid_t file, const std::string& where, hsize_t (&dims)[2]) {
  Hid samples(h5::check(H5Dopen2(file, kSamples, H5P_DEFAULT), where, "cannot open /data/accel"));
  Hid space(H5Dget_space(samples.get()));
  if (H5Sget_simple_extent_ndims(space.get()) != 2) {
    throw IoError(fmt::format("{}: /data/accel must be 2-D (samples, channels)", where));
  }
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  return samples;
}

// A recording opened for reading: the file, its sample dataset, the dataset's extent, the
// counters and the rows that are committed (rows beyond the committed counter may be unflushed
// fill: never read past them).
struct OpenedRecording {
  bool swmr_opened = false;
  Hid file;
  Hid samples;
  hsize_t dims[2] = {0, 0};
  std::array<std::int64_t, kCounterCount> counters{};
  std::int64_t n_rows = 0;
};

OpenedRecording open_committed(const std::filesystem::path& path, const std::string& where) {
  OpenedRecording o;
  o.file = open_recording(path, o.swmr_opened);
  o.samples = open_samples(o.file.get(), where, o.dims);
  o.counters = read_counters(o.file.get(), static_cast<std::int64_t>(o.dims[0]), where);
  o.n_rows = std::clamp<std::int64_t>(o.counters[kCounterCommitted], 0,
                                      static_cast<std::int64_t>(o.dims[0]));
  return o;
}

}  // namespace

std::int64_t intact_rows(const std::filesystem::path& path, const char* name,
                         std::uint64_t real_bytes, std::uint64_t base_address) {
  const std::string where = path.string();
  h5::QuietErrors quiet;
  bool swmr = false;
  Hid file = open_file(path, swmr);
  // H5Lexists needs every group on the path to exist.
  const std::string full(name);
  const std::string group = full.substr(0, full.find('/', 1));
  if (H5Lexists(file.get(), group.c_str(), H5P_DEFAULT) <= 0 ||
      H5Lexists(file.get(), name, H5P_DEFAULT) <= 0) {
    return -1;
  }
  Hid d(H5Dopen2(file.get(), name, H5P_DEFAULT));
  if (!d.valid()) return 0;
  Hid space(H5Dget_space(d.get()));
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 2) return 0;
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  Hid dcpl(H5Dget_create_plist(d.get()));
  hsize_t chunk[2] = {0, 0};
  const std::uint64_t limit = real_bytes > base_address ? real_bytes - base_address : 0;
  if (H5Pget_layout(dcpl.get()) != H5D_CHUNKED || H5Pget_chunk(dcpl.get(), rank, chunk) < 0 ||
      chunk[0] == 0) {
    // Contiguous or compact: whole or nothing.
    const haddr_t at = H5Dget_offset(d.get());
    const hsize_t bytes = H5Dget_storage_size(d.get());
    if (at == HADDR_UNDEF) return bytes == 0 ? static_cast<std::int64_t>(dims[0]) : 0;
    return at + bytes <= limit ? static_cast<std::int64_t>(dims[0]) : 0;
  }
  for (hsize_t r0 = 0; r0 < dims[0]; r0 += chunk[0]) {
    const hsize_t offset[2] = {r0, 0};
    unsigned mask = 0;
    haddr_t at = HADDR_UNDEF;
    hsize_t bytes = 0;
    if (H5Dget_chunk_info_by_coord(d.get(), offset, &mask, &at, &bytes) < 0 || at == HADDR_UNDEF ||
        at + bytes > limit) {
      return static_cast<std::int64_t>(r0);
    }
  }
  return static_cast<std::int64_t>(dims[0]);
}

bool closed_cleanly(const std::filesystem::path& path) {
  h5::QuietErrors quiet;
  bool swmr = false;
  Hid file = open_file(path, swmr);
  return read_clean_close(file.get(), path.string());
}

Recording read(const std::filesystem::path& path) { return read(path, true); }

Recording read(const std::filesystem::path& path, bool warn_unclean) {
  const std::string where = path.string();
  h5::QuietErrors quiet;
  const OpenedRecording o = open_committed(path, where);
  const Hid& file = o.file;
  const Hid& samples = o.samples;
  const bool swmr_opened = o.swmr_opened;
  const auto& counters = o.counters;
  const std::int64_t n_rows = o.n_rows;
  const std::size_t nc = o.dims[1];
  if (nc == 0) throw IoError(fmt::format("{}: /data/accel has no channel", where));
  {
    // The committed rows are what the extent and /acq/counters claim, and both can be damaged;
    // the writer stores every committed row in the file, so more rows than the file can hold
    // (1032:1 is deflate's largest ratio) would only be allocated for before the read failed.
    // The file's size, not libhdf5's storage size: that walks a chunk index a damaged file can
    // make endless.
    std::error_code ec;
    const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
    Hid type(H5Dget_type(samples.get()));
    const double bytes = static_cast<double>(n_rows) * static_cast<double>(nc) *
                         static_cast<double>(std::max<std::size_t>(H5Tget_size(type.get()), 1));
    if (!ec && bytes > 1032.0 * static_cast<double>(file_bytes)) {
      throw IoError(fmt::format("{}: /data/accel claims {} committed rows of {} channels, more "
                                "than the file ({} bytes) can hold: its header or counters are "
                                "damaged",
                                where, n_rows, nc, file_bytes));
    }
  }
  const bool clean = read_clean_close(file.get(), where);
  if (!clean && warn_unclean) {
    log_warning(
        fmt::format("{}: the recording was not closed cleanly{}; reading the {} "
                    "committed samples (`damprig recover` writes them to a clean file)",
                    where, swmr_opened ? " (writer killed or still running)" : "", n_rows));
  }

  MetaRead mr = read_meta(file.get(), samples.get(), nc, where);
  Recording rec;
  rec.meta = std::move(mr.meta);
  rec.data = SignalBlock(mr.channels, static_cast<std::size_t>(n_rows), mr.sample_rate_hz,
                         mr.first_sample_index);
  {
    // A float64 dataset (damprig's float64 storage) keeps its precision in a copy.
    Hid type(H5Dget_type(samples.get()));
    if (H5Tget_class(type.get()) != H5T_FLOAT) {
      throw IoError(fmt::format("{}: /data/accel is not a floating-point dataset", where));
    }
    if (H5Tget_size(type.get()) > 4) rec.sample_type = SampleType::kFloat64;
  }
  if (n_rows > 0) {
    // Read in slabs so that the frame-major buffer stays small for long recordings. HDF5
    // converts float32 to double exactly.
    const std::int64_t slab = 1 << 16;
    std::vector<double> buf(static_cast<std::size_t>(std::min(slab, n_rows)) * nc);
    for (std::int64_t r0 = 0; r0 < n_rows; r0 += slab) {
      const std::int64_t k = std::min(slab, n_rows - r0);
      Hid fspace(H5Dget_space(samples.get()));
      const hsize_t start[2] = {static_cast<hsize_t>(r0), 0};
      const hsize_t count[2] = {static_cast<hsize_t>(k), nc};
      H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr);
      Hid mspace(H5Screate_simple(2, count, nullptr));
      h5::check(H5Dread(samples.get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(), H5P_DEFAULT,
                        buf.data()),
                where, fmt::format("cannot read samples {}..{} of /data/accel", r0, r0 + k));
      for (std::size_t c = 0; c < nc; ++c) {
        auto dst = rec.data.channel(c);
        for (std::int64_t i = 0; i < k; ++i) {
          dst[static_cast<std::size_t>(r0 + i)] = buf[static_cast<std::size_t>(i) * nc + c];
        }
      }
    }
  }

  if (H5Lexists(file.get(), kGaps, H5P_DEFAULT) > 0) {
    Hid gd(h5::check(H5Dopen2(file.get(), kGaps, H5P_DEFAULT), where, "cannot open /acq/gaps"));
    Hid gs(H5Dget_space(gd.get()));
    hsize_t gdims[1] = {0};
    H5Sget_simple_extent_dims(gs.get(), gdims, nullptr);
    std::int64_t n_gaps = static_cast<std::int64_t>(gdims[0]);
    if (!clean) n_gaps = std::min(n_gaps, counters[kCounterGaps]);
    if (n_gaps > 0) {
      const auto rows = read_first_rows<GapRow>(gd.get(), gs.get(), n_gaps, gap_row_type(), where,
                                                "cannot read /acq/gaps");
      const std::int64_t end_index = mr.first_sample_index + n_rows;
      for (const auto& g : rows) {
        // A crash can leave a gap listed whose NaN rows were not committed: clip it.
        const std::int64_t len = std::min(g.length, end_index - g.start_index);
        if (len <= 0) continue;
        rec.gaps.push_back({g.start_index, len,
                            g.cause <= 5 ? static_cast<GapCause>(g.cause) : GapCause::kUnknown});
      }
    }
  }
  return rec;
}

BlockTable read_blocks(const std::filesystem::path& path) {
  const std::string where = path.string();
  h5::QuietErrors quiet;
  const OpenedRecording o = open_committed(path, where);
  const Hid& file = o.file;
  const Hid& samples = o.samples;
  const auto& counters = o.counters;
  const std::int64_t n_rows = o.n_rows;
  BlockTable table;
  const std::string sw = where + ": /data/accel";
  table.nominal_rate_hz = h5::read_f64(samples.get(), "sample_rate_hz", sw);
  const std::int64_t first = h5::read_i64(samples.get(), "first_sample_index", sw);
  if (H5Lexists(file.get(), "acq", H5P_DEFAULT) <= 0 ||
      H5Lexists(file.get(), kBlocks, H5P_DEFAULT) <= 0) {
    return table;  // written before the block table existed
  }
  Hid bd(h5::check(H5Dopen2(file.get(), kBlocks, H5P_DEFAULT), where, "cannot open /acq/blocks"));
  if (h5::has_attr(bd.get(), "source_paced")) {
    table.source_paced = h5::read_i64(bd.get(), "source_paced", where + ": /acq/blocks") != 0;
  }
  Hid bs(H5Dget_space(bd.get()));
  hsize_t bdims[1] = {0};
  if (H5Sget_simple_extent_ndims(bs.get()) != 1) {
    throw IoError(fmt::format("{}: /acq/blocks must be 1-D", where));
  }
  H5Sget_simple_extent_dims(bs.get(), bdims, nullptr);
  // Rows past the committed count may be unflushed after a crash; a clean file's count
  // is exact as well (the last commit precedes the summary).
  const std::int64_t n_blocks =
      std::clamp<std::int64_t>(counters[kCounterBlocks], 0, static_cast<std::int64_t>(bdims[0]));
  if (n_blocks == 0) return table;
  const auto rows = read_first_rows<BlockRow>(bd.get(), bs.get(), n_blocks, block_row_type(), where,
                                              "cannot read /acq/blocks");
  const std::int64_t end_index = first + n_rows;
  table.blocks.reserve(rows.size());
  for (const auto& r : rows) {
    // Never a row whose samples are not committed (the writer guarantees it; a damaged
    // file is clipped rather than believed).
    if (r.length <= 0 || r.start_index < first || r.start_index > end_index - r.length) continue;
    table.blocks.push_back(
        {r.start_index, r.length, {r.host_utc_ns, r.host_mono_ns, r.device_time_ns, r.flags}});
  }
  return table;
}

}  // namespace damprig::acquisition::hdf5
