// damprig simulate: run a scene through the gear-pair model and write the simulated
// accelerometer recording, with the same metadata a measured recording carries.
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/recording.hpp"
#include "damprig/common/version.hpp"
#include "damprig/model/harmonics.hpp"
#include "damprig/model/model.hpp"
#include "damprig/model/simulator.hpp"

namespace damprig::cli {
namespace {

struct SimulateOptions {
  std::string scene;
  std::string output;
  std::vector<std::string> set;
  double duration = -1;
  double rpm = -1;
  std::int64_t seed = -1;
};

void run(const SimulateOptions& o, const GlobalOptions& global) {
  ConfigDocument doc = load_config_file(o.scene);
  model::SceneOverrides ov;
  ov.set = o.set;
  if (o.rpm >= 0) ov.rpm = o.rpm;
  if (o.duration > 0) ov.duration_s = o.duration;
  if (o.seed >= 0) ov.seed = static_cast<std::uint64_t>(o.seed);
  model::apply_scene_overrides(doc, ov);
  const model::SceneSpec spec = model::load_scene(doc);
  const model::Model m = model::compile(spec);
  log_info(fmt::format("simulating '{}': {} s after {} s settle, {} step {:.3g} s, grid {:.0f} Hz",
                       spec.name, spec.run.duration_s, spec.run.settle_s, spec.numerics.integrator,
                       m.dt, m.grid_rate_hz));
  model::SimulationResult r = model::simulate(m);

  Recording rec;
  auto& meta = rec.meta;
  std::tie(meta.start_time_utc, meta.start_time_unix_ns) = utc_now();
  meta.rig_id = spec.name;
  meta.trial = spec.run.trial;
  meta.source = "sim:" + spec.name;
  meta.notes = spec.description;
  meta.operating_point.rpm = spec.operating.profile_rpm.front() * 1.0;
  const double t0 = static_cast<double>(m.settle_samples) / m.output_rate_hz;
  meta.operating_point.load_nm = m.load_torque_at(t0);
  meta.operating_point.power_w = m.load_torque_at(t0) * m.profile.omega(t0) * m.rb1 / m.rb2;
  meta.damper.kind = spec.damper.kind;
  if (spec.damper.kind != "none") {
    meta.damper.material = spec.damper.material;
    meta.damper.bead_diameter_m = spec.damper.bead_diameter_m;
    meta.damper.fill_ratio = spec.damper.fill_ratio;
  }
  for (const auto& c : spec.damper.cavities) meta.damper.holes += c.count;
  meta.gears.pinion_teeth = spec.pinion.teeth;
  meta.gears.gear_teeth = spec.gear.teeth;
  meta.gears.rpm_shaft = "input";
  meta.axes.horizontal = spec.sensor.horizontal_axis;
  meta.axes.vertical = spec.sensor.vertical_axis;
  meta.axes.axial = spec.sensor.axial_axis;
  meta.software_version = kVersion;
  meta.git_hash = kGitHash;
  meta.config_toml = model::to_toml_text(doc);
  meta.extra["seed"] = std::to_string(spec.sensor.noise_seed);
  meta.extra["model.integrator"] = spec.numerics.integrator;
  meta.extra["model.dt_s"] = fmt::format("{:.6g}", r.diagnostics.dt_s);
  meta.extra["model.sensor_housing"] = spec.sensor.housing;
  meta.extra["model.energy_residual"] = fmt::format("{:.3g}", r.energy.relative_residual());
  meta.extra["model.separated_fraction"] = fmt::format("{:.4f}", r.diagnostics.separated_fraction);
  meta.extra["model.mesh_stiffness_mean_n_per_m"] = fmt::format("{:.6g}", m.stiffness.mean());
  rec.data = std::move(r.acceleration);
  acquisition::write_recording(o.output, rec);

  const auto rms_of = [&](char axis) {
    const int c = rec.data.find_axis(axis);
    return c < 0 ? 0.0 : model::rms(rec.data.channel(static_cast<std::size_t>(c)));
  };
  const auto& e = r.energy;
  if (global.json) {
    nlohmann::json j{{"output", o.output},
                     {"scene", spec.name},
                     {"n_samples", rec.data.n_samples()},
                     {"sample_rate_hz", rec.data.sample_rate_hz()},
                     {"rms_m_s2", {{"x", rms_of('x')}, {"y", rms_of('y')}, {"z", rms_of('z')}}},
                     {"separated_fraction", r.diagnostics.separated_fraction},
                     {"energy",
                      {{"input_work_j", e.input_work},
                       {"output_work_j", e.output_work},
                       {"excitation_work_j", e.excitation_work},
                       {"external_work_j", e.external_work},
                       {"dissipated_j", e.dissipated},
                       {"stored_change_j", e.stored_change},
                       {"residual_j", e.residual},
                       {"relative_residual", e.relative_residual()}}},
                     {"wall_time_s", r.diagnostics.wall_time_s}};
    fmt::print("{}\n", j.dump());
  } else if (!global.quiet) {
    fmt::print("{}: {} samples x 3 at {:g} Hz ({:g} s); RMS x {:.4g}, y {:.4g}, z {:.4g} m/s^2\n",
               o.output, rec.data.n_samples(), rec.data.sample_rate_hz(), rec.data.duration_s(),
               rms_of('x'), rms_of('y'), rms_of('z'));
    fmt::print(
        "energy: in {:.6g} J, out {:.6g} J, excitation {:.6g} J, dissipated {:.6g} J, "
        "stored change {:.6g} J, residual {:.3g} J ({:.2g} of dissipated)\n",
        e.input_work, e.output_work, e.excitation_work, e.dissipated, e.stored_change, e.residual,
        e.relative_residual());
    fmt::print(
        "contact lost {:.1f} % of the time, {} separations, {} back-flank impacts; "
        "{:.3g} s wall\n",
        100.0 * r.diagnostics.separated_fraction, r.diagnostics.separations,
        r.diagnostics.back_contacts, r.diagnostics.wall_time_s);
  }
}

void add_simulate_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<SimulateOptions>();
  auto* cmd = app.add_subcommand(
      "simulate", "Simulate a scene (gear pair on bearings and housings) into a recording");
  cmd->add_option("scene", o->scene, "Scene file (configs/scenes/*.toml)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", o->output, "Output recording; format from the extension")
      ->required();
  cmd->add_option("--duration", o->duration, "Recorded duration in s (run.duration_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rpm", o->rpm, "Constant input speed in rpm (replaces the profile)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--set", o->set, "Override a scene key: key.path=value (repeatable)");
  cmd->add_option("--seed", o->seed, "Sensor-noise seed (sensor.noise_seed)")
      ->check(CLI::NonNegativeNumber);
  cmd->footer("Exit code 7 when the run diverges (the message names the cause and the time).");
  cmd->callback([o, &global] { run(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("40-simulate", add_simulate_command);
}  // namespace damprig::cli
