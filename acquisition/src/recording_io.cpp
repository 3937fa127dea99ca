#include "damprig/acquisition/recording_io.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <hdf5.h>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "damprig/acquisition/recording_writer.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"
#include "formats.hpp"
#include "hdf5_layout.hpp"
#include "sidecar.hpp"

namespace damprig::acquisition {

void prepare_hdf5_for_process() noexcept {
  H5dont_atexit();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

FileFormat format_from_path(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".h5" || ext == ".hdf5") return FileFormat::kHdf5;
  if (ext == ".wav") return FileFormat::kWav;
  if (ext == ".flac") return FileFormat::kFlac;
  if (ext == ".csv" || ext == ".txt") return FileFormat::kCsv;
  if (ext == ".mat") return FileFormat::kMat;
  if (ext == ".uff" || ext == ".unv") return FileFormat::kUff;
  throw IoError(
      fmt::format("{}: unknown file extension '{}': use .h5/.hdf5, .wav, .flac, "
                  ".csv/.txt, .mat or .uff/.unv (TDMS and DXD are not read: docs/user-guide.md "
                  "says how to export them)",
                  path.string(), ext));
}

bool ReadOptions::any() const noexcept {
  return !dataset.empty() || sample_rate_hz > 0 || std::isfinite(rpm) || pinion_teeth > 0 ||
         gear_teeth > 0 || !channels.empty() || !unit.empty() || sensitivity_mv_per_g > 0 ||
         sensor_range > 0 || skip_rows >= 0 || !time_column.empty();
}

namespace {


Recording read_file(const std::filesystem::path& path, const ReadOptions& options) {
  const FileFormat format = format_from_path(path);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw IoError(fmt::format("{}: no such file", path.string()));
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw IoError(fmt::format("{}: not a regular file", path.string()));
  }
  if (!options.dataset.empty() && format != FileFormat::kHdf5 && format != FileFormat::kMat) {
    throw ConfigError(
        fmt::format("{}: --dataset applies to HDF5 and MAT files only", path.string()));
  }
  if ((options.skip_rows >= 0 || !options.time_column.empty()) && format != FileFormat::kCsv) {
    throw ConfigError(
        fmt::format("{}: --skip-rows and --time-column apply to CSV files only", path.string()));
  }
  switch (format) {
    case FileFormat::kHdf5:
      if (!options.dataset.empty() || !hdf5::is_damprig_file(path))
        return hdf5::read_foreign(path, {options.dataset, options.sample_rate_hz});
      return hdf5::read(path);
    case FileFormat::kWav:
    case FileFormat::kFlac:
      return formats::read_sndfile(path);
    case FileFormat::kCsv:
      return formats::read_csv(path, options);
    case FileFormat::kMat:
      return formats::read_mat(path, options);
    case FileFormat::kUff:
      return formats::read_uff(path);
  }
  throw IoError("unreachable");
}

std::string normalised_unit(const std::string& u) {
  if (u == "m/s^2" || u == "m/s2" || u == "m/s²" || u == "m s^-2") return "m/s^2";
  if (u == "g" || u == "G") return "g";
  if (u == "mV" || u == "mv") return "mV";
  return u;
}

}  // namespace

