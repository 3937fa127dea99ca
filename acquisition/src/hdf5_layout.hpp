#pragma once
// Names and metadata mapping of the HDF5 recording layout (docs/file-format.md), shared by
// the streaming writer and the reader.
#include <hdf5.h>

#include <filesystem>
#include <vector>

#include "damprig/acquisition/block_table.hpp"
#include "damprig/common/recording.hpp"

namespace damprig::acquisition::hdf5 {

inline constexpr const char* kFormatName = "damprig-recording";
inline constexpr std::int64_t kSchemaVersion = 1;
inline constexpr const char* kSamples = "/data/accel";
inline constexpr const char* kGaps = "/acq/gaps";
inline constexpr const char* kCounters = "/acq/counters";
inline constexpr const char* kBlocks = "/acq/blocks";
/// Fields of /acq/counters, in order. Files written before the block table hold only the
/// first three; readers read min(extent, kCounterCount) entries.
inline constexpr int kCounterCommitted = 0;
inline constexpr int kCounterFramesLost = 1;
inline constexpr int kCounterGaps = 2;
inline constexpr int kCounterBlocks = 3;
inline constexpr int kCounterCount = 4;
/// Rows per chunk of /acq/blocks (48 B each: 24 KiB).
inline constexpr hsize_t kBlockChunkRows = 512;

/// On-disk row of /acq/gaps.
struct GapRow {
  std::int64_t start_index;
  std::int64_t length;
  std::uint8_t cause;
};
/// Compound type of GapRow (caller closes).
hid_t gap_row_type();

/// On-disk row of /acq/blocks.
struct BlockRow {
  std::int64_t start_index;
  std::int64_t length;
  std::int64_t host_utc_ns;
  std::int64_t host_mono_ns;
  std::int64_t device_time_ns;
  std::uint32_t flags;
};
/// Compound type of BlockRow (caller closes).
hid_t block_row_type();

/// Writes /recording (+ /recording/extra, /recording/config_toml) and the channel
/// attributes of the samples dataset.
void write_meta(hid_t file, hid_t samples, const RecordingMeta& meta,
                const std::vector<ChannelInfo>& channels, double sample_rate_hz,
                std::int64_t first_sample_index, const std::string& where);

/// Everything read back from a recording except samples and gaps.
struct MetaRead {
  RecordingMeta meta;
  std::vector<ChannelInfo> channels;
  double sample_rate_hz = 0.0;
  std::int64_t first_sample_index = 0;
};
MetaRead read_meta(hid_t file, hid_t samples, std::size_t n_channels, const std::string& where);

/// Reads a recording file (plain, or a crashed/live SWMR file up to its committed rows).
Recording read(const std::filesystem::path& path);
/// The same; `warn_unclean` = false reads a file that was not closed cleanly without saying so
/// (recovery reports it itself).
Recording read(const std::filesystem::path& path, bool warn_unclean);

/// /summary@clean_close = 1: the writer closed the file properly.
bool closed_cleanly(const std::filesystem::path& path);

/// Rows of the 1-D or 2-D dataset `name` whose storage lies wholly inside the first
/// `real_bytes` of the file (HDF5 addresses count from `base_address`): a file padded back to
/// its recorded size after truncation reads zeros beyond that, which must not pass for data.
/// -1 if the dataset does not exist.
std::int64_t intact_rows(const std::filesystem::path& path, const char* name,
                         std::uint64_t real_bytes, std::uint64_t base_address);

/// What a person may say about a foreign HDF5 file.
struct ForeignOptions {
  std::string dataset;         ///< the samples dataset; empty = the only 2-D numeric one
  double sample_rate_hz = 0;  ///< overrides the file's attributes; 0 = from the file
};

/// Reads an HDF5 file that is not a damprig recording: a 2-D numeric dataset (channels the
/// short dimension; or a lone 1-D one), its rate from fs / sample_rate / sampling_rate /
/// rate / dt attributes on it or the root, or a time dataset, the names from a columns
/// attribute. What was assumed is listed in meta.extra under "import.*". Throws IoError
/// naming the candidates when the choice is ambiguous.
Recording read_foreign(const std::filesystem::path& path, const ForeignOptions& options);

/// True unless the file is a readable HDF5 file without damprig's format attribute.
bool is_damprig_file(const std::filesystem::path& path);

/// Reads /acq/blocks up to its committed rows (empty for a file without the table).
BlockTable read_blocks(const std::filesystem::path& path);

}  // namespace damprig::acquisition::hdf5
