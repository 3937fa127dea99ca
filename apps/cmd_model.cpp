// damprig model convergence: the speed-versus-error sweep of the gear model on a scene.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_outputs.hpp"
#include "cli_support.hpp"
#include "damprig/analysis/frf.hpp"
#include "damprig/analysis/trial_stats.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/gear/convergence.hpp"
#include "damprig/gear/frf.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/gear/scene_spec.hpp"
#include "damprig/scene/coupled_scene.hpp"
#include "damprig/scene/damper_convergence.hpp"

namespace damprig::cli {
namespace {

struct ConvergenceOptions {
  std::string scene;
  std::vector<std::string> set;
  double duration = -1;
  double rpm = -1;
  bool damper = false;
  // selector-check
  std::vector<double> rpms;
  std::vector<std::string> beds;
  double reference_steps = 30;
  int packings = 1;  ///< selector-check: bead packings per scene
};

std::string pct(double x) { return fmt::format("{:.3f}", 100.0 * x); }

gear::SceneSpec load(const ConvergenceOptions& o) {
  ConfigDocument doc = load_config_file(o.scene);
  gear::SceneOverrides ov;
  ov.set = o.set;
  if (o.rpm >= 0) ov.rpm = o.rpm;
  if (o.duration > 0) ov.duration_s = o.duration;
  gear::apply_scene_overrides(doc, ov);
  return gear::load_scene(doc);
}

nlohmann::json to_json(const scene::DamperRunMeasures& m) {
  return {{"ok", m.ok},
          {"failure", m.failure},
          {"dt_s", m.dt_s},
          {"steps_per_contact", m.steps_per_contact},
          {"wall_per_simulated_s", m.wall_per_simulated_s},
          {"cpu_per_simulated_s", m.cpu_per_simulated_s},
          {"radial_rms_m_per_s2", m.radial_rms},
          {"harmonics_m_per_s2", m.harmonics},
          {"dissipated_power_w", m.dissipated_power_w},
          {"collision_power_w", m.collision_power_w},
          {"friction_power_w", m.friction_power_w},
          {"energy_residual_ratio", m.energy_residual_ratio}};
}

// The part of a SimulationError worth a table cell.
std::string short_failure(std::string why) {
  const auto pos = why.find("stopped at");
  if (pos != std::string::npos) why = why.substr(pos);
  return why;
}

void run_damper(const ConvergenceOptions& o, const GlobalOptions& global) {
  const gear::SceneSpec spec = load(o);
  const damper::DamperSpec file = scene::scene_damper_spec(spec);
  const scene::DamperConvergenceReport rep = scene::run_damper_convergence(
      spec, scene::default_damper_convergence_cases(file.time_step.steps_per_contact));
  const auto& ref = rep.reference_run;
  const std::size_t nh = ref.harmonics.size();
  if (global.json) {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& r : rep.rows) {
      rows.push_back({{"label", r.config.label},
                      {"level", damper::damper_level_name(r.config.level)},
                      {"stiffness_scale", r.config.stiffness_scale},
                      {"linear_law", r.config.linear_law},
                      {"run", to_json(r.run)},
                      {"rms_rel_error", r.rms_error},
                      {"harmonic_rel_errors", r.harmonic_errors},
                      {"power_rel_error", r.power_error}});
    }
    nlohmann::json j{{"scene", rep.scene},
                     {"damper_file", rep.damper_file},
                     {"beads", rep.beads},
                     {"gear_rpm", rep.gear_rpm},
                     {"mesh_frequency_hz", rep.mesh_frequency_hz},
                     {"duration_s", rep.duration_s},
                     {"settle_s", rep.settle_s},
                     {"reference", {{"label", rep.reference.label}, {"run", to_json(ref)}}},
                     {"rows", rows}};
    fmt::print("{}\n", j.dump());
    return;
  }
  fmt::print(
      "scene {} with {} ({} beads) at {:.0f} rpm of the damper's body: {:g} s recorded "
      "after {:g} s settle, mesh frequency {:.2f} Hz\n",
      rep.scene, rep.damper_file, rep.beads, rep.gear_rpm, rep.duration_s, rep.settle_s,
      rep.mesh_frequency_hz);
  fmt::print(
      "{}: dt {:.3g} us ({:.0f} steps/contact), radial RMS {:.5g} m/s^2, dissipated "
      "{:.4g} mW (collisions {:.4g}, friction {:.4g}), wall {:.3g} s/s, cpu {:.3g} s/s\n",
      rep.reference.label, ref.dt_s * 1e6, ref.steps_per_contact, ref.radial_rms,
      ref.dissipated_power_w * 1e3, ref.collision_power_w * 1e3, ref.friction_power_w * 1e3,
      ref.wall_per_simulated_s, ref.cpu_per_simulated_s);
  fmt::print("mesh harmonics (m/s^2):");
  for (std::size_t k = 0; k < nh; ++k) fmt::print(" {}x={:.4g}", k + 1, ref.harmonics[k]);
  fmt::print("\n\n");
  std::string head =
      "| case | dt (us) | wall s/s | cpu s/s | cost vs ref | power (mW) | power err % | RMS err % "
      "|";
  std::string rule = "|---|---|---|---|---|---|---|---|";
  for (std::size_t k = 0; k < nh; ++k) {
    head += fmt::format(" {}x err % |", k + 1);
    rule += "---|";
  }
  head += " audit residual |";
  rule += "---|";
  fmt::print("{}\n{}\n", head, rule);
  for (const auto& r : rep.rows) {
    if (!r.run.ok) {
      fmt::print("| {} | {} | stopped: {} |\n", r.config.label,
                 r.run.dt_s > 0 ? fmt::format("{:.3g}", r.run.dt_s * 1e6) : "-",
                 short_failure(r.run.failure));
      continue;
    }
    std::string line = fmt::format(
        "| {} | {} | {:.3g} | {:.3g} | {:.3g} | {:.4g} | {} | {} |", r.config.label,
        r.run.dt_s > 0 ? fmt::format("{:.3g}", r.run.dt_s * 1e6) : "-", r.run.wall_per_simulated_s,
        r.run.cpu_per_simulated_s, r.run.cpu_per_simulated_s / ref.cpu_per_simulated_s,
        r.run.dissipated_power_w * 1e3, ref.dissipated_power_w > 0 ? pct(r.power_error) : "-",
        pct(r.rms_error));
    for (double h : r.harmonic_errors) line += fmt::format(" {} |", pct(h));
    line += fmt::format(" {:.2e} |", r.run.energy_residual_ratio);
    fmt::print("{}\n", line);
  }
}

void run_selector_check(const ConvergenceOptions& o, const GlobalOptions& global) {
  const gear::SceneSpec spec = load(o);
  std::vector<scene::SelectorCheckScene> scenes;
  const std::vector<double> rpms =
      o.rpms.empty() ? std::vector<double>{spec.operating.profile_rpm.front()} : o.rpms;
  std::vector<std::pair<std::string, double>> beds;
  for (const auto& b : o.beds) {
    const auto colon = b.find(':');
    double fill = 0;
    try {
      if (colon == std::string::npos) throw std::invalid_argument(b);
      fill = std::stod(b.substr(colon + 1));
    } catch (const std::exception&) {
      throw ConfigError(fmt::format("--bed '{}': expected MATERIAL:FILL, e.g. steel_bead:0.36", b));
    }
    if (!(fill > 0 && fill <= 0.74)) {
      throw ConfigError(fmt::format("--bed '{}': fill must be in (0, 0.74]", b));
    }
    beds.emplace_back(b.substr(0, colon), fill);
  }
  if (beds.empty()) {
    const auto file = scene::scene_damper_spec(spec);
    if (file.cavities.empty() || !file.cavities.front().fill_ratio) {
      throw ConfigError("selector-check: give the beds with --bed MATERIAL:FILL");
    }
    beds.emplace_back(file.cavities.front().material, *file.cavities.front().fill_ratio);
  }
  for (double rpm : rpms) {
    for (const auto& [mat, fill] : beds) scenes.push_back({rpm, mat, fill});
  }
  const scene::SelectorCheckReport rep =
      scene::run_selector_check(spec, scenes, o.reference_steps, o.packings);
  if (global.json) {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& r : rep.rows) {
      rows.push_back({{"rpm", r.scene.rpm},
                      {"material", r.scene.material},
                      {"fill_ratio", r.scene.fill_ratio},
                      {"beads", r.beads},
                      {"slip_number", r.slip_number},
                      {"lift_number", r.lift_number},
                      {"reference_steps_per_contact", r.steps_per_contact},
                      {"pick", damper::damper_level_name(r.pick)},
                      {"reasons", r.reasons},
                      {"picked", to_json(r.picked)},
                      {"reference", to_json(r.reference)},
                      {"locked", to_json(r.locked)},
                      {"packings", r.packings()},
                      {"picked_rms_runs", r.picked_rms_runs},
                      {"reference_rms_runs", r.reference_rms_runs},
                      {"locked_rms_runs", r.locked_rms_runs},
                      {"rms_rel_error", r.rms_error},
                      {"power_rel_error", r.power_error},
                      {"tolerance", r.tolerance},
                      {"within", r.within()},
                      {"speedup", r.speedup()}});
    }
    fmt::print("{}\n", nlohmann::json{{"scene", rep.scene},
                                      {"damper_file", rep.damper_file},
                                      {"duration_s", rep.duration_s},
                                      {"settle_s", rep.settle_s},
                                      {"rows", rows}}
                           .dump());
    return;
  }
  const bool several = o.packings > 1;
  fmt::print(
      "scene {} with {}: {:g} s recorded after {:g} s settle; reference dem3d, real E, "
      "{:g} steps/contact{}\n\n",
      rep.scene, rep.damper_file, rep.duration_s, rep.settle_s, rep.reference_steps_per_contact,
      several ? fmt::format("; means over {} bead packings", o.packings) : "");
  fmt::print(
      "| rpm | material | fill | beads | S | L | pick | RMS ref (m/s^2) | {}beads vs locked % | "
      "pick err % | tolerance % | within | power ref (mW) | power pick (mW) | cpu ref s/s | "
      "cpu pick s/s | faster |\n|---|---|---|---|---|---|---|---|{}---|---|---|---|---|---|---|"
      "---|---|\n",
      several ? "ref sd over packings % | pick sd % | " : "", several ? "---|---|" : "");
  // Sample standard deviation of one packing's RMS, relative to the mean.
  const auto sd_pct = [](const std::vector<double>& v) {
    const auto t = analysis::trial_stats(v);
    return fmt::format("{:.2f}", 100.0 * t.std / t.mean);
  };
  for (const auto& r : rep.rows) {
    const auto cell = [](const scene::DamperRunMeasures& m, double v, const char* f) {
      return m.ok ? fmt::format(fmt::runtime(f), v) : "stopped";
    };
    fmt::print(
        "| {:.0f} | {} | {:.2f} | {} | {:.3g} | {:.3g} | {} | {} | {}{} | {} | {:.0f} | {} | {} "
        "| {} | {} | {} | {} |\n",
        r.scene.rpm, r.scene.material, r.scene.fill_ratio, r.beads, r.slip_number, r.lift_number,
        damper::damper_level_name(r.pick), cell(r.reference, r.reference.radial_rms, "{:.5g}"),
        several && r.reference.ok && r.picked.ok
            ? fmt::format("{} | {} | ", sd_pct(r.reference_rms_runs), sd_pct(r.picked_rms_runs))
            : (several ? "- | - | " : ""),
        r.reference.ok && r.locked.ok
            ? fmt::format("{:+.2f}", 100.0 * (r.reference.radial_rms / r.locked.radial_rms - 1))
            : "-",
        r.reference.ok && r.picked.ok ? pct(r.rms_error) : "-", 100.0 * r.tolerance,
        r.within() ? "yes" : "NO",
        cell(r.reference, r.reference.dissipated_power_w * 1e3, "{:.4g}"),
        cell(r.picked, r.picked.dissipated_power_w * 1e3, "{:.4g}"),
        cell(r.reference, r.reference.cpu_per_simulated_s, "{:.3g}"),
        cell(r.picked, r.picked.cpu_per_simulated_s, "{:.3g}"),
        r.reference.ok && r.picked.ok ? fmt::format("{:.0f}x", r.speedup()) : "-");
  }
  for (const auto& r : rep.rows) {
    for (const auto* m : {&r.picked, &r.reference, &r.locked}) {
      if (!m->ok) {
        fmt::print("{:.0f} rpm, {} {:.2f}: {}\n", r.scene.rpm, r.scene.material, r.scene.fill_ratio,
                   m->failure);
      }
    }
  }
}

