#include "damprig/acquisition/recording_io.hpp"

#include <algorithm>
#include <cctype>

#include <fmt/format.h>

#include "damprig/acquisition/recording_writer.hpp"
#include "damprig/common/errors.hpp"
#include "formats.hpp"
#include "hdf5_layout.hpp"
#include "sidecar.hpp"

namespace damprig::acquisition {

FileFormat format_from_path(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".h5" || ext == ".hdf5") return FileFormat::kHdf5;
  if (ext == ".wav") return FileFormat::kWav;
  if (ext == ".flac") return FileFormat::kFlac;
  if (ext == ".csv" || ext == ".txt") return FileFormat::kCsv;
  throw IoError(
      fmt::format("{}: unknown file extension '{}': use .h5/.hdf5, .wav, .flac, "
                  ".csv/.txt",
                  path.string(), ext));
}

Recording read_recording(const std::filesystem::path& path) {
  const FileFormat format = format_from_path(path);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw IoError(fmt::format("{}: no such file", path.string()));
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw IoError(fmt::format("{}: not a regular file", path.string()));
  }
  switch (format) {
    case FileFormat::kHdf5:
      return hdf5::read(path);
    case FileFormat::kWav:
    case FileFormat::kFlac:
      return formats::read_sndfile(path);
    case FileFormat::kCsv:
      return formats::read_csv(path);
  }
  throw IoError("unreachable");
}

BlockTable read_block_table(const std::filesystem::path& path) {
  if (format_from_path(path) != FileFormat::kHdf5) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
      throw IoError(fmt::format("{}: no such file", path.string()));
    }
    return {};
  }
  return hdf5::read_blocks(path);
}

namespace formats {

void write_hdf5(const std::filesystem::path& path, const Recording& rec) {
  RecordingWriterOptions opt;
  // A whole-file write has no reader to protect; SWMR would only add flushes.
  opt.swmr = false;
  // The rename is the commit of a whole-file write; per-chunk fdatasync would only slow it.
  opt.fdatasync_every = 0;
  opt.stamp_provenance = false;
  RecordingWriter w(path, rec.meta, rec.data.channels(), rec.data.sample_rate_hz(),
                    rec.data.first_sample_index(), opt);
  w.append(rec.data);
  for (const auto& g : rec.gaps) w.add_gap(g);
  w.close();
}

}  // namespace formats

void write_recording(const std::filesystem::path& path, const Recording& recording,
                     const WriteOptions& options) {
  const FileFormat format = format_from_path(path);
  const std::string where = path.string();
  if (format == FileFormat::kHdf5 || format == FileFormat::kCsv) {
    if (options.pcm != "float" || options.pcm_full_scale != 0.0) {
      throw ConfigError(fmt::format("{}: PCM storage applies to WAV/FLAC only; {} stores {}", where,
                                    format == FileFormat::kHdf5 ? "HDF5" : "CSV",
                                    format == FileFormat::kHdf5 ? "float32" : "text"));
    }
  }
  std::error_code ec;
  const auto parent = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  if (!std::filesystem::is_directory(parent, ec)) {
    throw IoError(fmt::format("{}: folder {} does not exist", where, parent.string()));
  }
  const auto tmp = sidecar::temp_path_for(path);
  try {
    switch (format) {
      case FileFormat::kHdf5:
        formats::write_hdf5(tmp, recording);
        sidecar::commit_rename(tmp, path);
        break;
      case FileFormat::kWav:
      case FileFormat::kFlac: {
        const std::string json = formats::write_sndfile(tmp, path, format, recording, options);
        // Sidecar first: the audio file appears last, already described.
        sidecar::write_text_atomic(sidecar::path_for(path), json);
        sidecar::commit_rename(tmp, path);
        break;
      }
      case FileFormat::kCsv: {
        const std::string json = formats::write_csv(tmp, recording, options);
        sidecar::write_text_atomic(sidecar::path_for(path), json);
        sidecar::commit_rename(tmp, path);
        break;
      }
    }
  } catch (...) {
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

}  // namespace damprig::acquisition