void apply_read_options(Recording& rec, const ReadOptions& o, const std::string& where) {
  auto& extra = rec.meta.extra;
  std::vector<ChannelInfo> ch = rec.data.channels();
  const std::size_t nch = ch.size();
  std::vector<std::string> given;
  if (o.sample_rate_hz > 0) {
    given.push_back(o.sample_rate_hz == rec.data.sample_rate_hz()
                        ? fmt::format("rate {:g} Hz", o.sample_rate_hz)
                        : fmt::format("rate {:g} Hz (the file says {:g})", o.sample_rate_hz,
                                      rec.data.sample_rate_hz()));
  }
  if (std::isfinite(o.rpm)) {
    if (!(o.rpm > 0)) throw ConfigError(fmt::format("--rpm {:g}: must be > 0", o.rpm));
    rec.meta.operating_point.rpm = o.rpm;
    given.push_back(fmt::format("rpm {:g}", o.rpm));
  }
  if (o.pinion_teeth > 0) {
    rec.meta.gears.pinion_teeth = o.pinion_teeth;
    given.push_back(fmt::format("pinion teeth {}", o.pinion_teeth));
  }
  if (o.gear_teeth > 0) {
    rec.meta.gears.gear_teeth = o.gear_teeth;
    given.push_back(fmt::format("gear teeth {}", o.gear_teeth));
  }
  if (!o.channels.empty()) {
    std::vector<std::string> roles;
    std::size_t b = 0;
    while (b <= o.channels.size()) {
      const auto e = std::min(o.channels.find(',', b), o.channels.size());
      roles.push_back(o.channels.substr(b, e - b));
      b = e + 1;
    }
    if (roles.size() != nch) {
      throw ConfigError(fmt::format("{}: --channels {} names {} roles for {} channels", where,
                                    o.channels, roles.size(), nch));
    }
    for (std::size_t c = 0; c < nch; ++c) {
      const auto& r = roles[c];
      if (r != "x" && r != "y" && r != "z" && r != "t" && r != "-") {
        throw ConfigError(fmt::format("--channels {}: '{}' is not one of x, y, z, t, -",
                                      o.channels, r));
      }
      ch[c].axis = r[0];
      if (r == "t" && !(ch[c].pulses_per_rev > 0)) ch[c].pulses_per_rev = 1.0;
      if (r != "t") ch[c].pulses_per_rev = 0.0;
    }
    extra.erase("import.axes");
    given.push_back("channels " + o.channels);
  }
  std::string unit = o.unit.empty() ? std::string() : normalised_unit(o.unit);
  if (!unit.empty() && unit != "m/s^2" && unit != "g" && unit != "mV") {
    throw ConfigError(fmt::format("--unit {}: must be m/s^2, g or mV", o.unit));
  }
  if (!unit.empty()) {
    extra.erase("import.unit");
    given.push_back("unit " + unit);
  }
  if (o.sensitivity_mv_per_g > 0) given.push_back(fmt::format("sensitivity {:g} mV/g", o.sensitivity_mv_per_g));
  if (o.sensor_range > 0) given.push_back(fmt::format("sensor range {:g}", o.sensor_range));
  // Values to m/s^2: g by standard gravity, mV through the sensitivity. A tacho keeps its unit.
  std::vector<std::string> converted;
  std::vector<double> factor(nch, 1.0);
  for (std::size_t c = 0; c < nch; ++c) {
    if (ch[c].axis == 't') continue;
    const std::string u = unit.empty() ? normalised_unit(ch[c].unit) : unit;
    const double sens = o.sensitivity_mv_per_g > 0 ? o.sensitivity_mv_per_g : ch[c].sensitivity_mv_per_g;
    if (o.sensitivity_mv_per_g > 0) ch[c].sensitivity_mv_per_g = o.sensitivity_mv_per_g;
    if (u == "g") {
      factor[c] = kStandardGravity;
    } else if (u == "mV") {
      if (!(sens > 0)) {
        throw ConfigError(fmt::format(
            "{}: channel {} is in mV and no sensitivity is known; give --sensitivity MV_PER_G",
            where, ch[c].name));
      }
      factor[c] = kStandardGravity / sens;
    }
    if (o.sensor_range > 0) ch[c].full_scale = o.sensor_range;
    if (factor[c] != 1.0) {
      converted.push_back(fmt::format("{} from {} (x {:.6g})", ch[c].name, u, factor[c]));
      ch[c].full_scale *= factor[c];
      ch[c].unit = "m/s^2";
    } else if (u == "m/s^2") {
      ch[c].unit = "m/s^2";
    }
  }
  // In place: a read recording can be an hour of samples, and a copy would double its memory.
  for (std::size_t c = 0; c < nch; ++c) {
    rec.data.info(c) = ch[c];
    if (factor[c] != 1.0) {
      for (double& v : rec.data.channel(c)) v *= factor[c];
    }
  }
  if (o.sample_rate_hz > 0 && o.sample_rate_hz != rec.data.sample_rate_hz()) {
    // The one change that needs a new block (the rate is fixed at construction).
    SignalBlock out(ch, rec.data.n_samples(), o.sample_rate_hz, rec.data.first_sample_index());
    for (std::size_t c = 0; c < nch; ++c) {
      const auto src = rec.data.channel(c);
      std::copy(src.begin(), src.end(), out.channel(c).begin());
    }
    rec.data = std::move(out);
  }
  if (!converted.empty())
    extra["import.converted"] = fmt::format("{} to m/s^2", fmt::join(converted, ", "));
  if (!given.empty()) extra["given"] = fmt::format("{}", fmt::join(given, "; "));
}