void run(const ConvergenceOptions& o, const GlobalOptions& global) {
  if (o.damper) {
    run_damper(o, global);
    return;
  }
  const gear::SceneSpec spec = load(o);
  const gear::ConvergenceReport rep =
      scene::run_convergence(spec, gear::default_convergence_cases());
  const std::size_t nh = rep.reference_harmonics.size();

  if (global.json) {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& r : rep.rows) {
      rows.push_back({{"label", r.config.label},
                      {"ok", r.ok},
                      {"failure", r.failure},
                      {"dt_s", r.dt_s},
                      {"steps_per_mesh_period", r.steps_per_mesh_period},
                      {"omega_max_dt", r.stability_product},
                      {"wall_per_simulated_s", r.wall_per_simulated_s},
                      {"cpu_per_simulated_s", r.cpu_per_simulated_s},
                      {"rms_rel_error", r.rms_error},
                      {"harmonic_rel_errors", r.harmonic_errors},
                      {"energy_residual", r.energy_residual}});
    }
    nlohmann::json j{{"scene", rep.scene},
                     {"duration_s", rep.duration_s},
                     {"mesh_frequency_hz", rep.mesh_frequency_hz},
                     {"reference",
                      {{"label", rep.reference.label},
                       {"rms_m_per_s2", rep.reference_rms},
                       {"harmonics_m_per_s2", rep.reference_harmonics},
                       {"wall_per_simulated_s", rep.reference_wall_per_simulated_s},
                       {"cpu_per_simulated_s", rep.reference_cpu_per_simulated_s}}},
                     {"rows", rows}};
    fmt::print("{}\n", j.dump());
    return;
  }
  fmt::print("scene {}: {:g} s recorded, mesh frequency {:.2f} Hz\n", rep.scene, rep.duration_s,
             rep.mesh_frequency_hz);
  fmt::print("reference {}: radial RMS {:.5g} m/s^2, wall {:.4f} s/s, cpu {:.4f} s/s\n",
             rep.reference.label, rep.reference_rms, rep.reference_wall_per_simulated_s,
             rep.reference_cpu_per_simulated_s);
  fmt::print("mesh harmonics (m/s^2):");
  for (std::size_t k = 0; k < nh; ++k) fmt::print(" {}x={:.4g}", k + 1, rep.reference_harmonics[k]);
  fmt::print("\n\n");
  std::string head =
      "| case | dt (us) | steps/T_mesh | w_max dt | wall s/s | cpu s/s | RMS err % |";
  std::string rule = "|---|---|---|---|---|---|---|";
  for (std::size_t k = 0; k < nh; ++k) {
    head += fmt::format(" {}x err % |", k + 1);
    rule += "---|";
  }
  head += " energy residual |";
  rule += "---|";
  fmt::print("{}\n{}\n", head, rule);
  for (const auto& r : rep.rows) {
    if (!r.ok) {
      const std::string why = short_failure(r.failure);
      fmt::print("| {} | {:.3g} | {:.1f} | {:.2f} | diverged: {} |\n", r.config.label, r.dt_s * 1e6,
                 r.steps_per_mesh_period, r.stability_product, why);
      continue;
    }
    std::string line =
        fmt::format("| {} | {:.3g} | {:.1f} | {:.2f} | {:.4f} | {:.4f} | {} |", r.config.label,
                    r.dt_s * 1e6, r.steps_per_mesh_period, r.stability_product,
                    r.wall_per_simulated_s, r.cpu_per_simulated_s, pct(r.rms_error));
    for (double h : r.harmonic_errors) line += fmt::format(" {} |", pct(h));
    line += fmt::format(" {:.2e} |", r.energy_residual);
    fmt::print("{}\n", line);
  }
}

