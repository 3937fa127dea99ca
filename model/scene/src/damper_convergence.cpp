#include "damprig/scene/damper_convergence.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/gear/convergence.hpp"
#include "damprig/scene/coupled_scene.hpp"

namespace damprig::scene {
namespace {

// The damper sweeps compare runs of one operating point with beads in it.
SceneSpec steady(SceneSpec spec) {
  if (spec.damper.kind != "particles") {
    throw ConfigError(fmt::format(
        "scene '{}': the damper sweeps need damper.kind = \"particles\" (it is \"{}\"); set it "
        "with --set 'damper.kind=\"particles\"'",
        spec.name, spec.damper.kind));
  }
  return steady_operating_point(std::move(spec));
}

DamperSpec configure(DamperSpec d, const DamperConvergenceCase& c) {
  d.time_step.dt_s.reset();
  d.time_step.steps_per_contact = c.steps_per_contact;
  d.time_step.stiffness_scale = c.stiffness_scale;
  // Overlaps scale as E^-2/5: a softened bed must not trip a bound set for the real modulus.
  d.anomalies.max_overlap_ratio =
      std::min(0.5, d.anomalies.max_overlap_ratio * std::pow(c.stiffness_scale, -0.4));
  if (c.linear_law) {
    d.law = HertzMindlinParams{};
    const double tc = compile(d).shortest_contact_time();
    d.law = LinearSpringDashpotParams{tc, 2.0 / 7.0};
    if (d.contact_end == ContactEnd::kClampedThornton) d.contact_end = ContactEnd::kClamped;
  }
  return d;
}

bool is_dem(DamperLevel l) { return l == DamperLevel::kDem2d || l == DamperLevel::kDem3d; }

DamperRunMeasures measure_run(const SceneModel& scene, DamperLevel level) {
  DamperRunMeasures m;
  const Model& model = scene.model();
  {
    SceneRun run(level == scene.level() ? scene : scene.at_level(level));
    if (is_dem(level)) {
      // The level's own DEM model: a dem2d level of a 3D file runs a 2D model of its own.
      const DamperModel& dem = run.model().kernel()->model();
      m.dt_s = dem.dt();
      m.steps_per_contact = dem.steps_per_contact();
    }
    // The settle comes with the first sample; the window's dissipation starts after it.
    SignalBlock first, rest;
    Status st = run.advance(1, first);
    const DemEnergy e0 = run.damper_energy();
    if (st.ok()) st = run.advance(std::max<std::int64_t>(1, model.record_samples - 1), rest);
    if (!st.ok()) {
      m.ok = false;
      m.failure = st.message();
      return m;
    }
    const DemEnergy e1 = run.damper_energy();
    const HousingMeasures h = housing_measures(model, rest);
    const double window = rest.duration_s();
    const SimulationDiagnostics d = run.diagnostics();
    m.ok = true;
    m.wall_per_simulated_s = d.wall_per_simulated_s();
    m.cpu_per_simulated_s = d.cpu_per_simulated_s();
    m.radial_rms = h.radial_rms;
    m.harmonics = h.harmonics;
    m.dissipated_power_w = (e1.dissipated() - e0.dissipated()) / window;
    m.collision_power_w = (e1.dissipated_normal - e0.dissipated_normal) / window;
    m.friction_power_w = (e1.dissipated_tangential + e1.dissipated_rolling -
                          e0.dissipated_tangential - e0.dissipated_rolling) /
                         window;
    const double scale = e1.kinetic + e1.dissipated();
    m.energy_residual_ratio = scale > 0 ? std::abs(e1.residual()) / scale : 0.0;
  }
  return m;
}

double relative(double x, double ref) { return ref != 0 ? std::abs(x - ref) / std::abs(ref) : 0.0; }

SceneModel compile_case(const SceneSpec& spec, const DamperSpec& file,
                        const DamperConvergenceCase& c) {
  CoupledSceneOptions o;
  o.level = c.level;
  o.damper = configure(file, c);
  return SceneModel(spec, o);
}

}  // namespace

DamperConvergenceCase damper_reference_case() {
  return {"reference dem3d, real E, 100 steps/contact", DamperLevel::kDem3d, 100.0, 1.0, false};
}

std::vector<DamperConvergenceCase> default_damper_convergence_cases(double file_spc) {
  using L = DamperLevel;
  std::vector<DamperConvergenceCase> v;
  for (double spc : {10.0, 20.0, 50.0}) {
    v.push_back({fmt::format("dem3d {:g} steps/contact", spc), L::kDem3d, spc, 1.0, false});
  }
  if (std::abs(file_spc - 10) > 1e-9 && std::abs(file_spc - 20) > 1e-9 &&
      std::abs(file_spc - 50) > 1e-9 && std::abs(file_spc - 100) > 1e-9) {
    v.push_back({fmt::format("dem3d {:g} steps/contact (file)", file_spc), L::kDem3d, file_spc, 1.0,
                 false});
  }
  v.push_back({"dem3d E x 0.1", L::kDem3d, file_spc, 0.1, false});
  v.push_back({"dem3d E x 0.01", L::kDem3d, file_spc, 0.01, false});
  v.push_back({"dem3d linear law", L::kDem3d, file_spc, 1.0, true});
  v.push_back({"dem2d", L::kDem2d, file_spc, 1.0, false});
  for (L l : {L::kEffectiveMass, L::kFrictionPendulum, L::kPlasticSlug, L::kLockedBed, L::kNone}) {
    v.push_back({damper_level_name(l), l, file_spc, 1.0, false});
  }
  return v;
}

DamperConvergenceReport run_damper_convergence(SceneSpec spec,
                                               const std::vector<DamperConvergenceCase>& cases) {
  spec = steady(std::move(spec));
  const DamperSpec file = scene_damper_spec(spec);
  DamperConvergenceReport rep;
  rep.scene = spec.name;
  rep.damper_file = spec.damper.dem.filename().string();
  rep.gear_rpm = damper_body_rpm(spec, spec.operating.profile_rpm.front());
  rep.duration_s = spec.run.duration_s;
  rep.settle_s = spec.run.settle_s;
  rep.reference = damper_reference_case();
  const SceneModel ref_scene = compile_case(spec, file, rep.reference);
  rep.beads = ref_scene.damper().bead_count();
  rep.mesh_frequency_hz = ref_scene.model().mesh_frequency_hz(0.0);
  rep.reference_run = measure_run(ref_scene, rep.reference.level);
  if (!rep.reference_run.ok) throw SimulationError("reference run: " + rep.reference_run.failure);
  const DamperRunMeasures& ref = rep.reference_run;
  for (const auto& c : cases) {
    DamperConvergenceRow row;
    row.config = c;
    try {
      row.run = measure_run(compile_case(spec, file, c), c.level);
    } catch (const ConfigError& e) {
      row.run.failure = e.what();  // e.g. a level this damper cannot be built at
    }
    if (row.run.ok) {
      row.rms_error = relative(row.run.radial_rms, ref.radial_rms);
      for (std::size_t k = 0; k < ref.harmonics.size() && k < row.run.harmonics.size(); ++k) {
        row.harmonic_errors.push_back(relative(row.run.harmonics[k], ref.harmonics[k]));
      }
      row.power_error = relative(row.run.dissipated_power_w, ref.dissipated_power_w);
    }
    rep.rows.push_back(std::move(row));
  }
  return rep;
}

namespace {

// The mean of runs of one level over packings; the first run that stopped, if one did.
DamperRunMeasures mean_of(const std::vector<DamperRunMeasures>& runs) {
  for (const auto& r : runs) {
    if (!r.ok) return r;
  }
  DamperRunMeasures m = runs.front();
  const auto n = static_cast<double>(runs.size());
  auto avg = [&](double DamperRunMeasures::* f) {
    double t = 0;
    for (const auto& r : runs) t += r.*f;
    m.*f = t / n;
  };
  for (auto f : {&DamperRunMeasures::wall_per_simulated_s, &DamperRunMeasures::cpu_per_simulated_s,
                 &DamperRunMeasures::radial_rms, &DamperRunMeasures::dissipated_power_w,
                 &DamperRunMeasures::collision_power_w, &DamperRunMeasures::friction_power_w}) {
    avg(f);
  }
  for (std::size_t k = 0; k < m.harmonics.size(); ++k) {
    double t = 0;
    for (const auto& r : runs) t += k < r.harmonics.size() ? r.harmonics[k] : 0.0;
    m.harmonics[k] = t / n;
  }
  for (const auto& r : runs)
    m.energy_residual_ratio = std::max(m.energy_residual_ratio, r.energy_residual_ratio);
  return m;
}

}  // namespace

SelectorCheckReport run_selector_check(SceneSpec spec,
                                       const std::vector<SelectorCheckScene>& scenes,
                                       double reference_spc, int packings) {
  if (packings < 1)
    throw ConfigError(fmt::format("selector check: packings = {}: must be >= 1", packings));
  spec = steady(std::move(spec));
  const DamperSpec file = scene_damper_spec(spec);
  SelectorCheckReport rep;
  rep.scene = spec.name;
  rep.damper_file = spec.damper.dem.filename().string();
  rep.duration_s = spec.run.duration_s;
  rep.settle_s = spec.run.settle_s;
  rep.reference_steps_per_contact = reference_spc;
  for (const auto& s : scenes) {
    const bool known = std::any_of(file.materials.begin(), file.materials.end(),
                                   [&](const DemMaterialSpec& m) { return m.name == s.material; });
    if (!known) {
      throw ConfigError(
          fmt::format("{}: no material '{}' in damper.materials to fill the holes with",
                      file.source, s.material));
    }
    DamperSpec d = file;
    for (auto& c : d.cavities) {
      c.material = s.material;
      c.fill_ratio = s.fill_ratio;
      c.bead_count.reset();
    }
    SelectorCheckRow row;
    row.scene = s;
    row.tolerance = spec.damper.tolerance;
    std::vector<DamperRunMeasures> picked_runs, reference_runs, locked_runs;
    const DamperConvergenceCase ref_case{"reference", DamperLevel::kDem3d, reference_spc, 1.0,
                                         false};
    DamperConvergenceCase locked_case = ref_case;
    locked_case.level = DamperLevel::kLockedBed;
    bool pick_is_reference = false;
    for (int k = 0; k < packings; ++k) {
      SceneSpec sp = spec;
      sp.operating.profile_rpm = {s.rpm};
      // The seed places the beads (lattice jitter); the sensor noise itself is off.
      sp.sensor.noise_seed = spec.sensor.noise_seed + static_cast<std::uint64_t>(k);
      CoupledSceneOptions pick_opt;
      pick_opt.damper = d;
      const SceneModel picked(sp, pick_opt);
      if (k == 0) {
        row.pick = picked.level();
        row.reasons = picked.level_reasons();
        row.slip_number = picked.slip_number();
        row.lift_number = picked.lift_number();
        row.beads = picked.damper().bead_count();
        pick_is_reference = row.pick == DamperLevel::kDem3d && !d.time_step.dt_s &&
                            std::abs(d.time_step.steps_per_contact - reference_spc) < 1e-9 &&
                            d.time_step.stiffness_scale == 1.0 &&
                            std::holds_alternative<HertzMindlinParams>(d.law);
      }
      picked_runs.push_back(measure_run(picked, row.pick));

      const SceneModel ref_scene = compile_case(sp, d, ref_case);
      row.steps_per_contact = ref_scene.damper().steps_per_contact();
      reference_runs.push_back(pick_is_reference ? picked_runs.back()
                                                 : measure_run(ref_scene, DamperLevel::kDem3d));
      locked_runs.push_back(
          measure_run(compile_case(sp, d, locked_case), DamperLevel::kLockedBed));
      row.picked_rms_runs.push_back(picked_runs.back().radial_rms);
      row.reference_rms_runs.push_back(reference_runs.back().radial_rms);
      row.locked_rms_runs.push_back(locked_runs.back().radial_rms);
    }
    row.picked = mean_of(picked_runs);
    row.reference = mean_of(reference_runs);
    row.locked = mean_of(locked_runs);
    if (row.picked.ok && row.reference.ok) {
      row.rms_error = relative(row.picked.radial_rms, row.reference.radial_rms);
      row.power_error = relative(row.picked.dissipated_power_w, row.reference.dissipated_power_w);
    }
    rep.rows.push_back(std::move(row));
  }
  return rep;
}

ConvergenceReport run_convergence(SceneSpec spec, const std::vector<ConvergenceCase>& cases) {
  spec = steady_operating_point(std::move(spec));

  ConvergenceReport rep;
  rep.scene = spec.name;
  rep.duration_s = spec.run.duration_s;
  rep.reference = {"reference dp45 rtol 1e-11", "dp45", 1, 1, 1e-11};
  // Every case runs the scene as `simulate` does, beads included, at the level the reference
  // picked (the selector runs once).
  const SceneModel ref_scene(configure_numerics(spec, rep.reference));
  CoupledSceneOptions same_level;
  if (ref_scene.has_particles()) same_level.level = ref_scene.level();
  rep.damper_level = ref_scene.has_particles() ? damper_level_name(ref_scene.level()) : "none";
  const Model& ref_model = ref_scene.model();
  rep.mesh_frequency_hz = ref_model.mesh_frequency_hz(0.0);
  const SimulationResult ref = SceneRun(ref_scene).run();
  const HousingMeasures mref = housing_measures(ref_model, ref.acceleration);
  rep.reference_rms = mref.radial_rms;
  rep.reference_harmonics = mref.harmonics;
  rep.reference_wall_per_simulated_s = ref.diagnostics.wall_per_simulated_s();
  rep.reference_cpu_per_simulated_s = ref.diagnostics.cpu_per_simulated_s();

  for (const ConvergenceCase& c : cases) {
    ConvergenceRow row;
    row.config = c;
    const SceneModel scene(configure_numerics(spec, c), same_level);
    const Model& m = scene.model();
    row.stability_product = m.stability_product;
    const SimulationResult r = SceneRun(scene).run();
    if (r.status.ok()) {
      const HousingMeasures mm = housing_measures(m, r.acceleration);
      row.ok = true;
      row.dt_s = r.diagnostics.dt_s;
      row.wall_per_simulated_s = r.diagnostics.wall_per_simulated_s();
      row.cpu_per_simulated_s = r.diagnostics.cpu_per_simulated_s();
      row.rms_error = std::abs(mm.radial_rms - mref.radial_rms) / mref.radial_rms;
      for (std::size_t k = 0; k < mref.harmonics.size() && k < mm.harmonics.size(); ++k) {
        row.harmonic_errors.push_back(std::abs(mm.harmonics[k] - mref.harmonics[k]) /
                                      mref.harmonics[k]);
      }
      row.energy_residual = r.energy.relative_residual();
    } else {
      row.ok = false;
      row.failure = r.status.message();
      row.dt_s = m.dt;
    }
    row.steps_per_mesh_period = 1.0 / (rep.mesh_frequency_hz * row.dt_s);
    rep.rows.push_back(std::move(row));
  }
  return rep;
}

}  // namespace damprig::scene
