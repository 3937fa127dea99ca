#include "damprig/acquisition/drivers.hpp"

#include <algorithm>
#include <thread>

#include <fmt/format.h>

#include "damprig/acquisition/alsa_driver.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/signal_generator.hpp"
#include "damprig/acquisition/udp_sensor.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::acquisition {
namespace {

// Paces reads against the monotonic clock from the sample index, so pacing never drifts.
class Pacer {
 public:
  void start(double rate_hz) {
    rate_ = rate_hz;
    t0_ = std::chrono::steady_clock::now();
  }
  void wait_until_available(std::int64_t end_index) const {
    std::this_thread::sleep_until(t0_ + std::chrono::duration<double>(end_index / rate_));
  }

 private:
  double rate_ = 1.0;
  std::chrono::steady_clock::time_point t0_;
};

class SiggenDriver final : public Driver {
 public:
  explicit SiggenDriver(const Uri& uri) : gen_(make_spec(uri)) {
    block_ = static_cast<std::size_t>(uri.number("block", 512));
    if (block_ < 1 || block_ > (1u << 20)) {
      throw ConfigError(fmt::format("'{}': block must be in [1, 1048576]", uri.text));
    }
    paced_ = uri.number("paced", 0) != 0;
    const double dur = uri.number("duration_s", 0);
    end_ = dur > 0 ? static_cast<std::int64_t>(std::llround(dur * gen_.spec().sample_rate_hz)) : -1;
    drop_every_ = static_cast<std::int64_t>(uri.number("drop_every", 0));
    drop_frames_ = static_cast<std::int64_t>(uri.number("drop_frames", 0));
    desc_.channels = gen_.channels();
    desc_.sample_rate_hz = gen_.spec().sample_rate_hz;
    desc_.uri = uri.text;
    desc_.driver = "siggen";
    desc_.model = "damprig signal generator";
    desc_.serial = gen_.spec().sensor_id;
    desc_.block_frames = block_;
    desc_.paced = paced_;
    desc_.finite = end_ >= 0;
  }

  static SignalSpec make_spec(const Uri& uri) {
    uri.check_keys({"rpm", "teeth", "noise_m_per_s2", "seed", "block", "paced", "duration_s",
                    "drop_every", "drop_frames", "rate_hz", "h1_m_per_s2", "dc_m_per_s2", "tacho"});
    SignalSpec s;
    s.sample_rate_hz = uri.number("rate_hz", 5120.0);
    s.mesh.rpm = uri.number("rpm", 600.0);
    s.mesh.teeth = static_cast<int>(uri.number("teeth", 31));
    const double h1 = uri.number("h1_m_per_s2", 1.0);
    s.mesh.harmonic_amplitudes_m_per_s2 = {h1, 0.5 * h1, 0.25 * h1};
    s.seed = static_cast<std::uint64_t>(uri.number("seed", 1));
    for (auto& a : s.axes) {
      a.white_noise_rms_m_per_s2 = uri.number("noise_m_per_s2", 0.05);
      a.dc_m_per_s2 = uri.number("dc_m_per_s2", 0.0);
    }
    // tacho=N adds a key-phasor channel of N pulses per revolution of the mesh shaft.
    if (const double ppr = uri.number("tacho", 0); ppr > 0) {
      s.tacho_pulses_per_rev = ppr;
      s.axes.push_back({'t', {}, 0.0});
    }
    return s;
  }

  // The generator knows its speed and teeth: a recording of it carries them, so its mesh
  // orders are found without --rpm / --pinion-teeth.
  std::optional<RecordingMeta> source_metadata() const override {
    RecordingMeta m;
    if (gen_.spec().mesh.rpm > 0) {  // rpm = 0: noise only, no shaft to name
      m.operating_point.rpm = gen_.spec().mesh.rpm;
      m.gears.pinion_teeth = gen_.spec().mesh.teeth;
    }
    m.source = desc_.uri;
    return m;
  }

  StreamDescriptor describe() const override { return desc_; }
  void start() override {
    if (started_) return;
    started_ = true;
    pacer_.start(desc_.sample_rate_hz);
  }
  void stop() noexcept override { started_ = false; }

  ReadResult read(SignalBlock& block, std::chrono::milliseconds) override {
    ReadResult r;
    const std::int64_t next = gen_.next_sample_index();
    if (!started_ || (end_ >= 0 && next >= end_)) {
      block.resize(0);
      r.status = started_ ? ReadStatus::kEndOfStream : ReadStatus::kTimeout;
      return r;
    }
    std::size_t n = block_;
    if (end_ >= 0) n = static_cast<std::size_t>(std::min<std::int64_t>(n, end_ - next));
    if (block.n_samples() != n || block.n_channels() != desc_.channels.size()) {
      block = SignalBlock(desc_.channels, n, desc_.sample_rate_hz, next);
    }
    if (paced_) pacer_.wait_until_available(next + static_cast<std::int64_t>(n));
    r.host_mono_ns = monotonic_ns();
    r.host_utc_ns = realtime_ns();
    r.status = ReadStatus::kOk;
    ++blocks_;
    if (drop_every_ > 0 && drop_frames_ > 0 && blocks_ % drop_every_ == 0) {
      // Simulated device FIFO overflow: the frames are generated (time passes) and lost.
      SignalBlock lost(desc_.channels, static_cast<std::size_t>(drop_frames_),
                       desc_.sample_rate_hz);
      gen_.fill(lost);
      r.gaps.push_back({next, drop_frames_, GapCause::kDeviceOverrun});
      r.status = ReadStatus::kOverrun;
    }
    gen_.fill(block);
    return r;
  }

