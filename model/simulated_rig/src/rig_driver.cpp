#include "damprig/simulated_rig/rig_driver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/random.hpp"
#include "damprig/scene/coupled_scene.hpp"

namespace damprig::simulated_rig {

using namespace damprig::gear;
using namespace damprig::damper;
using namespace damprig::scene;
namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos <= s.size()) {
    const auto e = s.find(sep, pos);
    const std::string item = s.substr(pos, e - pos);
    if (!item.empty()) out.push_back(item);
    if (e == std::string::npos) break;
    pos = e + 1;
  }
  return out;
}

struct RigSetup {
  ConfigDocument doc;
  SceneSpec spec;
  double nominal_rpm = 0;  ///< set point before jitter (input shaft)
  double nominal_load_n_m = kNaN;
  double nominal_power_w = kNaN;
  std::optional<DamperLevel> level;
};

// The scene document with the URI's overrides and this trial's operating-point jitter
// written into it, so the recording's config_toml is exactly what ran.
RigSetup setup_from(const Uri& uri) {
  uri.check_keys({"rpm", "load_n_m", "damper", "level", "trial", "seed", "jitter", "load_jitter",
                  "duration_s", "paced", "block", "set", "tacho"});
  if (uri.target.empty()) {
    throw ConfigError(fmt::format("'{}': expected rig://SCENE.toml", uri.text));
  }
  RigSetup r;
  r.doc = load_config_file(uri.target);
  const auto trial = static_cast<std::int64_t>(uri.number("trial", 1));
  if (trial < 1) throw ConfigError(fmt::format("'{}': trial must be >= 1", uri.text));
  const double seed_d = uri.number("seed", static_cast<double>(trial));
  if (!(seed_d >= 0) || seed_d != std::floor(seed_d)) {
    throw ConfigError(fmt::format("'{}': seed must be a non-negative integer", uri.text));
  }
  const auto seed = static_cast<std::uint64_t>(seed_d);
  const double jitter = uri.number("jitter", 0.002);
  const double load_jitter = uri.number("load_jitter", 0.01);
  if (!(jitter >= 0 && jitter < 0.1) || !(load_jitter >= 0 && load_jitter < 0.5)) {
    throw ConfigError(fmt::format(
        "'{}': jitter must be in [0, 0.1) and load_jitter in [0, 0.5) (relative standard "
        "deviations)",
        uri.text));
  }

  SceneOverrides ov;
  if (uri.query.count("set")) ov.set = split(uri.get("set", ""), ';');
  if (uri.query.count("rpm")) ov.rpm = uri.number("rpm", 0);
  ov.seed = seed;
  if (uri.query.count("damper")) {
    ov.set.push_back(fmt::format("damper.kind=\"{}\"", uri.get("damper", "")));
  }
  apply_scene_overrides(r.doc, ov);
  toml::table* op = r.doc.root["operating"].as_table();
  if (op == nullptr) throw ConfigError(r.doc.source + ": [operating] must be a table");
  if (uri.query.count("load_n_m")) {
    const double t = uri.number("load_n_m", 0);
    if (!(t >= 0)) throw ConfigError(fmt::format("'{}': load_n_m must be >= 0", uri.text));
    op->erase("power_w");
    op->insert_or_assign("load_torque_n_m", t);
  }
  // Validate before jitter so an error names the user's value, not a perturbed one.
  const SceneSpec plain = load_scene(r.doc);
  r.nominal_rpm = plain.operating.profile_rpm.front();
  if (plain.operating.load_torque_n_m > 0) r.nominal_load_n_m = plain.operating.load_torque_n_m;
  if (plain.operating.power_w > 0) r.nominal_power_w = plain.operating.power_w;

  // A bench never repeats its operating point exactly: the drive's speed regulation and the
  // brake's torque scatter from trial to trial. The seed makes the scatter reproducible.
  Rng rng(seed * 0x9E3779B97F4A7C15ull + 12345u);
  const double fs = 1.0 + jitter * rng.normal();
  const double fl = 1.0 + load_jitter * rng.normal();
  if (op->contains("profile_rpm")) {
    toml::array a;
    for (double v : plain.operating.profile_rpm) a.push_back(v * fs);
    op->insert_or_assign("profile_rpm", a);
  } else {
    op->insert_or_assign("rpm", plain.operating.profile_rpm.front() * fs);
  }
  if (plain.operating.power_w > 0) op->insert_or_assign("power_w", plain.operating.power_w * fl);
  if (plain.operating.load_torque_n_m > 0) {
    op->insert_or_assign("load_torque_n_m", plain.operating.load_torque_n_m * fl);
  }
  if (!r.doc.root.contains("run")) r.doc.root.insert("run", toml::table{});
  r.doc.root["run"].as_table()->insert_or_assign("trial", trial);
  r.spec = load_scene(r.doc);
  if (uri.query.count("level")) {
    const std::string l = uri.get("level", "auto");
    if (l != "auto") r.level = parse_damper_level(l, "level");
  }
  return r;
}