// The compiled structure: supports, static equilibrium under load and gravity, linearised modes.
void run_modes(const ConvergenceOptions& o, const GlobalOptions& global) {
  const gear::Model m = gear::compile(load(o));
  const bool box = m.structure == gear::Structure::kGearbox;
  nlohmann::json j;
  j["scene"] = m.spec.name;
  j["structure"] = box ? "gearbox" : "housings";
  j["gravity_m_per_s2"] = m.gravity;
  j["modes_hz"] = m.modes.frequencies_hz;
  j["max_mode_hz"] = m.modes.max_frequency_hz;
  j["static_newton_iterations"] = m.static_iterations;
  for (int i = 0; i < 2; ++i) {
    const auto& b = m.support[static_cast<std::size_t>(i)];
    const int cx = i == 0 ? gear::kX1 : gear::kX2;
    nlohmann::json s;
    s["law"] = b.ball ? "ball" : "linear";
    if (b.ball) {
      s["hertz_k_n_per_m1p5"] = b.hertz_k;
      s["clearance_m"] = b.clearance;
      s["balls"] = b.balls;
      s["cage_ratio"] = b.cage_ratio;
    } else {
      s["stiffness_n_per_m"] = b.k_linear;
    }
    s["shaft_compliance_m_per_n"] = b.shaft_compliance;
    s["static_centre_m"] = {m.q0[static_cast<std::size_t>(cx)],
                            m.q0[static_cast<std::size_t>(cx + 1)]};
    j[i == 0 ? "pinion_support" : "gear_support"] = s;
  }
  if (box) {
    j["static_gearbox"] = {{"x_m", m.q0[gear::kXb]}, {"y_m", m.q0[gear::kYb]},
                           {"phi_rad", m.q0[gear::kPhib]}};
    j["sensor_point_m"] = {m.sensor_x, m.sensor_y};
  }
  if (global.json) {
    fmt::print("{}\n", j.dump());
    return;
  }
  fmt::print("scene {}: {} structure, gravity {}\n", m.spec.name, j["structure"].get<std::string>(),
             m.gravity > 0 ? "on" : "off");
  for (int i = 0; i < 2; ++i) {
    const auto& b = m.support[static_cast<std::size_t>(i)];
    const int cx = i == 0 ? gear::kX1 : gear::kX2;
    const std::string law =
        b.ball ? fmt::format("ball law, K {:.3g} N/m^1.5 at the gear plane, {} balls, clearance "
                             "{:.3g} um{}",
                             b.hertz_k, b.balls, b.clearance * 1e6,
                             b.journal ? ", journal on the shaft" : "")
               : fmt::format("{:.4g} N/m (bearings in series with the shaft)", b.k_linear);
    fmt::print("  {} support: {}; static centre ({:.4g}, {:.4g}) um\n",
               i == 0 ? "pinion" : "gear", law, 1e6 * m.q0[static_cast<std::size_t>(cx)],
               1e6 * m.q0[static_cast<std::size_t>(cx + 1)]);
  }
  if (box) {
    fmt::print("  gearbox static: x {:.4g} um, y {:.4g} um, rocking {:.4g} urad; sensor at "
               "({:.1f}, {:.1f}) mm\n",
               1e6 * m.q0[gear::kXb], 1e6 * m.q0[gear::kYb], 1e6 * m.q0[gear::kPhib],
               1e3 * m.sensor_x, 1e3 * m.sensor_y);
  }
  std::string modes;
  for (double f : m.modes.frequencies_hz) modes += fmt::format("{}{:.1f}", modes.empty() ? "" : ", ", f);
  fmt::print("  linearised modes (mean mesh stiffness, contact closed): {} Hz\n", modes);
  fmt::print("  highest mode at the maximum mesh stiffness: {:.1f} Hz\n", m.modes.max_frequency_hz);
}

