#include "damprig/acquisition/alsa_driver.hpp"

#include <alsa/asoundlib.h>

#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::acquisition {
namespace {


std::vector<double> parse_list(const Uri& uri, const std::string& key, std::size_t n,
                               double fallback) {
  const std::string text = uri.get(key, "");
  std::vector<double> out;
  if (text.empty()) return std::vector<double>(n, fallback);
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || *end != '\0' || !(v > 0)) {
      throw ConfigError(
          fmt::format("'{}': {} item '{}' must be a number > 0", uri.text, key, item));
    }
    out.push_back(v);
  }
  if (out.size() == 1) out.resize(n, out[0]);
  if (out.size() != n) {
    throw ConfigError(
        fmt::format("'{}': {} has {} values for {} channels", uri.text, key, out.size(), n));
  }
  return out;
}

class AlsaDriver final : public Driver {
 public:
  explicit AlsaDriver(const Uri& uri) : uri_(uri) {
    uri.check_keys({"channels", "rate_hz", "format", "period", "sensitivity_mv_per_g",
                    "full_scale_v", "frames", "config"});
    const int nch = static_cast<int>(uri.number("channels", 3));
    if (nch < 1 || nch > 32)
      throw ConfigError(fmt::format("'{}': channels must be in [1, 32]", uri.text));
    rate_ = static_cast<unsigned>(uri.number("rate_hz", 5120));
    period_ = static_cast<snd_pcm_uframes_t>(uri.number("period", 512));
    max_frames_ = static_cast<std::int64_t>(uri.number("frames", -1));
    const std::string fmt_name = uri.get("format", "S32_LE");
    if (fmt_name == "S16_LE") {
      format_ = SND_PCM_FORMAT_S16_LE;
      bits_ = 16;
    } else if (fmt_name == "S32_LE") {
      format_ = SND_PCM_FORMAT_S32_LE;
      bits_ = 32;
    } else {
      throw ConfigError(fmt::format("'{}': format must be S16_LE or S32_LE", uri.text));
    }
    const auto sens = parse_list(uri, "sensitivity_mv_per_g", nch, 100.0);
    const double fs_v = uri.number("full_scale_v", 5.0);
    if (!(fs_v > 0)) throw ConfigError(fmt::format("'{}': full_scale_v must be > 0", uri.text));

    desc_.channels = nch == 3 ? triaxial_channels() : std::vector<ChannelInfo>(nch);
    for (int c = 0; c < nch; ++c) {
      auto& ch = desc_.channels[c];
      if (ch.name.empty()) ch.name = fmt::format("ch{}", c);
      ch.sensitivity_mv_per_g = sens[c];
      ch.scale = fs_v / std::ldexp(1.0, bits_ - 1) / (sens[c] / 1000.0) * kStandardGravity;
      ch.full_scale = fs_v / (sens[c] / 1000.0) * kStandardGravity;
    }
    desc_.sample_rate_hz = rate_;
    desc_.uri = uri.text;
    desc_.driver = "alsa";
    desc_.model = uri.target;
    desc_.block_frames = period_;
    desc_.finite = max_frames_ >= 0;
    open_pcm();
  }

  ~AlsaDriver() override {
    stop();
    if (pcm_) snd_pcm_close(pcm_);
    if (config_) snd_config_delete(config_);
  }

  StreamDescriptor describe() const override { return desc_; }

  void start() override {
    if (started_) return;
    const int rc = snd_pcm_start(pcm_);
    if (rc < 0 && rc != -EBADFD) {
      throw DeviceError(fmt::format("'{}': cannot start capture: {}", uri_.text, snd_strerror(rc)));
    }
    started_ = true;
  }

  void stop() noexcept override {
    if (!started_) return;
    snd_pcm_drop(pcm_);
    started_ = false;
  }

