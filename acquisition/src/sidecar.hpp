#pragma once
// JSON sidecar for WAV/FLAC/CSV: the full RecordingMeta, channels, gaps and the storage
// (float or PCM with per-channel full scale), so an export loses nothing silently.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "damprig/common/recording.hpp"

namespace damprig::acquisition::sidecar {

inline constexpr const char* kFormatName = "damprig-sidecar";
inline constexpr int kSchemaVersion = 1;

/// Sidecar path of a data file: `<file>.json` (e.g. run.wav.json).
std::filesystem::path path_for(const std::filesystem::path& data_file);

/// Per-channel PCM storage: physical = count * lsb, lsb = full_scale / 2^(bits-1).
struct PcmChannel {
  double full_scale = 0.0;  ///< channel unit
  double lsb = 0.0;         ///< channel unit per count
};

/// What a sidecar holds besides the samples. A sidecar written by hand needs only what it
/// changes: every key has a default, and an absent one means "as the data file says".
struct Contents {
  RecordingMeta meta;
  std::vector<ChannelInfo> channels;  ///< empty: the data file's channels
  std::vector<Gap> gaps;
  double sample_rate_hz = 0.0;        ///< 0: the data file's rate
  std::int64_t first_sample_index = 0;
  std::int64_t n_frames = -1;         ///< -1: not stated
  std::string storage;                ///< float | double | pcm16 | pcm24 | text; empty: not stated
  /// One per channel for PCM storage, or empty. lsb 0 = derived from the full scale and the
  /// file's bit depth.
  std::vector<PcmChannel> pcm;
  /// float32 | float64 for float and text storage; empty: not stated (text is then read at
  /// the precision printed).
  std::string sample_type;
};

/// What a recording says about itself, with the storage and sample type it is written in
/// (pcm entries are the caller's to add).
Contents contents_of(const Recording& r, std::string storage, std::string sample_type);
nlohmann::json to_json(const Recording& r);
nlohmann::json to_json(const Contents& c);
/// Parses a sidecar; throws IoError naming `where` and the key on a malformed document.
Contents from_json(const nlohmann::json& j, const std::string& where);

/// Reads `path_for(data_file)` if it exists.
std::optional<Contents> read(const std::filesystem::path& data_file);
/// Writes JSON text to `path` atomically (temporary name, then rename). Throws IoError.
void write_text_atomic(const std::filesystem::path& path, const std::string& text);

/// A temporary path in the same folder as `target`, for write-then-rename.
std::filesystem::path temp_path_for(const std::filesystem::path& target);
/// Renames `from` to `to`; throws IoError.
void commit_rename(const std::filesystem::path& from, const std::filesystem::path& to);

}  // namespace damprig::acquisition::sidecar