struct ModelFrfOptions {
  ConvergenceOptions scene;
  std::string direction = "y";
  double f_max_hz = 2000.0;
  double df_hz = 1.0;
  std::string output;
  bool force = false;
};

// The linearised FRF at the sensor point of the stopped rig (no load), the model's side of a
// hammer test.
void run_model_frf(const ModelFrfOptions& o, const GlobalOptions& global) {
  gear::SceneSpec spec = load(o.scene);
  spec.operating.power_w = 0.0;
  spec.operating.load_torque_n_m = 0.0;
  const gear::Model m = gear::compile(spec);
  analysis::FrequencyResponse r;
  r.estimator = "model (linearised at rest, mean mesh stiffness)";
  for (double f = o.df_hz; f <= o.f_max_hz + 1e-9; f += o.df_hz) r.frequency_hz.push_back(f);
  r.h1 = gear::sensor_frf(m, o.direction == "y" ? 1 : 0, r.frequency_hz);
  if (!o.output.empty()) {
    guard_output(o.output, OutputKind::kDocument, {o.scene.scene}, o.force);
    analysis::write_frf_csv(o.output, r,
                            fmt::format("damprig model frf {} --direction {}", o.scene.scene,
                                        o.direction));
  }
  nlohmann::json peaks = nlohmann::json::array();
  for (std::size_t k = 1; k + 1 < r.h1.size(); ++k) {
    const double a = std::abs(r.h1[k]);
    if (a > std::abs(r.h1[k - 1]) && a >= std::abs(r.h1[k + 1]))
      peaks.push_back({{"frequency_hz", r.frequency_hz[k]}, {"magnitude", a}});
  }
  if (global.json) {
    fmt::print("{}\n", nlohmann::json{{"scene", m.spec.name},
                                      {"direction", o.direction},
                                      {"sensor_point_m", {m.sensor_x, m.sensor_y}},
                                      {"peaks", peaks},
                                      {"output", o.output}}
                           .dump());
    return;
  }
  if (global.quiet) return;
  fmt::print("scene {}: accelerance at the sensor point along {}, {:g}-{:g} Hz\n", m.spec.name,
             o.direction, o.df_hz, o.f_max_hz);
  for (const auto& p : peaks) {
    fmt::print("  peak {:8.1f} Hz  |H| {:.4g} (m/s^2)/N\n", p["frequency_hz"].get<double>(),
               p["magnitude"].get<double>());
  }
  if (!o.output.empty()) fmt::print("FRF: {}\n", o.output);
}