  ReadResult read(SignalBlock& block, std::chrono::milliseconds timeout) override {
    ReadResult r;
    if (max_frames_ >= 0 && next_index_ >= max_frames_) {
      block.resize(0);
      r.status = ReadStatus::kEndOfStream;
      return r;
    }
    if (snd_pcm_wait(pcm_, static_cast<int>(timeout.count())) == 0) {
      block.resize(0);
      return r;  // timeout
    }
    snd_pcm_uframes_t want = period_;
    if (max_frames_ >= 0) {
      want = std::min<snd_pcm_uframes_t>(want,
                                         static_cast<snd_pcm_uframes_t>(max_frames_ - next_index_));
    }
    const std::size_t nch = desc_.channels.size();
    raw_.resize(want * nch * (bits_ / 8));
    snd_pcm_sframes_t got = snd_pcm_readi(pcm_, raw_.data(), want);
    if (got == -EPIPE || got == -ESTRPIPE) {
      // Overrun: the device dropped frames. ALSA does not count them; estimate from time.
      const std::int64_t now = monotonic_ns();
      snd_pcm_recover(pcm_, static_cast<int>(got), 1);
      snd_pcm_start(pcm_);
      const double elapsed = static_cast<double>(now - last_read_ns_) * 1e-9;
      const auto lost = std::max<std::int64_t>(
          1, std::llround(elapsed * rate_) - static_cast<std::int64_t>(period_));
      r.gaps.push_back({next_index_, lost, GapCause::kDeviceOverrun});
      next_index_ += lost;
      r.status = ReadStatus::kOverrun;
      block.resize(0);
      return r;
    }
    if (got < 0) {
      block.resize(0);
      r.status = ReadStatus::kDisconnected;
      return r;
    }
    r.host_mono_ns = last_read_ns_ = monotonic_ns();
    r.host_utc_ns = realtime_ns();
    block = SignalBlock(desc_.channels, static_cast<std::size_t>(got), desc_.sample_rate_hz,
                        next_index_);
    bool clipped = false;
    const double full = std::ldexp(1.0, bits_ - 1);
    for (std::size_t c = 0; c < nch; ++c) {
      auto dst = block.channel(c);
      const double s = desc_.channels[c].scale;
      for (snd_pcm_sframes_t i = 0; i < got; ++i) {
        double counts;
        if (bits_ == 16) {
          counts = reinterpret_cast<const std::int16_t*>(raw_.data())[i * nch + c];
        } else {
          counts = reinterpret_cast<const std::int32_t*>(raw_.data())[i * nch + c];
        }
        clipped |= counts >= full - 1 || counts <= -full;
        dst[static_cast<std::size_t>(i)] = s * counts;
      }
    }
    if (clipped) r.flags |= kFlagClipped;
    next_index_ += got;
    r.status = ReadStatus::kOk;
    return r;
  }

 private:
  void open_pcm() {
    int rc;
    const std::string cfg_file = uri_.get("config", "");
    if (!cfg_file.empty()) {
      // A private configuration: nothing global changes, and no sound card is needed.
      snd_input_t* in = nullptr;
      if ((rc = snd_input_stdio_open(&in, cfg_file.c_str(), "r")) < 0) {
        throw DeviceError(fmt::format("'{}': cannot read ALSA config {}: {}", uri_.text, cfg_file,
                                      snd_strerror(rc)));
      }
      snd_config_top(&config_);
      rc = snd_config_load(config_, in);
      snd_input_close(in);
      if (rc < 0) {
        throw DeviceError(
            fmt::format("'{}': bad ALSA config {}: {}", uri_.text, cfg_file, snd_strerror(rc)));
      }
      rc = snd_pcm_open_lconf(&pcm_, uri_.target.c_str(), SND_PCM_STREAM_CAPTURE, 0, config_);
    } else {
      rc = snd_pcm_open(&pcm_, uri_.target.c_str(), SND_PCM_STREAM_CAPTURE,
                        SND_PCM_NO_AUTO_RESAMPLE);
    }
    if (rc < 0) {
      throw DeviceError(
          fmt::format("'{}': cannot open PCM '{}': {}", uri_.text, uri_.target, snd_strerror(rc)));
    }
    snd_pcm_hw_params_t* hw = nullptr;
    snd_pcm_hw_params_alloca(&hw);
    snd_pcm_hw_params_any(pcm_, hw);
    auto check = [&](int code, const char* what) {
      if (code < 0) {
        throw DeviceError(
            fmt::format("'{}': device refuses {}: {}", uri_.text, what, snd_strerror(code)));
      }
    };
    check(snd_pcm_hw_params_set_access(pcm_, hw, SND_PCM_ACCESS_RW_INTERLEAVED),
          "interleaved access");
    check(snd_pcm_hw_params_set_format(pcm_, hw, format_), "the sample format");
    check(snd_pcm_hw_params_set_channels(pcm_, hw, static_cast<unsigned>(desc_.channels.size())),
          "the channel count");
    check(snd_pcm_hw_params_set_rate_resample(pcm_, hw, 0), "disabling resampling");
    check(snd_pcm_hw_params_set_rate(pcm_, hw, rate_, 0),
          fmt::format("{} Hz exactly", rate_).c_str());
    snd_pcm_uframes_t period = period_;
    int dir = 0;
    snd_pcm_hw_params_set_period_size_near(pcm_, hw, &period, &dir);
    snd_pcm_uframes_t buffer = period * 16;
    snd_pcm_hw_params_set_buffer_size_near(pcm_, hw, &buffer);
    check(snd_pcm_hw_params(pcm_, hw), "the hardware parameters");
    check(snd_pcm_prepare(pcm_), "prepare");
    last_read_ns_ = monotonic_ns();
  }

  Uri uri_;
  StreamDescriptor desc_;
  snd_pcm_t* pcm_ = nullptr;
  snd_config_t* config_ = nullptr;
  snd_pcm_format_t format_ = SND_PCM_FORMAT_S32_LE;
  int bits_ = 32;
  unsigned rate_ = 5120;
  snd_pcm_uframes_t period_ = 512;
  std::int64_t max_frames_ = -1;
  std::int64_t next_index_ = 0;
  std::int64_t last_read_ns_ = 0;
  bool started_ = false;
  std::vector<std::uint8_t> raw_;
};

}  // namespace

std::unique_ptr<Driver> open_alsa_driver(const Uri& uri) {
  return std::make_unique<AlsaDriver>(uri);
}

}  // namespace damprig::acquisition
