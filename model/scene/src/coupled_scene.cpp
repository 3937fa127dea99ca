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
SimulationResult probe_run(const SceneModel& scene, double duration_s, CouplingState* coupling) {
  SceneRun run(scene);
  SimulationResult r = run.run(duration_s);
  if (!r.status.ok()) {
    throw SimulationError(r.status.with_context("the level selector's probe run").message());
  }
  if (coupling != nullptr) *coupling = run.state().coupling;
  return r;
}

// The gear model's view of one body's beads during one step() call: reads and writes that
// body's damper, locked-bed and coupling parts of the state. Lives on step()'s stack, so
// copying a SceneState never copies a pointer into another state.
class DamperCoupling final : public ExternalLoad {
 public:
  DamperCoupling(const DamperKernel& kernel, const DamperKernel* locked, damper::DamperState& d,
                 damper::DamperState& l, CouplingState& c)
      : kernel_(kernel), locked_(locked), d_(d), l_(l), c_(c) {}
  BodyWrench wrench(double, const BodyKinematics&) const noexcept override { return c_.wrench; }
  void commit(double t, const BodyKinematics& k) noexcept override;

 private:
  const DamperKernel& kernel_;
  const DamperKernel* locked_;
  damper::DamperState& d_;
  damper::DamperState& l_;
  CouplingState& c_;
};

void DamperCoupling::commit(double t, const BodyKinematics& k) noexcept {
  CouplingState& c = c_;
  c.peak_angular_accel_rad_per_s2 = std::max(c.peak_angular_accel_rad_per_s2, std::abs(k.accel));
  c.peak_centre_accel_m_per_s2 = std::max(c.peak_centre_accel_m_per_s2, std::hypot(k.ax, k.ay));
  if (c.started && c.status.ok()) {
    const double dt = t - c.last_time_s;
    if (dt > 0) {
      GearBodyMotion m;
      m.time_s = c.last_time_s;
      m.angle_rad = c.last.angle;
      m.rate_rad_per_s = c.last.rate;
      m.accel_rad_per_s2 = c.last.accel;
      m.centre_accel_m_per_s2 = {c.last.ax, c.last.ay, 0.0};
      const auto load = damper::advance(kernel_, d_, m, dt);
      c.wrench = {load.force_n[0], load.force_n[1], load.torque_n_m};
      if (locked_ != nullptr) {
        const auto rigid = damper::advance(*locked_, l_, m, dt);
        c.wrench.fx -= rigid.force_n[0];
        c.wrench.fy -= rigid.force_n[1];
        c.wrench.torque -= rigid.torque_n_m;
      }
      if (!d_.status.ok()) {
        c.status = d_.status;
        c.wrench = {};
      }
    }
  }
  c.started = true;
  c.last_time_s = t;
  c.last = k;
}

// Both bodies' couplings of one step() call (the pinion's only with beads in both gears).
struct Couplings {
  std::optional<DamperCoupling> main, pinion;
  gear::BodyLoads loads;
  Couplings(const SceneModel& m, SceneState& s) {
    main.emplace(*m.kernel(), m.locked_kernel(), s.damper, s.locked, s.coupling);
    if (m.pinion_kernel() != nullptr) {
      pinion.emplace(*m.pinion_kernel(), m.pinion_locked_kernel(), s.pinion_damper,
                     s.pinion_locked, s.pinion_coupling);
      loads.gear = &*main;
      loads.pinion = &*pinion;
    } else {
      loads = gear::BodyLoads::on(&*main, m.body());
    }
  }
};

}  // namespace

