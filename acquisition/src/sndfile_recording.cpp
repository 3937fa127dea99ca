// WAV and FLAC through libsndfile. Float WAV stores the physical values exactly; PCM stores
// integer counts with a per-channel full scale kept in the JSON sidecar.
#include <sndfile.h>

#include <cmath>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/version.hpp"
#include "formats.hpp"
#include "sidecar.hpp"

namespace damprig::acquisition::formats {
namespace {

struct SndfileCloser {
  void operator()(SNDFILE* f) const noexcept { sf_close(f); }
};
using Sndfile = std::unique_ptr<SNDFILE, SndfileCloser>;

int bits_of(const std::string& storage) { return storage == "pcm16" ? 16 : 24; }

// Smallest value of the 1-2-5 series whose PCM range holds `peak` without clipping.
double auto_full_scale(double peak, int bits) {
  const double need = peak / (1.0 - std::ldexp(1.0, -(bits - 1)));
  if (!(need > 0)) return 1.0;
  double decade = std::pow(10.0, std::floor(std::log10(need)));
  for (;;) {
    for (double m : {1.0, 2.0, 5.0}) {
      if (m * decade > need) return m * decade;
    }
    decade *= 10.0;
  }
}

std::string storage_of(int format) {
  switch (format & SF_FORMAT_SUBMASK) {
    case SF_FORMAT_FLOAT:
      return "float";
    case SF_FORMAT_DOUBLE:
      return "double";
    case SF_FORMAT_PCM_S8:
    case SF_FORMAT_PCM_U8:
      return "pcm8";
    case SF_FORMAT_PCM_16:
      return "pcm16";
    case SF_FORMAT_PCM_24:
      return "pcm24";
    case SF_FORMAT_PCM_32:
      return "pcm32";
    default:
      return "other";
  }
}

// Bits of a PCM storage word; 0 for float storage and for encodings that are not linear PCM.
int pcm_bits(const std::string& storage) {
  if (storage == "pcm8") return 8;
  if (storage == "pcm16") return 16;
  if (storage == "pcm24") return 24;
  if (storage == "pcm32") return 32;
  return 0;
}

}  // namespace

std::string write_sndfile(const std::filesystem::path& tmp_audio,
                          const std::filesystem::path& final_path, FileFormat format,
                          const Recording& rec, const WriteOptions& options) {
  const std::string where = final_path.string();
  const SignalBlock& d = rec.data;
  const std::size_t nc = d.n_channels();
  const std::size_t n = d.n_samples();
  if (options.pcm != "float" && options.pcm != "pcm16" && options.pcm != "pcm24") {
    throw ConfigError(
        fmt::format("{}: pcm = \"{}\": must be one of float, pcm16, pcm24", where, options.pcm));
  }
  if (format == FileFormat::kFlac && options.pcm == "float") {
    throw ConfigError(fmt::format(
        "{}: FLAC stores integers only: choose pcm16 or pcm24 (float is WAV only)", where));
  }
  if (options.pcm == "float" && options.pcm_full_scale != 0.0) {
    throw ConfigError(fmt::format("{}: a PCM full scale applies to pcm16/pcm24 only", where));
  }
  if (!(options.pcm_full_scale >= 0.0 && std::isfinite(options.pcm_full_scale))) {
    throw ConfigError(fmt::format("{}: pcm full scale {}: must be finite and >= 0", where,
                                  options.pcm_full_scale));
  }
  const double rate = d.sample_rate_hz();
  if (std::abs(rate - std::round(rate)) > 0.0) {
    log_info(
        fmt::format("{}: the audio header holds an integer rate ({} Hz); the exact {} Hz "
                    "is kept in the sidecar",
                    where, std::lround(rate), rate));
  }
  const bool pcm = options.pcm != "float";
  const int bits = pcm ? bits_of(options.pcm) : 32;
  // A float64 recording goes to a double WAV, so a copy does not round it.
  const bool dbl = !pcm && resolved_sample_type(options, rec) == SampleType::kFloat64;
  if (dbl && format == FileFormat::kFlac) {
    throw ConfigError(fmt::format("{}: FLAC stores integers only", where));
  }

  sidecar::Contents sc = sidecar::contents_of(rec, dbl ? "double" : options.pcm,
                                              pcm ? "" : dbl ? "float64" : "float32");
  std::vector<double> inv_lsb(nc, 1.0);
  if (pcm) {
    // PCM cannot hold NaN: refuse rather than invent a value for a lost sample.
    for (std::size_t c = 0; c < nc; ++c) {
      const auto x = d.channel(c);
      double peak = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(x[i])) {
          throw DataError(fmt::format(
              "{}: channel {} ('{}') sample {} (t = {} s) is {}: PCM cannot store non-finite "
              "values; write float WAV or HDF5",
              where, c, d.info(c).name, i, d.time_s(i), x[i]));
        }
        peak = std::max(peak, std::abs(x[i]));
      }
      const double fs =
          options.pcm_full_scale > 0 ? options.pcm_full_scale : auto_full_scale(peak, bits);
      const double lsb = std::ldexp(fs, -(bits - 1));
      sc.pcm.push_back({fs, lsb});
      inv_lsb[c] = 1.0 / lsb;
    }
  }

  SF_INFO info{};
  info.samplerate = static_cast<int>(std::lround(rate));
  info.channels = static_cast<int>(nc);
  info.format = (format == FileFormat::kFlac ? SF_FORMAT_FLAC : SF_FORMAT_WAV) |
                (dbl          ? SF_FORMAT_DOUBLE
                 : !pcm       ? SF_FORMAT_FLOAT
                 : bits == 16 ? SF_FORMAT_PCM_16
                              : SF_FORMAT_PCM_24);
  if (!sf_format_check(&info)) {
    throw ConfigError(fmt::format("{}: libsndfile cannot store {} channels of {} at {} Hz", where,
                                  nc, options.pcm, info.samplerate));
  }
  Sndfile f(sf_open(tmp_audio.c_str(), SFM_WRITE, &info));
  if (!f) {
    throw IoError(fmt::format("{}: cannot create: {}", where, sf_strerror(nullptr)));
  }
  // Counts are written as doubles without normalisation; out-of-range values clamp.
  sf_command(f.get(), SFC_SET_NORM_DOUBLE, nullptr, SF_FALSE);
  sf_command(f.get(), SFC_SET_CLIPPING, nullptr, SF_TRUE);
  nlohmann::json comment{
      {"damprig", kVersion},       {"sidecar", sidecar::path_for(final_path).filename().string()},
      {"rig_id", rec.meta.rig_id}, {"condition_id", rec.meta.condition_id},
      {"trial", rec.meta.trial},   {"storage", sc.storage}};
  if (std::isfinite(rec.meta.operating_point.rpm)) comment["rpm"] = rec.meta.operating_point.rpm;
  nlohmann::json fs_list = nlohmann::json::array();
  for (const auto& p : sc.pcm) fs_list.push_back(p.full_scale);
  if (pcm) comment["full_scale"] = fs_list;
  if (nc > 0) comment["unit"] = d.info(0).unit;
  const std::string comment_text = comment.dump();
  sf_set_string(f.get(), SF_STR_COMMENT, comment_text.c_str());
  sf_set_string(f.get(), SF_STR_SOFTWARE, fmt::format("damprig {}", kVersion).c_str());

  const double max_count = std::ldexp(1.0, bits - 1) - 1.0;
  std::int64_t clipped = 0;
  const std::size_t block = 4096;
  std::vector<double> buf(block * nc);
  for (std::size_t i0 = 0; i0 < n; i0 += block) {
    const std::size_t k = std::min(block, n - i0);
    for (std::size_t c = 0; c < nc; ++c) {
      const auto x = d.channel(c);
      for (std::size_t i = 0; i < k; ++i) {
        double v = x[i0 + i];
        if (pcm) {
          v = std::nearbyint(v * inv_lsb[c]);
          if (std::abs(v) > max_count) ++clipped;
        }
        buf[i * nc + c] = v;
      }
    }
    if (sf_writef_double(f.get(), buf.data(), static_cast<sf_count_t>(k)) !=
        static_cast<sf_count_t>(k)) {
      throw IoError(fmt::format("{}: write failed: {}", where, sf_strerror(f.get())));
    }
  }
  if (sf_close(f.release()) != 0) throw IoError(fmt::format("{}: cannot close", where));
  if (clipped > 0) {
    log_warning(
        fmt::format("{}: {} samples exceeded the PCM full scale and were clipped", where, clipped));
  }
  return sidecar::to_json(sc).dump(2);
}