Recording read_recording(const std::filesystem::path& path, const ReadOptions& options) {
  Recording rec = read_file(path, options);
  apply_read_options(rec, options, path.string());
  return rec;
}

BlockTable read_block_table(const std::filesystem::path& path) {
  if (format_from_path(path) != FileFormat::kHdf5) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
      throw IoError(fmt::format("{}: no such file", path.string()));
    }
    return {};
  }
  // A file from other software has no block table.
  if (!hdf5::is_damprig_file(path)) return {};
  return hdf5::read_blocks(path);
}

namespace formats {

void write_hdf5(const std::filesystem::path& path, const Recording& rec, SampleType sample_type) {
  RecordingWriterOptions opt;
  // A whole-file write has no reader to protect; SWMR would only add flushes.
  opt.swmr = false;
  // The rename is the commit of a whole-file write; per-chunk fdatasync would only slow it.
  opt.fdatasync_every = 0;
  opt.stamp_provenance = false;
  opt.sample_type = sample_type;
  RecordingWriter w(path, rec.meta, rec.data.channels(), rec.data.sample_rate_hz(),
                    rec.data.first_sample_index(), opt);
  w.append(rec.data);
  for (const auto& g : rec.gaps) w.add_gap(g);
  w.close();
}

}  // namespace formats

SampleType resolved_sample_type(const WriteOptions& options, const Recording& recording) {
  if (options.sample_type.empty()) return recording.sample_type;
  if (options.sample_type == "float32") return SampleType::kFloat32;
  if (options.sample_type == "float64") return SampleType::kFloat64;
  throw ConfigError(
      fmt::format("sample type '{}': must be float32 or float64", options.sample_type));
}

void write_recording(const std::filesystem::path& path, const Recording& recording,
                     const WriteOptions& options) {
  const FileFormat format = format_from_path(path);
  const std::string where = path.string();
  if (format != FileFormat::kWav && format != FileFormat::kFlac) {
    if (options.pcm != "float" || options.pcm_full_scale != 0.0) {
      throw ConfigError(fmt::format("{}: PCM storage applies to WAV/FLAC only; {} stores {}", where,
                                    format == FileFormat::kCsv ? "CSV" : "HDF5 and MAT",
                                    format == FileFormat::kCsv ? "text" : "float32 or float64"));
    }
  }
  (void)resolved_sample_type(options, recording);  // a bad word fails before anything is written
  std::error_code ec;
  const auto parent = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  if (!std::filesystem::is_directory(parent, ec)) {
    throw IoError(fmt::format("{}: folder {} does not exist", where, parent.string()));
  }
  const auto tmp = sidecar::temp_path_for(path);
  try {
    switch (format) {
      case FileFormat::kHdf5:
        formats::write_hdf5(tmp, recording, resolved_sample_type(options, recording));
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
      case FileFormat::kMat:
        formats::write_mat(tmp, recording, options);
        sidecar::commit_rename(tmp, path);
        break;
      case FileFormat::kUff:
        throw ConfigError(fmt::format("{}: UFF is read, not written; write .h5, .mat, .csv, .wav "
                                      "or .flac",
                                      where));
    }
  } catch (...) {
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

}  // namespace damprig::acquisition