class RigDriver final : public Driver {
 public:
  explicit RigDriver(const Uri& uri) : setup_(setup_from(uri)) {
    CoupledSceneOptions opt;
    opt.level = setup_.level;
    scene_ = std::make_unique<SceneModel>(setup_.spec, opt);
    const double block = uri.number("block", 512);
    if (!(block >= 1 && block <= (1 << 20))) {
      throw ConfigError(fmt::format("'{}': block must be in [1, 1048576]", uri.text));
    }
    block_ = static_cast<std::int64_t>(block);
    paced_ = uri.number("paced", 0) != 0;
    const double dur = uri.number("duration_s", 0);
    if (!(dur >= 0)) throw ConfigError(fmt::format("'{}': duration_s must be >= 0", uri.text));
    const Model& m = scene_->model();
    end_ = dur > 0 ? std::llround(dur * m.output_rate_hz) : -1;
    desc_.channels = m.channels;
    // tacho=N: a key-phasor of N pulses per input-shaft revolution, from the drive's angle.
    tacho_ppr_ = uri.number("tacho", 0);
    if (tacho_ppr_ != 0) {
      if (!(tacho_ppr_ >= 1 && tacho_ppr_ <= 1000)) {
        throw ConfigError(
            fmt::format("'{}': tacho must be in [1, 1000] pulses per revolution", uri.text));
      }
      if (m.drive != DriveKind::kSpeed) {
        throw ConfigError(fmt::format(
            "'{}': tacho needs a speed-driven scene (its input angle is then known exactly)",
            uri.text));
      }
      ChannelInfo t = m.channels.front();
      t.name.replace(0, t.name.size(), "tacho");  // not an assignment: GCC 12 -Wrestrict
      t.unit.replace(0, t.unit.size(), "V");
      t.axis = 't';
      t.pulses_per_rev = tacho_ppr_;
      t.full_scale = 0.0;
      desc_.channels.push_back(t);
    }
    desc_.sample_rate_hz = m.output_rate_hz;
    desc_.uri = uri.text;
    desc_.driver = "rig";
    desc_.model = "damprig simulated rig: " + setup_.spec.name;
    desc_.serial = setup_.spec.sensor.sensor_id;
    desc_.block_frames = static_cast<std::size_t>(block_);
    desc_.paced = paced_;
    desc_.finite = end_ >= 0;

    meta_ = scene_recording_meta(*scene_, setup_.doc);
    meta_.source = uri.text;
    // The recording names the set point, as a bench log does; what the drive actually ran
    // at this trial is kept beside it.
    // Only set points go into the operating point (analysis groups trials by it); the torque
    // or power the brake actually held this trial is kept beside it.
    if (std::isfinite(meta_.operating_point.load_n_m))
      meta_.extra["model.actual_load_n_m"] = fmt::format("{:.6g}", meta_.operating_point.load_n_m);
    if (std::isfinite(meta_.operating_point.power_w))
      meta_.extra["model.actual_power_w"] = fmt::format("{:.6g}", meta_.operating_point.power_w);
    meta_.operating_point.rpm = setup_.nominal_rpm;
    meta_.operating_point.load_n_m = setup_.nominal_load_n_m;
    meta_.operating_point.power_w = setup_.nominal_power_w;
    meta_.extra["model.actual_rpm"] =
        fmt::format("{:.6g}", setup_.spec.operating.profile_rpm.front());
    if (scene_->has_particles()) {
      std::string why;
      for (const auto& r : scene_->level_reasons()) why += (why.empty() ? "" : "; ") + r;
      meta_.extra["model.damper_level_reasons"] = why;
    }
  }

  StreamDescriptor describe() const override { return desc_; }
  std::optional<RecordingMeta> source_metadata() const override { return meta_; }

  void start() override {
    if (run_) return;
    run_ = std::make_unique<SceneRun>(*scene_);
    t0_ = std::chrono::steady_clock::now();
    wall_model_s_ = 0;
    slow_warned_ = false;
  }

  void stop() noexcept override { stopped_ = run_ != nullptr; }