namespace {

// The beds' run-up before the coupled run: at rest under gravity, then a spin-up to
// the body's speed at t = 0, timed so the angle arrives at the body's start angle. The damper
// runs alone (its load is not applied to anything), on the gear model's output-grid step.
void run_up(const SceneModel& model, SceneState& s) {
  const SceneSpec& spec = model.spec();
  const double settle = spec.damper.bed_settle_s, ramp = spec.damper.run_up_s;
  if (settle <= 0.0 && ramp <= 0.0) return;
  const Model& m = model.model();
  const double c0 = gear::thread_cpu_seconds();
  const double dt = 1.0 / m.grid_rate_hz;
  struct Bed {
    const DamperKernel* kernel;
    const DamperKernel* locked;
    damper::DamperState* d;
    damper::DamperState* l;
    int theta;
  };
  std::vector<Bed> beds;
  const bool pinion_main = model.body() == Body::kPinion;
  beds.push_back({model.kernel(), model.locked_kernel(), &s.damper, &s.locked,
                  pinion_main ? gear::kTheta1 : gear::kTheta2});
  if (model.pinion_kernel() != nullptr) {
    beds.push_back({model.pinion_kernel(), model.pinion_locked_kernel(), &s.pinion_damper,
                    &s.pinion_locked, gear::kTheta1});
  }
  const double total = settle + ramp;
  const auto steps = static_cast<std::int64_t>(std::ceil(total / dt - 1e-9));
  const double h = total / static_cast<double>(steps);
  for (const Bed& b : beds) {
    const double w0 = m.v0[static_cast<std::size_t>(b.theta)];
    const double th0 = m.q0[static_cast<std::size_t>(b.theta)];
    // A cosine ramp: the acceleration rises from zero, so a resting bed is not jerked.
    const double th_start = th0 - 0.5 * w0 * ramp;
    for (std::int64_t k = 0; k < steps; ++k) {
      const double t = -total + static_cast<double>(k) * h;  // this step's start
      GearBodyMotion g;
      g.time_s = t;
      const double tau = t + ramp;  // time into the ramp (< 0 while settling)
      if (tau <= 0.0) {
        g.angle_rad = th_start;
      } else {
        const double u = std::numbers::pi * tau / ramp;
        g.rate_rad_per_s = 0.5 * w0 * (1.0 - std::cos(u));
        g.accel_rad_per_s2 = 0.5 * w0 * std::numbers::pi / ramp * std::sin(u);
        g.angle_rad = th_start + 0.5 * w0 * (tau - ramp / std::numbers::pi * std::sin(u));
      }
      (void)damper::advance(*b.kernel, *b.d, g, h);
      if (b.locked != nullptr) (void)damper::advance(*b.locked, *b.l, g, h);
    }
    s.run_up_energy += damper::damper_energy(*b.kernel, *b.d);
  }
  // A bed that stopped in its run-up stops the coupled run at its first step, with the cause.
  s.coupling.status = s.damper.status;
  s.pinion_coupling.status = s.pinion_damper.status;
  s.run_up_cpu_s = gear::thread_cpu_seconds() - c0;
}

}  // namespace

SceneState start_state(const SceneModel& model) {
  SceneState s;
  if (model.kernel() != nullptr) {
    s.damper = model.kernel()->initial_state();
    if (model.locked_kernel() != nullptr) s.locked = model.locked_kernel()->initial_state();
    if (model.pinion_kernel() != nullptr) {
      s.pinion_damper = model.pinion_kernel()->initial_state();
      if (model.pinion_locked_kernel() != nullptr)
        s.pinion_locked = model.pinion_locked_kernel()->initial_state();
    }
    run_up(model, s);
    Couplings c(model, s);
    s.gear = gear::start_run(model.model(), c.loads);
  } else {
    s.gear = gear::start_run(model.model());
  }
  return s;
}

