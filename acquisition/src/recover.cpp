#include "damprig/acquisition/recover.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <optional>

#include <fmt/format.h>

#include "damprig/acquisition/recording_writer.hpp"
#include "damprig/common/errors.hpp"
#include "hdf5_layout.hpp"

namespace damprig::acquisition {
namespace {

namespace fs = std::filesystem;

constexpr std::array<unsigned char, 8> kSignature = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

struct Superblock {
  std::uint64_t base = 0;  ///< absolute offset HDF5 addresses count from
  std::uint64_t eof = 0;   ///< end-of-file address (relative to base)
};

std::uint64_t little_endian(const unsigned char* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// The superblock: at 0, or at 512, 1024, 2048, ... when a user block precedes it. Versions
// 2 and 3 (damprig writes 3) hold the end-of-file address at a fixed place; 0 and 1 as well,
// after their fixed fields.
std::optional<Superblock> read_superblock(const fs::path& path, std::uint64_t size) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  for (std::uint64_t at = 0; at + 64 <= size || at == 0; at = at == 0 ? 512 : at * 2) {
    if (at + 48 > size) break;
    std::array<unsigned char, 64> b{};
    in.seekg(static_cast<std::streamoff>(at));
    in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(b.size()));
    if (in.gcount() < 48) return std::nullopt;
    in.clear();
    if (!std::equal(kSignature.begin(), kSignature.end(), b.begin())) continue;
    const int version = b[8];
    Superblock sb;
    if (version == 2 || version == 3) {
      const int o = b[9];
      if (o != 4 && o != 8) return std::nullopt;
      sb.base = little_endian(&b[12], o);
      sb.eof = little_endian(&b[12 + 2 * o], o);
    } else if (version == 0 || version == 1) {
      const int o = b[13];
      if (o != 4 && o != 8) return std::nullopt;
      const int fixed = version == 0 ? 24 : 28;
      if (fixed + 3 * o > static_cast<int>(b.size())) return std::nullopt;
      sb.base = little_endian(&b[static_cast<std::size_t>(fixed)], o);
      sb.eof = little_endian(&b[static_cast<std::size_t>(fixed + 2 * o)], o);
    } else {
      return std::nullopt;
    }
    return sb;
  }
  return std::nullopt;
}

// A working copy beside the output, removed on every path out.
class WorkCopy {
 public:
  WorkCopy(const fs::path& from, const fs::path& beside) {
    path_ = beside.parent_path() /
            fmt::format(".{}.recover-{}", beside.filename().string(), ::getpid());
    std::error_code ec;
    fs::copy_file(from, path_, fs::copy_options::overwrite_existing, ec);
    if (ec) {
      throw IoError(fmt::format("{}: cannot make a working copy beside the output ({}): {}",
                                from.string(), path_.string(), ec.message()));
    }
  }
  ~WorkCopy() {
    std::error_code ec;
    fs::remove(path_, ec);
  }
  WorkCopy(const WorkCopy&) = delete;
  WorkCopy& operator=(const WorkCopy&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

}  // namespace

RecoveryReport recover_recording(const fs::path& damaged, const fs::path& output) {
  const std::string where = damaged.string();
  RecoveryReport rep;
  rep.input = damaged;
  rep.output = output;
  std::error_code ec;
  if (!fs::is_regular_file(damaged, ec)) throw IoError(fmt::format("{}: no such file", where));
  if (fs::exists(output, ec) && fs::equivalent(damaged, output, ec)) {
    throw ConfigError(fmt::format("{}: the output is the damaged file itself; recovery never "
                                  "writes to it (choose another -o)",
                                  where));
  }
  rep.file_bytes = fs::file_size(damaged, ec);
  const auto sb = read_superblock(damaged, rep.file_bytes);
  if (!sb) {
    throw IoError(fmt::format("{}: no HDF5 superblock found (not an HDF5 file, or its first "
                              "bytes are destroyed): nothing can be recovered",
                              where));
  }
  rep.expected_bytes = sb->base + sb->eof;

  // HDF5 refuses a file shorter than its recorded end. The copy is padded back to that size
  // (zeros, sparse): the structure that was written before the truncation then opens, and
  // intact_rows() keeps every row whose storage lay wholly inside the real bytes.
  WorkCopy copy(damaged, output);
  const bool truncated = rep.file_bytes < rep.expected_bytes;
  if (truncated) {
    fs::resize_file(copy.path(), rep.expected_bytes, ec);
    if (ec) {
      throw IoError(fmt::format("{}: cannot pad the working copy {} to {} bytes: {}", where,
                                copy.path().string(), rep.expected_bytes, ec.message()));
    }
  }

  Recording rec;
  try {
    rec = hdf5::read(copy.path(), false);
  } catch (const Error& e) {
    // The message names the copy; the user knows the damaged file.
    std::string why = e.what();
    const std::string copy_name = copy.path().string();
    for (auto at = why.find(copy_name); at != std::string::npos; at = why.find(copy_name)) {
      why.replace(at, copy_name.size(), where);
    }
    throw IoError(fmt::format("{}: cannot be recovered: its HDF5 structure is not readable{} "
                              "({})",
                              where, truncated ? " even padded to its recorded size" : "", why));
  }
  const std::int64_t n_rows = static_cast<std::int64_t>(rec.data.n_samples());
  rep.sample_rate_hz = rec.data.sample_rate_hz();
  rep.rows_committed = n_rows;
  const std::int64_t intact =
      hdf5::intact_rows(copy.path(), hdf5::kSamples, rep.file_bytes, sb->base);
  const std::int64_t keep = std::clamp<std::int64_t>(intact, 0, n_rows);
  rep.rows_recovered = keep;
  rep.rows_lost = n_rows - keep;

  BlockTable blocks;
  try {
    blocks = hdf5::read_blocks(copy.path());
  } catch (const Error& e) {
    rep.notes.push_back(fmt::format("the block table could not be read ({}); none is written",
                                    e.what()));
  }
  const std::int64_t first = rec.data.first_sample_index();
  const std::int64_t end = first + keep;
  // Block rows must lie in the kept rows and in storage that survived.
  const std::int64_t intact_blocks =
      hdf5::intact_rows(copy.path(), hdf5::kBlocks, rep.file_bytes, sb->base);
  std::vector<BlockRecord> kept_blocks;
  for (std::size_t i = 0; i < blocks.blocks.size(); ++i) {
    const auto& b = blocks.blocks[i];
    const bool stored = intact_blocks < 0 || static_cast<std::int64_t>(i) < intact_blocks;
    if (stored && b.start_index >= first && b.start_index + b.length <= end) {
      kept_blocks.push_back(b);
    } else {
      ++rep.blocks_lost;
    }
  }
  rep.blocks_recovered = static_cast<std::int64_t>(kept_blocks.size());

  const std::int64_t intact_gaps =
      hdf5::intact_rows(copy.path(), hdf5::kGaps, rep.file_bytes, sb->base);
  std::vector<Gap> gaps;
  for (std::size_t i = 0; i < rec.gaps.size(); ++i) {
    Gap g = rec.gaps[i];
    if (intact_gaps >= 0 && static_cast<std::int64_t>(i) >= intact_gaps) {
      rep.notes.push_back(fmt::format("gap rows from {} on lay past the truncation and are lost",
                                      i));
      break;
    }
    g.length = std::min(g.length, end - g.start_index);
    if (g.length > 0) gaps.push_back(g);
  }
  rep.gaps_recovered = static_cast<std::int64_t>(gaps.size());

  rep.state = truncated ? "truncated" : hdf5::closed_cleanly(copy.path()) ? "clean" : "unclosed";

  RecordingMeta meta = rec.meta;
  meta.extra["recovery.source"] = where;
  meta.extra["recovery.state"] = rep.state;
  meta.extra["recovery.rows_recovered"] = std::to_string(rep.rows_recovered);
  meta.extra["recovery.rows_lost"] = std::to_string(rep.rows_lost);
  if (rep.blocks_lost > 0) meta.extra["recovery.blocks_lost"] = std::to_string(rep.blocks_lost);

  RecordingWriterOptions wopt;
  wopt.stamp_provenance = false;
  wopt.sample_type = rec.sample_type;
  wopt.swmr = false;
  wopt.fdatasync_every = 0;
  wopt.source_paced = blocks.source_paced;
  const fs::path tmp =
      output.parent_path() / fmt::format(".{}.tmp-{}", output.filename().string(), ::getpid());
  try {
    const std::vector<ChannelInfo> channels = rec.data.channels();
    RecordingWriter w(tmp, meta, channels, rec.data.sample_rate_hz(), first, wopt);
    // Rows in order, each listed block appended with its read times, the rows between blocks
    // (gap fills) without.
    std::int64_t pos = first;
    auto put = [&](std::int64_t from, std::int64_t to, const BlockTime* t) {
      if (to <= from) return;
      const SignalBlock part = rec.data.slice(static_cast<std::size_t>(from - first),
                                              static_cast<std::size_t>(to - from));
      if (t) {
        w.append(part, *t);
      } else {
        w.append(part);
      }
    };
    for (const auto& b : kept_blocks) {
      if (b.start_index < pos) continue;  // overlapping rows cannot be listed twice
      put(pos, b.start_index, nullptr);
      put(b.start_index, b.start_index + b.length, &b.time);
      pos = b.start_index + b.length;
    }
    put(pos, end, nullptr);
    for (const auto& g : gaps) w.add_gap(g);
    w.close();
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, output, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw IoError(fmt::format("{}: cannot rename the recovered file into place: {}",
                              output.string(), ec.message()));
  }
  return rep;
}

}  // namespace damprig::acquisition
