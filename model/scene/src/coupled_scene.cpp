#include "damprig/scene/coupled_scene.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/version.hpp"
#include "damprig/damper/dem_selector.hpp"

namespace damprig::scene {

namespace {
// The selector's probe runs happen while the scene compiles; a constructor reports by
// throwing, so a probe that stops becomes the compile's SimulationError.
SimulationResult probe_run(SceneRun& run, double duration_s) {
  SimulationResult r = run.run(duration_s);
  if (!r.status.ok()) {
    throw SimulationError(r.status.with_context("the level selector's probe run").message());
  }
  return r;
}
}  // namespace

BodyWrench DamperCoupling::wrench(double, const BodyKinematics&) const noexcept { return wrench_; }

void DamperCoupling::commit(double t, const BodyKinematics& k) noexcept {
  peak_alpha_ = std::max(peak_alpha_, std::abs(k.accel));
  peak_centre_ = std::max(peak_centre_, std::hypot(k.ax, k.ay));
  if (started_ && status_.ok()) {
    const double dt = t - t_last_;
    if (dt > 0) {
      GearBodyMotion m;
      m.time_s = t_last_;
      m.angle_rad = last_.angle;
      m.rate_rad_per_s = last_.rate;
      m.accel_rad_per_s2 = last_.accel;
      m.centre_accel_m_per_s2 = {last_.ax, last_.ay, 0.0};
      const auto load = damper_.advance(m, dt);
      wrench_ = {load.force_n[0], load.force_n[1], load.torque_n_m};
      if (locked_ != nullptr) {
        const auto rigid = locked_->advance(m, dt);
        wrench_.fx -= rigid.force_n[0];
        wrench_.fy -= rigid.force_n[1];
        wrench_.torque -= rigid.torque_n_m;
      }
      if (!damper_.status().ok()) {
        status_ = damper_.status();
        wrench_ = {};
      }
    }
  }
  started_ = true;
  t_last_ = t;
  last_ = k;
}

void set_contact_parameter(DamperSpec& d, const std::string& name, double value) {
  if (name != "restitution_pw" && name != "friction_pw" && name != "restitution_pp" &&
      name != "friction_pp") {
    throw ConfigError(fmt::format(
        "{}: '{}' is no contact parameter: restitution_pw, friction_pw, restitution_pp, "
        "friction_pp",
        d.source, name));
  }
  const bool pw = name.ends_with("_pw");
  const bool restitution = name.starts_with("restitution");
  bool found = false;
  for (auto& in : d.interactions) {
    const bool wall = in.material_a == d.gear_material || in.material_b == d.gear_material;
    if (wall != pw) continue;
    (restitution ? in.restitution : in.friction) = value;
    found = true;
  }
  if (!found) {
    throw ConfigError(fmt::format("{}: no {} interaction to set {} in", d.source,
                                  pw ? "bead-wall" : "bead-bead", name));
  }
}

DamperSpec scene_damper_spec(const SceneSpec& spec) {
  DamperSpec d = load_damper_scene(spec.damper.dem).damper;
  for (const auto& [name, value] : spec.damper.contact_overrides) {
    set_contact_parameter(d, name, value);
  }
  return d;
}

double damper_body_rpm(const SceneSpec& spec, double input_rpm) noexcept {
  return spec.damper.body == "pinion" ? input_rpm
                                      : input_rpm * static_cast<double>(spec.pinion.teeth) /
                                            static_cast<double>(spec.gear.teeth);
}

namespace {

// The DEM file describes the holes it fills; they must be holes the scene bores into the
// body, or the gear model's mass and the beads' positions describe two different gears.
void check_holes(const SceneSpec& spec, const DamperSpec& d) {
  constexpr double kTol = 1e-6;  // m: a config written in mm round-trips well within this
  for (std::size_t i = 0; i < d.cavities.size(); ++i) {
    const auto& c = d.cavities[i];
    const bool found = std::any_of(
        spec.damper.cavities.begin(), spec.damper.cavities.end(), [&](const CavitySetSpec& s) {
          return s.body == spec.damper.body && s.count == c.count &&
                 std::abs(s.pitch_radius_m - c.radius_position_m) < kTol &&
                 std::abs(s.hole_radius_m - c.hole_radius_m) < kTol &&
                 c.length_m <= s.hole_depth_m + kTol;
        });
    if (!found) {
      throw ConfigError(fmt::format(
          "{}: damper.cavities[{}] ({} holes of radius {:.2f} mm at {:.2f} mm, {:.2f} mm long) "
          "is not a [[damper.cavities]] set on the {} of scene '{}' (damper.dem = {}); the "
          "holes the beads fill must be holes of the scene",
          d.source, i, c.count, c.hole_radius_m * 1e3, c.radius_position_m * 1e3, c.length_m * 1e3,
          spec.damper.body, spec.name, spec.damper.dem.string()));
    }
  }
}

double radial_rms(const SceneSpec& spec, const SignalBlock& b) {
  double ss = 0;
  for (char axis : {spec.sensor.horizontal_axis, spec.sensor.vertical_axis}) {
    const int c = b.find_axis(axis);
    if (c < 0) continue;
    for (double v : b.channel(static_cast<std::size_t>(c))) ss += v * v;
  }
  return b.n_samples() > 0 ? std::sqrt(ss / static_cast<double>(b.n_samples())) : 0.0;
}

}  // namespace

CompiledScene::CompiledScene(const SceneSpec& spec, const CoupledSceneOptions& options)
    : spec_(spec) {
  if (spec_.damper.kind != "particles") {
    model_ = std::make_shared<const Model>(compile(spec_));
    return;
  }
  body_ = spec_.damper.body == "pinion" ? Body::kPinion : Body::kGear;
  DamperSpec ds = options.damper ? *options.damper : scene_damper_spec(spec_);
  ds.seed = spec_.sensor.noise_seed;
  check_holes(spec_, ds);
  damper_ = std::make_shared<const DamperModel>(compile(ds));
  // The locked bed's mass and inertia, carried by the gear body in the gear model.
  const LockedBedMoments bed = locked_bed_moments(*damper_);
  spec_.damper.carried_mass_kg = bed.mass_kg;
  spec_.damper.carried_inertia_kg_m2 = bed.polar_inertia_kg_m2;
  spec_.damper.bed_compiled = true;
  model_ = std::make_shared<const Model>(compile(spec_));

  std::optional<DamperLevel> forced = options.level;
  if (!forced && spec_.damper.level != "auto") {
    forced = parse_damper_level(spec_.damper.level, "damper.level");
  }
  DamperSelectorInput in;
  in.override_level = forced;
  in.needs_restitution = options.needs_restitution;
  in.needs_bead_detail = options.needs_bead_detail;
  in.tolerance = spec_.damper.tolerance;
  // The rate of the body the beads ride on, at the slowest point of the profile (the
  // regime numbers are worst there: S and L grow as Omega falls).
  in.speed_rpm = damper_body_rpm(spec_, *std::min_element(spec_.operating.profile_rpm.begin(),
                                                          spec_.operating.profile_rpm.end()));
  const double f_mesh = model_->mesh_frequency_hz(0.0);
  in.mesh_period_s = f_mesh > 0 ? 1.0 / f_mesh : 0.0;
  const double probe_s = std::min(options.probe_duration_s, std::max(spec_.run.duration_s, 1e-3));
  double locked_rms = 0.0;
  if (!forced) {
    // The slip and lift numbers need the body's vibration, which only the gear model knows:
    // a short locked-bed run (the beads' mass carried, no dissipation) measures it.
    SceneRun probe(*this, DamperLevel::kLockedBed);
    locked_rms = radial_rms(spec_, probe_run(probe, probe_s).acceleration);
    in.peak_angular_accel_rad_per_s2 = probe.coupling()->peak_angular_accel();
    in.peak_centre_accel_m_per_s2 = probe.coupling()->peak_centre_accel();
  }
  DamperSelection sel = select_damper_level(*damper_, in);
  if (!forced && sel.level == DamperLevel::kFrictionPendulum) {
    // The pendulum holds while the bed's motion barely reaches the housing. Where the pendulum
    // itself moves the housing RMS by a quarter of the tolerance against the locked bed, the
    // bed's motion is an output and the rigid one-DOF bed is not enough: measured at 1200 rpm,
    // the 3D beds moved the RMS by +3.5 % (12 % steel) and -4.8 % (48 %) where the pendulum
    // probes moved it by 1.7 % and 1.8 %, and the pendulum ended 2.0 % and 8.1 % off 3D DEM
    // (2D DEM: 0.13 % at 48 %); at 600 rpm the pendulum moved it by about 0.1 % and was within
    // 0.1 % of 3D. The check costs two probes of the cheap levels.
    // An RMS needs some mesh cycles: both probes run the full probe length here, even for a
    // shorter record.
    const double cmp_s = options.probe_duration_s;
    if (cmp_s != probe_s) {
      SceneRun locked(*this, DamperLevel::kLockedBed);
      locked_rms = radial_rms(spec_, probe_run(locked, cmp_s).acceleration);
    }
    SceneRun probe(*this, DamperLevel::kFrictionPendulum);
    const double pendulum_rms = radial_rms(spec_, probe_run(probe, cmp_s).acceleration);
    const double moved = locked_rms > 0 ? std::abs(pendulum_rms - locked_rms) / locked_rms : 0.0;
    if (moved > 0.25 * in.tolerance) {
      sel.level = in.tolerance < 0.05 ? DamperLevel::kDem3d : DamperLevel::kDem2d;
      sel.reasons.push_back(fmt::format(
          "the pendulum probe moved the housing's radial RMS by {:.2f} % against the locked bed "
          "(more than a quarter of the {:.3g} % tolerance): the bed's motion reaches the housing, "
          "{}",
          100.0 * moved, 100.0 * in.tolerance, damper_level_name(sel.level)));
    } else {
      sel.reasons.push_back(fmt::format(
          "the pendulum probe moved the housing's radial RMS by {:.2f} % against the locked bed "
          "(within a quarter of the {:.3g} % tolerance): pendulum kept",
          100.0 * moved, 100.0 * in.tolerance));
    }
  }
  level_ = sel.level;
  if (level_ == DamperLevel::kNone) {
    // No beads: the body carries nothing either.
    spec_.damper.carried_mass_kg = spec_.damper.carried_inertia_kg_m2 = 0.0;
    model_ = std::make_shared<const Model>(compile(spec_));
  }
  slip_ = sel.slip_number;
  lift_ = sel.lift_number;
  reasons_ = sel.reasons;
  if (!forced) {
    reasons_.push_back(fmt::format(
        "from a {:.3g} s locked-bed probe at {:.0f} rpm of the {}: peak angular acceleration "
        "{:.4g} rad/s^2, centre acceleration {:.4g} m/s^2 (S = {:.3g}, L = {:.3g})",
        std::min(options.probe_duration_s, spec_.run.duration_s), in.speed_rpm, spec_.damper.body,
        in.peak_angular_accel_rad_per_s2, in.peak_centre_accel_m_per_s2, slip_, lift_));
  }
}

const DamperModel& CompiledScene::damper() const {
  if (!damper_) throw std::logic_error("CompiledScene::damper: the scene has no particles");
  return *damper_;
}

SceneRun::SceneRun(const CompiledScene& scene, std::optional<DamperLevel> level) : scene_(scene) {
  SimulationOptions opt;
  if (scene.has_particles()) {
    level_ = level.value_or(scene.level());
    damper_ = make_particle_damper(scene.damper(), level_);
    if (scene.spec().damper.carried_mass_kg > 0) {
      locked_ = make_particle_damper(scene.damper(), DamperLevel::kLockedBed);
    }
    coupling_ = std::make_unique<DamperCoupling>(*damper_, locked_.get());
    opt.load = coupling_.get();
    opt.load_body = scene.body();
  }
  sim_ = std::make_unique<Simulation>(scene.model(), opt);
}

SceneRun::~SceneRun() = default;

Status SceneRun::advance(std::int64_t n, SignalBlock& accel, std::vector<double>* mesh_force_n,
                         std::vector<double>* dte_m) {
  // The damper's stop comes first: the gear model runs on without its load and may diverge
  // only because of that.
  if (coupling_ && !coupling_->status().ok()) {
    return coupling_->status().with_context(fmt::format(
        "scene '{}', particle damper at level {}", scene_.spec().name, damper_level_name(level_)));
  }
  const Status gear = sim_->advance(n, accel, mesh_force_n, dte_m);
  if (coupling_ && !coupling_->status().ok()) {
    return coupling_->status().with_context(fmt::format(
        "scene '{}', particle damper at level {}", scene_.spec().name, damper_level_name(level_)));
  }
  return gear;
}

SimulationResult SceneRun::run(double duration_s) {
  const Model& m = scene_.model();
  const std::int64_t n =
      duration_s >= 0 ? std::max<std::int64_t>(1, std::llround(duration_s * m.output_rate_hz))
                      : m.record_samples;
  SimulationResult r;
  r.status = advance(n, r.acceleration, &r.mesh_force_n, &r.dte_m);
  r.energy = energy();
  r.diagnostics = diagnostics();
  return r;
}

DemEnergy SceneRun::damper_energy() const { return damper_ ? damper_->energy() : DemEnergy{}; }

DamperLevel escalation_level(DamperLevel level) noexcept {
  switch (level) {
    case DamperLevel::kNone:
      return DamperLevel::kLockedBed;
    case DamperLevel::kLockedBed:
      return DamperLevel::kFrictionPendulum;
    case DamperLevel::kPlasticSlug:
    case DamperLevel::kFrictionPendulum:
    case DamperLevel::kEffectiveMass:
      return DamperLevel::kDem2d;
    case DamperLevel::kDem2d:
    case DamperLevel::kDem3d:
      return DamperLevel::kDem3d;
  }
  return DamperLevel::kDem3d;
}

EscalationCheck escalation_check(const CompiledScene& scene, const SimulationResult& done) {
  if (!scene.has_particles()) {
    throw std::logic_error("escalation_check: the scene has no particles");
  }
  EscalationCheck e;
  e.level = scene.level();
  e.next = escalation_level(e.level);
  e.tolerance = scene.spec().damper.tolerance;
  e.radial_rms = radial_rms(scene.spec(), done.acceleration);
  e.cpu_s = done.diagnostics.cpu_time_s;
  if (e.next == e.level) {
    e.radial_rms_next = e.radial_rms;
    e.cpu_s_next = e.cpu_s;
    return e;
  }
  SceneRun run(scene, e.next);
  const SimulationResult r = run.run(static_cast<double>(done.acceleration.n_samples()) /
                                     done.acceleration.sample_rate_hz());
  e.status = r.status;
  if (!e.status.ok()) return e;
  e.radial_rms_next = radial_rms(scene.spec(), r.acceleration);
  e.cpu_s_next = r.diagnostics.cpu_time_s;
  e.relative_difference =
      e.radial_rms_next > 0 ? std::abs(e.radial_rms_next - e.radial_rms) / e.radial_rms_next : 0.0;
  return e;
}

RecordingMeta scene_recording_meta(const CompiledScene& scene, const ConfigDocument& doc) {
  const SceneSpec& spec = scene.spec();
  const Model& m = scene.model();
  RecordingMeta meta;
  meta.rig_id = spec.name;
  meta.trial = spec.run.trial;
  meta.source = "sim:" + spec.name;
  meta.notes = spec.description;
  const double t0 = static_cast<double>(m.settle_samples) / m.output_rate_hz;
  meta.operating_point.rpm = m.profile.omega(t0) * 60.0 / (2.0 * std::numbers::pi);
  meta.operating_point.load_n_m = m.load_torque_at(t0);
  meta.operating_point.power_w = m.load_torque_at(t0) * m.profile.omega(t0) * m.rb1 / m.rb2;
  meta.damper.kind = spec.damper.kind;
  if (scene.has_particles()) {
    const auto& cav = scene.damper().cavities();
    if (!cav.empty()) {
      meta.damper.material = cav.front().material;
      meta.damper.bead_diameter_m = 2.0 * cav.front().bead_radius;
      meta.damper.fill_ratio = cav.front().fill_ratio;
    }
    meta.damper.holes = static_cast<int>(cav.size());
    meta.extra["model.damper_level"] = damper_level_name(scene.level());
    meta.extra["model.damper_file"] = spec.damper.dem.filename().string();
    for (const auto& [name, value] : spec.damper.contact_overrides) {
      meta.extra["model.damper." + name] = fmt::format("{:.6g}", value);
    }
    meta.extra["model.damper_beads"] = std::to_string(scene.damper().bead_count());
  } else {
    if (spec.damper.kind != "none") {
      meta.damper.material = spec.damper.material;
      meta.damper.bead_diameter_m = spec.damper.bead_diameter_m;
      meta.damper.fill_ratio = spec.damper.fill_ratio;
      for (const auto& c : spec.damper.cavities) meta.damper.holes += c.count;
    }
  }
  meta.gears.pinion_teeth = spec.pinion.teeth;
  meta.gears.gear_teeth = spec.gear.teeth;
  meta.gears.rpm_shaft = "input";
  meta.axes.horizontal = spec.sensor.horizontal_axis;
  meta.axes.vertical = spec.sensor.vertical_axis;
  meta.axes.axial = spec.sensor.axial_axis;
  meta.software_version = kVersion;
  meta.git_hash = kGitHash;
  meta.config_toml = to_toml_text(doc);
  meta.extra["seed"] = std::to_string(spec.sensor.noise_seed);
  meta.extra["model.integrator"] = spec.numerics.integrator;
  meta.extra["model.sensor_housing"] = spec.sensor.housing;
  meta.extra["model.mesh_stiffness_mean_n_per_m"] = fmt::format("{:.6g}", m.stiffness.mean());
  return meta;
}

}  // namespace damprig::scene