Recording read_sndfile(const std::filesystem::path& path) {
  const std::string where = path.string();
  SF_INFO info{};
  Sndfile f(sf_open(path.c_str(), SFM_READ, &info));
  if (!f) {
    throw IoError(fmt::format("{}: not a readable WAV/FLAC file: {}", where, sf_strerror(nullptr)));
  }
  const auto sc = sidecar::read(path);
  const std::size_t nc = static_cast<std::size_t>(info.channels);
  const std::size_t n = static_cast<std::size_t>(info.frames);
  const std::string file_storage = storage_of(info.format);
  const int bits = pcm_bits(file_storage);
  if (file_storage == "other") {
    throw DataError(fmt::format(
        "{}: the audio is not linear PCM or float (encoding 0x{:x}); convert it to PCM or "
        "float WAV first",
        where, info.format & SF_FORMAT_SUBMASK));
  }
  Recording rec;
  rec.sample_type = file_storage == "double" ? SampleType::kFloat64 : SampleType::kFloat32;
  // A 32-bit PCM word holds more than a float32's 24-bit mantissa.
  if (bits == 32) rec.sample_type = SampleType::kFloat64;
  std::vector<ChannelInfo> channels = nc == 3 ? triaxial_channels() : std::vector<ChannelInfo>(nc);
  if (nc != 3) {
    for (std::size_t c = 0; c < nc; ++c) channels[c].name = fmt::format("ch{}", c);
  }
  double rate = info.samplerate;
  std::int64_t first = 0;
  // PCM: physical = count * lsb. Without a stated full scale the values stay fractions of
  // full scale (unit FS), and full scale is 1.
  std::vector<double> lsb(nc, 1.0);
  std::vector<double> pcm_full_scale(nc, 1.0);
  bool normalise = bits > 0;
  if (sc) {
    const std::string sp = sidecar::path_for(path).string();
    if (!sc->channels.empty() && sc->channels.size() != nc) {
      throw DataError(fmt::format("{}: sidecar {} lists {} channels, the file has {}", where, sp,
                                  sc->channels.size(), nc));
    }
    if (sc->sample_rate_hz > 0 && std::lround(sc->sample_rate_hz) != info.samplerate) {
      throw DataError(
          fmt::format("{}: sample-rate mismatch: the header says {} Hz, the sidecar {} says {} Hz",
                      where, info.samplerate, sp, sc->sample_rate_hz));
    }
    if (sc->n_frames >= 0 && static_cast<std::size_t>(sc->n_frames) != n) {
      throw DataError(fmt::format("{}: the file holds {} frames, its sidecar {} says {}", where, n,
                                  sp, sc->n_frames));
    }
    if (!sc->storage.empty() && sc->storage != file_storage) {
      throw DataError(fmt::format("{}: the file stores {}, its sidecar {} says {}", where,
                                  file_storage, sp, sc->storage));
    }
    if (bits > 0 && !sc->pcm.empty()) {
      if (sc->pcm.size() != nc) {
        throw DataError(fmt::format("{}: sidecar {} gives a PCM full scale for {} of {} channels",
                                    where, sp, sc->pcm.size(), nc));
      }
      for (std::size_t c = 0; c < nc; ++c) {
        const auto& p = sc->pcm[c];
        lsb[c] = p.lsb > 0 ? p.lsb : std::ldexp(p.full_scale, -(bits - 1));
        pcm_full_scale[c] = p.full_scale > 0 ? p.full_scale : std::ldexp(p.lsb, bits - 1);
      }
      normalise = false;
    }
    if (sc->sample_rate_hz > 0) rate = sc->sample_rate_hz;
    first = sc->first_sample_index;
    if (!sc->channels.empty()) channels = sc->channels;
    rec.meta = sc->meta;
    rec.gaps = sc->gaps;
  } else {
    rec.meta.source = "file://" + where;
    log_info(fmt::format(
        "{}: no sidecar {}: using defaults ({} channels {}, {} Hz from the header, {})", where,
        sidecar::path_for(path).filename().string(), nc, nc == 3 ? "acc_x/y/z" : "ch0..",
        info.samplerate,
        normalise ? "PCM values as a fraction of full scale, unit FS" : "float values in m/s^2"));
  }
  if (normalise) {
    for (auto& ci : channels) ci.unit = "FS";
  }
  if (bits > 0) {
    // PCM clips at its integer limits whatever else is known: the channel's full scale is
    // the PCM range (or the sensor's own range, when that is lower).
    for (std::size_t c = 0; c < nc; ++c) {
      auto& ci = channels[c];
      if (!(ci.full_scale > 0) || pcm_full_scale[c] < ci.full_scale) ci.full_scale = pcm_full_scale[c];
    }
  }
  sf_command(f.get(), SFC_SET_NORM_DOUBLE, nullptr, normalise ? SF_TRUE : SF_FALSE);
  rec.data = SignalBlock(channels, n, rate, first);
  const std::size_t block = 4096;
  std::vector<double> buf(block * nc);
  for (std::size_t i0 = 0; i0 < n; i0 += block) {
    const std::size_t k = std::min(block, n - i0);
    if (sf_readf_double(f.get(), buf.data(), static_cast<sf_count_t>(k)) !=
        static_cast<sf_count_t>(k)) {
      throw IoError(fmt::format("{}: truncated: frames {}..{} cannot be read", where, i0, i0 + k));
    }
    for (std::size_t c = 0; c < nc; ++c) {
      auto x = rec.data.channel(c);
      for (std::size_t i = 0; i < k; ++i) x[i0 + i] = buf[i * nc + c] * lsb[c];
    }
  }
  return rec;
}

}  // namespace damprig::acquisition::formats
