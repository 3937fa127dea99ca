// damprig simulate: run a scene through the gear-pair model and write the simulated
// accelerometer recording, with the same metadata a measured recording carries.
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_outputs.hpp"
#include "cli_support.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/recording.hpp"
#include "damprig/common/status.hpp"
#include "damprig/common/version.hpp"
#include "damprig/gear/harmonics.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/gear/simulation.hpp"
#include "damprig/scene/coupled_scene.hpp"

namespace damprig::cli {
namespace {

struct SimulateOptions {
  std::string scene;
  std::string output;
  std::vector<std::string> set;
  double duration = -1;
  double rpm = -1;
  std::int64_t seed = -1;
  std::string level;
  bool escalate = false;
  bool force = false;
  int threads = 0;
};

void run(const SimulateOptions& o, const GlobalOptions& global) {
  use_threads(o.threads);
  guard_output(o.output,
               document_or_recording(o.output) == OutputKind::kDocument ? OutputKind::kDocument
                                                                        : OutputKind::kRecording,
               {o.scene}, o.force);
  ConfigDocument doc = load_config_file(o.scene);
  gear::SceneOverrides ov;
  ov.set = o.set;
  if (o.rpm >= 0) ov.rpm = o.rpm;
  if (o.duration > 0) ov.duration_s = o.duration;
  if (o.seed >= 0) ov.seed = static_cast<std::uint64_t>(o.seed);
  gear::apply_scene_overrides(doc, ov);
  const gear::SceneSpec spec = gear::load_scene(doc);
  scene::CoupledSceneOptions copt;
  if (!o.level.empty()) copt.level = damper::parse_damper_level(o.level, "--level");
  const scene::SceneModel scene(spec, copt);
  const gear::Model& m = scene.model();
  log_info(fmt::format("simulating '{}': {} s after {} s settle, {} step {:.3g} s, grid {:.0f} Hz",
                       spec.name, spec.run.duration_s, spec.run.settle_s, spec.numerics.integrator,
                       m.dt, m.grid_rate_hz));
  if (scene.has_particles()) {
    log_info(fmt::format("particle damper ({} beads) at level {}:", scene.bead_count(),
                         damper::damper_level_name(scene.level())));
    for (const auto& reason : scene.level_reasons()) log_info("  " + reason);
  }
  scene::SceneRun run(scene);
  if (run.state().run_up_cpu_s > 0.0) {
    log_info(fmt::format("beds settled at rest for {:g} s and spun up over {:g} s before t = 0: "
                         "{:.3g} s CPU",
                         spec.damper.bed_settle_s, spec.damper.run_up_s,
                         run.state().run_up_cpu_s));
  }
  gear::SimulationResult r = run.run();
  throw_if_error(r.status);

  Recording rec;
  rec.meta = scene::scene_recording_meta(scene, doc);
  auto& meta = rec.meta;
  std::tie(meta.start_time_utc, meta.start_time_unix_ns) = utc_now();
  meta.extra["model.dt_s"] = fmt::format("{:.6g}", r.diagnostics.dt_s);
  meta.extra["model.energy_residual"] = fmt::format("{:.3g}", r.energy.relative_residual());
  meta.extra["model.separated_fraction"] = fmt::format("{:.4f}", r.diagnostics.separated_fraction);
  const damper::DemEnergy de = run.damper_energy();
  if (scene.has_particles()) {
    meta.extra["model.damper_dissipated_j"] = fmt::format("{:.6g}", de.dissipated());
  }
  std::optional<scene::EscalationCheck> esc;
  if (o.escalate) {
    if (!scene.has_particles()) {
      throw ConfigError("--escalate: the scene has no particles (damper.kind = \"particles\")");
    }
    log_info(fmt::format("escalation check: running level {} once to compare",
                         damper::damper_level_name(scene::escalation_level(scene.level()))));
    esc = scene::escalation_check(scene, r);
    throw_if_error(esc->status);
  }

  rec.data = std::move(r.acceleration);
  acquisition::write_recording(o.output, rec);

  const auto rms_of = [&](char axis) {
    const int c = rec.data.find_axis(axis);
    return c < 0 ? 0.0 : gear::rms(rec.data.channel(static_cast<std::size_t>(c)));
  };
  const auto& e = r.energy;
  if (global.json) {
    nlohmann::json j{{"output", o.output},
                     {"scene", spec.name},
                     {"n_samples", rec.data.n_samples()},
                     {"sample_rate_hz", rec.data.sample_rate_hz()},
                     {"rms_m_per_s2", {{"x", rms_of('x')}, {"y", rms_of('y')}, {"z", rms_of('z')}}},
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
    if (scene.has_particles()) {
      j["damper"] = {{"level", damper::damper_level_name(scene.level())},
                     {"reasons", scene.level_reasons()},
                     {"beads", scene.bead_count()},
                     {"dissipated_j", de.dissipated()},
                     {"run_up",
                      {{"bed_settle_s", spec.damper.bed_settle_s},
                       {"run_up_s", spec.damper.run_up_s},
                       {"cpu_s", run.state().run_up_cpu_s}}},
                     {"dissipated_normal_j", de.dissipated_normal},
                     {"dissipated_tangential_j", de.dissipated_tangential},
                     {"dissipated_rolling_j", de.dissipated_rolling},
                     {"residual_j", de.residual()}};
    }
    if (esc) {
      j["escalation"] = {{"level", damper::damper_level_name(esc->level)},
                         {"next", damper::damper_level_name(esc->next)},
                         {"radial_rms_m_per_s2", esc->radial_rms},
                         {"radial_rms_next_m_per_s2", esc->radial_rms_next},
                         {"relative_difference", esc->relative_difference},
                         {"tolerance", esc->tolerance},
                         {"within_tolerance", esc->within()},
                         {"cpu_s", esc->cpu_s},
                         {"cpu_s_next", esc->cpu_s_next}};
    }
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
    if (scene.has_particles()) {
      fmt::print(
          "particle damper at level {}: dissipated {:.4g} J (collisions {:.4g}, friction "
          "{:.4g}, rolling {:.4g}), audit residual {:.3g} J\n",
          damper::damper_level_name(scene.level()), de.dissipated(), de.dissipated_normal,
          de.dissipated_tangential, de.dissipated_rolling, de.residual());
    }
    if (esc) {
      fmt::print(
          "escalation check: {} gives radial RMS {:.5g} m/s^2, {} gives {:.5g} ({:.2f} % apart, "
          "tolerance {:.2f} %): {}; CPU {:.3g} s against {:.3g} s\n",
          damper::damper_level_name(esc->level), esc->radial_rms,
          damper::damper_level_name(esc->next), esc->radial_rms_next,
          100.0 * esc->relative_difference, 100.0 * esc->tolerance,
          esc->within() ? "the cheaper level holds" : "the cheaper level is outside the tolerance",
          esc->cpu_s, esc->cpu_s_next);
    }
  }
}

void add_simulate_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<SimulateOptions>();
  auto* cmd = app.add_subcommand(
      "simulate", "Simulate a scene (gear pair on bearings in a gearbox or on housings) into a recording");
  cmd->add_option("scene", o->scene, "Scene file (configs/scenes/*.toml)")
      ->required()
      ->check(existing_input());
  cmd->add_option("-o,--output", o->output, "Output recording; format from the extension")
      ->required();
  cmd->add_flag("-f,--force", o->force, "Replace an existing recording");
  cmd->add_option("--duration", o->duration, "Recorded duration in s (run.duration_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rpm", o->rpm, "Constant input speed in rpm (replaces the profile)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--threads", o->threads,
                  "Threads stepping the damper's holes (default: all cores; results do not "
                  "depend on it)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--set", o->set, "Override a scene key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--seed", o->seed, "Sensor-noise seed (sensor.noise_seed)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--level", o->level,
                  "Particle-damper fidelity level (none, locked_bed, slug, pendulum, "
                  "effective_mass, dem2d, dem3d); default: the scene's damper.level, auto = the "
                  "selector");
  cmd->add_flag("--escalate", o->escalate,
                "Escalation check: also run the next damper level once (same seed and length) "
                "and compare housing radial RMS against the scene's damper.tolerance");
  cmd->footer("Exit code 7 when the run diverges (the message names the cause and the time).");
  cmd->callback([o, &global] { run(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("40-simulate", add_simulate_command);
}  // namespace damprig::cli