Status step(const SceneModel& model, SceneState& state, std::int64_t n, SignalBlock& accel,
            std::vector<double>* mesh_force_n, std::vector<double>* dte_m) noexcept {
  const auto stopped = [&]() -> const Status* {
    if (!state.coupling.status.ok()) return &state.coupling.status;
    if (!state.pinion_coupling.status.ok()) return &state.pinion_coupling.status;
    return nullptr;
  };
  const auto damper_stop = [&](const Status& st) {
    const bool pinion = &st == &state.pinion_coupling.status;
    return st.with_context(fmt::format("scene '{}', particle damper{} at level {}",
                                       model.spec().name, pinion ? " in the pinion" : "",
                                       damper_level_name(model.level())));
  };
  // The damper's stop comes first: the gear model runs on without its load and may diverge
  // only because of that.
  if (const Status* st = stopped()) return damper_stop(*st);
  if (model.kernel() == nullptr) {
    return gear::advance(model.model(), state.gear, n, accel, mesh_force_n, dte_m);
  }
  Couplings c(model, state);
  const Status gear =
      gear::advance(model.model(), state.gear, n, accel, mesh_force_n, dte_m, c.loads);
  if (const Status* st = stopped()) return damper_stop(*st);
  return gear;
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

DamperSpec scene_damper_spec(const SceneSpec& spec,
                             const std::vector<std::string>& dem_overrides) {
  ConfigDocument doc = load_config_file(spec.damper.dem);
  for (const auto& a : dem_overrides) apply_override(doc, a);
  DamperSpec d = damper::read_damper_scene(doc).damper;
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
// bodies that hold beads, or the gear model's mass and the beads' positions describe two
// different gears. Returns the body ("pinion" or "gear") of each of the file's cavities.
std::vector<std::string> hole_owners(const SceneSpec& spec, const DamperSpec& d) {
  constexpr double kTol = 1e-6;  // m: a config written in mm round-trips well within this
  std::vector<std::string> owners;
  for (std::size_t i = 0; i < d.cavities.size(); ++i) {
    const auto& c = d.cavities[i];
    std::vector<std::string> bodies;
    for (const CavitySetSpec& s : spec.damper.cavities) {
      if (spec.damper.fills(s.body) && s.count == c.count &&
          std::abs(s.pitch_radius_m - c.radius_position_m) < kTol &&
          std::abs(s.hole_radius_m - c.hole_radius_m) < kTol && c.length_m <= s.hole_depth_m + kTol &&
          std::find(bodies.begin(), bodies.end(), s.body) == bodies.end())
        bodies.push_back(s.body);
    }
    if (bodies.empty()) {
      throw ConfigError(fmt::format(
          "{}: damper.cavities[{}] ({} holes of radius {:.2f} mm at {:.2f} mm, {:.2f} mm long) "
          "is not a [[damper.cavities]] set on the {} of scene '{}' (damper.dem = {}); the "
          "holes the beads fill must be holes of the scene",
          d.source, i, c.count, c.hole_radius_m * 1e3, c.radius_position_m * 1e3, c.length_m * 1e3,
          spec.damper.body == "both" ? "pinion or gear" : spec.damper.body, spec.name,
          spec.damper.dem.string()));
    }
    if (bodies.size() > 1) {
      throw ConfigError(fmt::format(
          "{}: damper.cavities[{}] matches hole sets of both the pinion and the gear of scene "
          "'{}': with damper.body = \"both\" each body's holes must differ in count, radius or "
          "pitch circle so that the file says which body a cavity is in",
          d.source, i, spec.name));
    }
    owners.push_back(bodies.front());
  }
  return owners;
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

SceneModel::SceneModel(const SceneSpec& spec, const CoupledSceneOptions& options) : spec_(spec) {
  if (spec_.damper.kind != "particles") {
    model_ = std::make_shared<const Model>(compile(spec_));
    return;
  }
  body_ = spec_.damper.body == "pinion" ? Body::kPinion : Body::kGear;
  DamperSpec ds = options.damper ? *options.damper : scene_damper_spec(spec_);
  ds.seed = spec_.sensor.noise_seed;
  const auto owners = hole_owners(spec_, ds);
  if (spec_.damper.body == "both") {
    // One damper file for the pair: its cavities go to the body whose holes they are, and
    // each body's beads are a damper of their own, riding on that body's motion.
    DamperSpec dg = ds, dp = ds;
    dg.cavities.clear();
    dp.cavities.clear();
    for (std::size_t i = 0; i < ds.cavities.size(); ++i)
      (owners[i] == "pinion" ? dp : dg).cavities.push_back(ds.cavities[i]);
    if (dg.cavities.empty() || dp.cavities.empty()) {
      throw ConfigError(fmt::format(
          "{}: damper.body = \"both\" in scene '{}', but the damper file {} fills holes of the "
          "{} only",
          spec_.damper.dem.string(), spec_.name, ds.source,
          dg.cavities.empty() ? "pinion" : "gear"));
    }
    dp.seed = ds.seed + 0x9e3779b9ULL;  // the pinion's beads draw their own lattice jitter
    damper_ = std::make_shared<const DamperModel>(compile(dg));
    pinion_.emplace();
    pinion_->damper = std::make_shared<const DamperModel>(compile(dp));
    const LockedBedMoments pb = locked_bed_moments(*pinion_->damper);
    spec_.damper.carried_pinion_mass_kg = pb.mass_kg;
    spec_.damper.carried_pinion_inertia_kg_m2 = pb.polar_inertia_kg_m2;
  } else {
    damper_ = std::make_shared<const DamperModel>(compile(ds));
  }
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
    CouplingState probe;
    const auto pr = probe_run(at_level(DamperLevel::kLockedBed), probe_s, &probe);
    locked_rms = radial_rms(spec_, pr.acceleration);
    in.peak_angular_accel_rad_per_s2 = probe.peak_angular_accel_rad_per_s2;
    in.peak_centre_accel_m_per_s2 = probe.peak_centre_accel_m_per_s2;
    in.mesh_separated_fraction = pr.diagnostics.separated_fraction;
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
      locked_rms = radial_rms(
          spec_, probe_run(at_level(DamperLevel::kLockedBed), cmp_s, nullptr).acceleration);
    }
    const double pendulum_rms = radial_rms(
        spec_, probe_run(at_level(DamperLevel::kFrictionPendulum), cmp_s, nullptr).acceleration);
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
    spec_.damper.carried_pinion_mass_kg = spec_.damper.carried_pinion_inertia_kg_m2 = 0.0;
    model_ = std::make_shared<const Model>(compile(spec_));
  }
  compile_kernels();
  slip_ = sel.slip_number;
  lift_ = sel.lift_number;
  reasons_ = sel.reasons;
  if (!forced) {
    reasons_.push_back(fmt::format(
        "from a {:.3g} s locked-bed probe at {:.0f} rpm of the {}: peak angular acceleration "
        "{:.4g} rad/s^2, centre acceleration {:.4g} m/s^2 (S = {:.3g}, L = {:.3g}), mesh open "
        "{:.1f} % of the time",
        std::min(options.probe_duration_s, spec_.run.duration_s), in.speed_rpm, spec_.damper.body,
        in.peak_angular_accel_rad_per_s2, in.peak_centre_accel_m_per_s2, slip_, lift_,
        100.0 * in.mesh_separated_fraction));
  }
}

const DamperModel& SceneModel::damper() const {
  if (!damper_) throw std::logic_error("SceneModel::damper: the scene has no particles");
  return *damper_;
}

void SceneModel::compile_kernels() {
  kernel_ = damper::compile_level(damper_, level_);
  locked_.reset();
  if (spec_.damper.carried_mass_kg > 0) {
    locked_ = damper::compile_level(damper_, DamperLevel::kLockedBed);
  }
  if (pinion_) {
    pinion_->kernel = damper::compile_level(pinion_->damper, level_);
    pinion_->locked.reset();
    if (spec_.damper.carried_pinion_mass_kg > 0) {
      pinion_->locked = damper::compile_level(pinion_->damper, DamperLevel::kLockedBed);
    }
  }
}

int SceneModel::bead_count() const {
  return (damper_ ? damper_->bead_count() : 0) +
         (pinion_ ? pinion_->damper->bead_count() : 0);
}

SceneModel SceneModel::at_level(DamperLevel level) const {
  if (!damper_) throw std::logic_error("SceneModel::at_level: the scene has no particles");
  SceneModel m = *this;
  m.level_ = level;
  m.kernel_ = damper::compile_level(damper_, level);
  if (m.spec_.damper.carried_mass_kg > 0 && !m.locked_) {
    m.locked_ = damper::compile_level(damper_, DamperLevel::kLockedBed);
  }
  if (m.pinion_) {
    m.pinion_->kernel = damper::compile_level(m.pinion_->damper, level);
    if (m.spec_.damper.carried_pinion_mass_kg > 0 && !m.pinion_->locked) {
      m.pinion_->locked = damper::compile_level(m.pinion_->damper, DamperLevel::kLockedBed);
    }
  }
  return m;
}

SimulationResult SceneRun::run(double duration_s) {
  const Model& m = model_.model();
  const std::int64_t n =
      duration_s >= 0 ? std::max<std::int64_t>(1, std::llround(duration_s * m.output_rate_hz))
                      : m.record_samples;
  SimulationResult r;
  r.status = advance(n, r.acceleration, &r.mesh_force_n, &r.dte_m);
  r.energy = energy();
  r.diagnostics = diagnostics();
  return r;
}

DemEnergy SceneRun::damper_energy() const {
  if (model_.kernel() == nullptr) return DemEnergy{};
  DemEnergy e = damper::damper_energy(*model_.kernel(), state_.damper);
  if (model_.pinion_kernel() != nullptr)
    e += damper::damper_energy(*model_.pinion_kernel(), state_.pinion_damper);
  // The run-up's own work and losses are not the run's.
  const auto& d = model_.spec().damper;
  return d.bed_settle_s > 0.0 || d.run_up_s > 0.0 ? e.since(state_.run_up_energy) : e;
}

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

EscalationCheck escalation_check(const SceneModel& scene, const SimulationResult& done) {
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
  SceneRun run(scene.at_level(e.next));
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

RecordingMeta scene_recording_meta(const SceneModel& scene, const ConfigDocument& doc) {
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
    if (const DamperModel* p = scene.pinion_damper()) {
      meta.damper.holes += static_cast<int>(p->cavities().size());
    }
    meta.extra["model.damper_body"] = spec.damper.body;
    if (spec.damper.bed_settle_s > 0 || spec.damper.run_up_s > 0) {
      meta.extra["model.damper_run_up"] = fmt::format(
          "settled {:g} s at rest, spun up over {:g} s", spec.damper.bed_settle_s,
          spec.damper.run_up_s);
    }
    meta.extra["model.damper_level"] = damper_level_name(scene.level());
    meta.extra["model.damper_file"] = spec.damper.dem.filename().string();
    for (const auto& [name, value] : spec.damper.contact_overrides) {
      meta.extra["model.damper." + name] = fmt::format("{:.6g}", value);
    }
    meta.extra["model.damper_beads"] = std::to_string(scene.bead_count());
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