  ReadResult read(SignalBlock& block, std::chrono::milliseconds timeout) override {
    ReadResult r;
    if (!run_ || stopped_ || failed_) {
      block.resize(0);
      r.status = (stopped_ || failed_) ? ReadStatus::kEndOfStream : ReadStatus::kTimeout;
      return r;
    }
    const std::int64_t done = produced_;
    if (end_ >= 0 && done >= end_) {
      block.resize(0);
      r.status = ReadStatus::kEndOfStream;
      return r;
    }
    const std::int64_t n = end_ >= 0 ? std::min(block_, end_ - done) : block_;
    if (paced_) {
      // Hand out a block only once the real rig would have produced it; wait at most the
      // timeout, so the reader thread stays responsive to stop().
      const auto due = t0_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>((done + n) / desc_.sample_rate_hz));
      const auto now = std::chrono::steady_clock::now();
      if (due > now + timeout) {
        std::this_thread::sleep_for(timeout);
        block.resize(0);
        r.status = ReadStatus::kTimeout;
        return r;
      }
      std::this_thread::sleep_until(due);
    }
    const auto c0 = std::chrono::steady_clock::now();
    if (const Status st = run_->advance(n, tacho_ppr_ > 0 ? vib_ : block); st.ok()) {
      if (tacho_ppr_ > 0) add_key_phasor(vib_, block);
    } else {
      // read() must not throw: the run's cause goes to the log and the stream ends, the
      // samples already delivered stay recorded.
      log(LogLevel::kError,
          fmt::format("{}: the simulated rig stopped after {:.3f} s: {}", desc_.uri,
                      static_cast<double>(done) / desc_.sample_rate_hz, st.message()));
      failed_ = true;
      block.resize(0);
      r.status = ReadStatus::kDisconnected;
      return r;
    }
    wall_model_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
    produced_ = done + n;
    const double simulated = static_cast<double>(produced_) / desc_.sample_rate_hz;
    if (paced_ && !slow_warned_ && simulated > 1.0 && wall_model_s_ > simulated) {
      slow_warned_ = true;
      log_warning(fmt::format(
          "{}: the model runs at {:.2f}x real time, slower than the paced rate; samples arrive "
          "late but none are lost (choose a cheaper damper level or paced=0)",
          desc_.uri, simulated / wall_model_s_));
    }
    r.host_mono_ns = monotonic_ns();
    r.host_utc_ns = realtime_ns();
    // The model's clock is exact: the first sample's time on it is the device time.
    r.device_time_ns =
        std::llround(static_cast<double>(block.first_sample_index()) / desc_.sample_rate_hz * 1e9);
    r.status = ReadStatus::kOk;
    return r;
  }

 private:
  // The vibration channels and a key-phasor: a 5 V raised-cosine pulse, a tenth of a pulse
  // period wide, where the input shaft's angle (the speed profile's closed-form integral at
  // each recorded sample's time on the model clock) crosses k / ppr revolutions.
  void add_key_phasor(const SignalBlock& vib, SignalBlock& block) const {
    const Model& m = scene_->model();
    const std::size_t n = vib.n_samples();
    if (block.n_samples() != n || block.n_channels() != desc_.channels.size())
      block = SignalBlock(desc_.channels, n, vib.sample_rate_hz(), vib.first_sample_index());
    block.set_first_sample_index(vib.first_sample_index());
    for (std::size_t c = 0; c < vib.n_channels(); ++c) {
      const auto src = vib.channel(c);
      std::copy(src.begin(), src.end(), block.channel(c).begin());
    }
    auto t = block.channel(vib.n_channels());
    for (std::size_t i = 0; i < n; ++i) {
      const double time = static_cast<double>(m.settle_samples + vib.first_sample_index() +
                                              static_cast<std::int64_t>(i) + 1) /
                          m.output_rate_hz;
      const double pulses = tacho_ppr_ * m.profile.angle(time) / (2.0 * std::numbers::pi);
      double d = pulses - std::floor(pulses);
      if (d > 0.5) d -= 1.0;
      t[i] = std::fabs(d) < 0.05 ? 2.5 * (1.0 + std::cos(std::numbers::pi * d / 0.05)) : 0.0;
    }
  }

  RigSetup setup_;
  double tacho_ppr_ = 0.0;
  SignalBlock vib_;
  std::unique_ptr<SceneModel> scene_;
  std::unique_ptr<SceneRun> run_;
  StreamDescriptor desc_;
  RecordingMeta meta_;
  std::int64_t block_ = 512;
  std::int64_t end_ = -1;
  std::int64_t produced_ = 0;
  bool paced_ = false;
  bool stopped_ = false;
  bool failed_ = false;
  bool slow_warned_ = false;
  std::chrono::steady_clock::time_point t0_;
  double wall_model_s_ = 0;
};

}  // namespace

std::unique_ptr<Driver> open_rig_driver(const Uri& uri) { return std::make_unique<RigDriver>(uri); }

void register_rig_driver(DriverRegistry& registry) {
  registry.add("rig", "simulated test rig: rig://SCENE.toml?rpm=&damper=&trial=&seed=&paced=",
               [](const Uri& u) { return open_rig_driver(u); });
}

}  // namespace damprig::simulated_rig