 private:
  SignalGenerator gen_;
  StreamDescriptor desc_;
  std::size_t block_ = 512;
  bool paced_ = false;
  bool started_ = false;
  std::int64_t end_ = -1;
  std::int64_t drop_every_ = 0, drop_frames_ = 0, blocks_ = 0;
  Pacer pacer_;
};

class FileDriver final : public Driver {
 public:
  explicit FileDriver(const Uri& uri) {
    uri.check_keys({"paced", "block"});
    rec_ = read_recording(uri.target);
    block_ = static_cast<std::size_t>(uri.number("block", 512));
    if (block_ < 1) throw ConfigError(fmt::format("'{}': block must be >= 1", uri.text));
    paced_ = uri.number("paced", 0) != 0;
    desc_.channels = rec_.data.channels();
    desc_.sample_rate_hz = rec_.data.sample_rate_hz();
    desc_.uri = uri.text;
    desc_.driver = "file";
    desc_.model = "replay of " + uri.target;
    desc_.block_frames = block_;
    desc_.paced = paced_;
    desc_.finite = true;
    std::sort(rec_.gaps.begin(), rec_.gaps.end(),
              [](const Gap& a, const Gap& b) { return a.start_index < b.start_index; });
  }

  std::optional<RecordingMeta> source_metadata() const override { return rec_.meta; }

  StreamDescriptor describe() const override { return desc_; }
  void start() override {
    if (started_) return;
    started_ = true;
    pacer_.start(desc_.sample_rate_hz);
  }
  void stop() noexcept override { started_ = false; }

  ReadResult read(SignalBlock& block, std::chrono::milliseconds) override {
    ReadResult r;
    const std::int64_t first = rec_.data.first_sample_index();
    const std::int64_t total = static_cast<std::int64_t>(rec_.data.n_samples());
    if (!started_ || pos_ >= total) {
      block.resize(0);
      r.status = started_ ? ReadStatus::kEndOfStream : ReadStatus::kTimeout;
      return r;
    }
    // A recorded gap is replayed as a gap, not as its NaN rows.
    while (gap_i_ < rec_.gaps.size() && rec_.gaps[gap_i_].start_index - first <= pos_) {
      const Gap& g = rec_.gaps[gap_i_++];
      const std::int64_t end = g.start_index - first + g.length;
      if (end <= pos_) continue;
      r.gaps.push_back({first + pos_, end - pos_, g.cause});
      pos_ = std::min(end, total);
      r.status = ReadStatus::kOverrun;
    }
    std::int64_t n = std::min<std::int64_t>(static_cast<std::int64_t>(block_), total - pos_);
    if (gap_i_ < rec_.gaps.size()) n = std::min(n, rec_.gaps[gap_i_].start_index - first - pos_);
    if (n <= 0) {
      block.resize(0);
      if (r.gaps.empty()) r.status = ReadStatus::kEndOfStream;
      return r;
    }
    if (paced_) pacer_.wait_until_available(pos_ + n);
    block = rec_.data.slice(static_cast<std::size_t>(pos_), static_cast<std::size_t>(n));
    r.host_mono_ns = monotonic_ns();
    r.host_utc_ns = realtime_ns();
    if (r.gaps.empty()) r.status = ReadStatus::kOk;
    pos_ += n;
    return r;
  }

 private:
  Recording rec_;
  StreamDescriptor desc_;
  std::size_t block_ = 512;
  bool paced_ = false;
  bool started_ = false;
  std::int64_t pos_ = 0;
  std::size_t gap_i_ = 0;
  Pacer pacer_;
};

}  // namespace

std::unique_ptr<Driver> open_siggen_driver(const Uri& uri) {
  return std::make_unique<SiggenDriver>(uri);
}

std::unique_ptr<Driver> open_file_driver(const Uri& uri) {
  return std::make_unique<FileDriver>(uri);
}

void register_acquisition_drivers(DriverRegistry& registry) {
  registry.add("siggen", "signal generator: gear-mesh harmonics, sidebands, noise (known spectrum)",
               open_siggen_driver);
  registry.add("file", "replay of an HDF5, WAV/FLAC or CSV recording", open_file_driver);
  registry.add("udp", "network tri-axial sensor (ACC1 frames, docs/sensor-protocol.md)",
               open_udp_driver);
  registry.add("alsa", "ALSA PCM capture (USB IEPE interfaces appear as sound cards)",
               open_alsa_driver);
}

}  // namespace damprig::acquisition