void add_model_command(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand("model",
                                 "Model numerics: convergence sweeps of the gear model and the "
                                 "particle damper, the damper selector's check");
  cmd->require_subcommand(1);
  auto o = std::make_shared<ConvergenceOptions>();
  auto* conv = cmd->add_subcommand(
      "convergence",
      "Sweep integrators and steps against a fine reference: wall time per simulated second, "
      "housing-RMS and mesh-harmonic errors, energy residual");
  conv->add_option("scene", o->scene, "Scene file")->required()->check(existing_input());
  conv->add_option("--duration", o->duration, "Recorded duration in s")->check(CLI::PositiveNumber);
  conv->add_option("--rpm", o->rpm, "Constant input speed in rpm")->check(CLI::NonNegativeNumber);
  conv->add_option("--set", o->set, "Override a scene key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  conv->add_flag("--damper", o->damper,
                 "Sweep the particle damper's knobs and ladder levels instead (damper.kind = "
                 "particles): against 3D DEM at the real modulus and 100 steps per contact");
  conv->callback([o, &global] { run(*o, global); });

  auto* sel = cmd->add_subcommand(
      "selector-check",
      "Run the level the damper selector picks against the 3D DEM reference over a set of "
      "speeds and beds, and compare housing RMS with the scene's tolerance");
  sel->add_option("scene", o->scene, "Scene file (damper.kind = particles)")
      ->required()
      ->check(existing_input());
  sel->add_option("--rpm", o->rpms, "Input speeds in rpm (comma-separated)")
      ->delimiter(',')
      ->check(CLI::NonNegativeNumber);
  sel->add_option("--bed", o->beds,
                  "Bead material (of the damper file) and fill of every hole, MATERIAL:FILL "
                  "(repeatable; default the file's)");
  sel->add_option("--duration", o->duration, "Recorded duration in s")->check(CLI::PositiveNumber);
  sel->add_option("--reference-steps", o->reference_steps,
                  "Steps per contact of the 3D reference (>= 10)")
      ->check(CLI::Range(10.0, 1000.0));
  sel->add_option("--packings", o->packings,
                  "Bead packings per scene (noise seeds sensor.noise_seed, +1, ...): means are "
                  "compared and the scatter between packings shown (default 1)")
      ->check(CLI::Range(1, 100));
  sel->add_option("--set", o->set, "Override a scene key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  sel->callback([o, &global] { run_selector_check(*o, global); });

  auto* modes = cmd->add_subcommand(
      "modes", "The compiled structure: supports, static equilibrium and linearised modes");
  modes->add_option("scene", o->scene, "Scene file")->required()->check(existing_input());
  modes->add_option("--rpm", o->rpm, "Constant input speed in rpm")->check(CLI::NonNegativeNumber);
  modes->add_option("--set", o->set, "Override a scene key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  modes->callback([o, &global] { run_modes(*o, global); });

  auto fo = std::make_shared<ModelFrfOptions>();
  auto* frf = cmd->add_subcommand(
      "frf", "The linearised FRF at the sensor point of the stopped rig, as a hammer test sees it");
  frf->add_option("scene", fo->scene.scene, "Scene file")->required()->check(existing_input());
  frf->add_option("--direction", fo->direction, "Force and response direction: x or y")
      ->check(CLI::IsMember({"x", "y"}));
  frf->add_option("--f-max", fo->f_max_hz, "Highest frequency, Hz")->check(CLI::Range(1.0, 1e5));
  frf->add_option("--df", fo->df_hz, "Frequency step, Hz")->check(CLI::Range(1e-3, 1e3));
  frf->add_option("-o,--output", fo->output, "FRF file to write (.csv)");
  frf->add_flag("-f,--force", fo->force, "Replace an existing FRF file");
  frf->add_option("--set", fo->scene.set, "Override a scene key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  frf->callback([fo, &global] { run_model_frf(*fo, global); });
}

}  // namespace
DAMPRIG_COMMAND("41-model", add_model_command);
}  // namespace damprig::cli
