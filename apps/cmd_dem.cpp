// damprig dem: a damper file run on its own drive, without a gear (bed design, DEM checks).
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/status.hpp"
#include "damprig/damper/dem_particle_damper.hpp"
#include "damprig/scene/dem_run.hpp"

namespace damprig::cli {
namespace {

struct DemOptions {
  std::string file;
  std::vector<std::string> set;
  double duration = -1;
  double rpm = -1;
  int dim = 0;
  int threads = 0;
};

nlohmann::json energy_json(const damper::DemEnergy& e) {
  return {{"kinetic_j", e.kinetic},
          {"elastic_j", e.elastic},
          {"initial_j", e.initial},
          {"work_walls_j", e.work_walls},
          {"work_field_j", e.work_field},
          {"dissipated_normal_j", e.dissipated_normal},
          {"dissipated_tangential_j", e.dissipated_tangential},
          {"dissipated_rolling_j", e.dissipated_rolling},
          {"residual_j", e.residual()}};
}

void run(const DemOptions& o, const GlobalOptions& global) {
  use_threads(o.threads);
  ConfigDocument doc = load_config_file(o.file);
  for (const auto& s : o.set) apply_override(doc, s);
  damper::DamperScene scene = damper::read_damper_scene(doc);
  if (o.duration > 0) scene.drive.duration_s = o.duration;
  if (o.rpm >= 0) scene.drive.speed_rpm = o.rpm;
  if (o.dim != 0) scene.damper.dimension = o.dim;
  const scene::DamperSceneResult r = scene::run_damper_scene(scene);
  throw_if_error(r.status);
  const auto& sel = r.selection;
  if (global.json) {
    nlohmann::json holes = nlohmann::json::array();
    for (const auto& e : r.hole_energy) holes.push_back(energy_json(e));
    fmt::print("{}\n", nlohmann::json{{"file", o.file},
                                      {"dimension", r.dimension},
                                      {"beads", r.beads},
                                      {"dt_s", r.dt_s},
                                      {"steps_per_contact", r.steps_per_contact},
                                      {"shortest_contact_pair", r.shortest_pair},
                                      {"longest_contact_s", r.longest_contact_s},
                                      {"selector",
                                       {{"level", damper::damper_level_name(sel.level)},
                                        {"slip_number", sel.slip_number},
                                        {"lift_number", sel.lift_number},
                                        {"reasons", sel.reasons}}},
                                      {"simulated_s", r.simulated_s},
                                      {"rest_settle",
                                       {{"s", r.rest_settle_s},
                                        {"cpu_s", r.settle_cpu_s},
                                        {"settled_load_n", r.settled_load_n}}},
                                      {"steps", r.steps},
                                      {"cpu_s", r.cpu_s},
                                      {"wall_s", r.wall_s},
                                      {"particle_steps_per_cpu_s", r.particle_steps_per_cpu_s},
                                      {"mean_wall_load_gear_frame",
                                       {{"from_s", r.averaged_from_s},
                                        {"force_n", {r.mean_force_x_n, r.mean_force_y_n}},
                                        {"torque_n_m", r.mean_torque_n_m}}},
                                      {"energy", energy_json(r.total)},
                                      {"holes", holes},
                                      {"anomalies",
                                       {{"total", r.anomalies.total()},
                                        {"worst_overlap_ratio", r.anomalies.worst_overlap_ratio}}}}
                           .dump());
    return;
  }
  fmt::print(
      "{}: {}D DEM, {} beads, dt {:.4g} us ({:.1f} steps over the shortest contact, {}); "
      "longest contact {:.3g} us\n",
      o.file, r.dimension, r.beads, r.dt_s * 1e6, r.steps_per_contact, r.shortest_pair,
      r.longest_contact_s * 1e6);
  fmt::print("selector for this drive: {} (S = {:.3g}, L = {:.3g})\n",
             damper::damper_level_name(sel.level), sel.slip_number, sel.lift_number);
  for (const auto& why : sel.reasons) fmt::print("  {}\n", why);
  if (r.rest_settle_s > 0) {
    fmt::print("settled at rest for {:g} s ({:.3g} s CPU): the beds load the gear with ({:.5g}, "
               "{:.5g}) N; loads and the audit below are from the spin start\n",
               r.rest_settle_s, r.settle_cpu_s, r.settled_load_n[0], r.settled_load_n[1]);
  }
  fmt::print(
      "ran {:g} s in {} steps: {:.3g} s CPU ({:.3g} s wall), {:.3g} particle-steps per "
      "CPU s, {:.3g} CPU s per simulated s\n",
      r.simulated_s, r.steps, r.cpu_s, r.wall_s, r.particle_steps_per_cpu_s,
      r.cpu_s / r.simulated_s);
  fmt::print(
      "mean wall load on the gear from t = {:g} s, gear frame: F = ({:.6g}, {:.6g}) N, "
      "T = {:.6g} N m\n",
      r.averaged_from_s, r.mean_force_x_n, r.mean_force_y_n, r.mean_torque_n_m);
  fmt::print(
      "\n| hole | work by walls (J) | work by field (J) | kinetic (J) | elastic (J) | "
      "collisions (J) | friction (J) | rolling (J) | residual (J) |\n"
      "|---|---|---|---|---|---|---|---|---|\n");
  const auto row = [](const std::string& name, const damper::DemEnergy& e) {
    fmt::print("| {} | {:.6g} | {:.6g} | {:.6g} | {:.4g} | {:.6g} | {:.6g} | {:.4g} | {:.3g} |\n",
               name, e.work_walls, e.work_field, e.kinetic, e.elastic, e.dissipated_normal,
               e.dissipated_tangential, e.dissipated_rolling, e.residual());
  };
  for (std::size_t h = 0; h < r.hole_energy.size(); ++h) row(std::to_string(h), r.hole_energy[h]);
  row("all", r.total);
  fmt::print("\nanomalies: {} (worst overlap {:.4g} of the bead radius)\n", r.anomalies.total(),
             r.anomalies.worst_overlap_ratio);
}

void add_dem_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<DemOptions>();
  auto* cmd = app.add_subcommand(
      "dem",
      "Run a damper file on its own [drive] (no gear): the selector's level for the drive, the "
      "mean wall load, the energy audit per hole, speed and anomalies");
  cmd->add_option("damper", o->file, "Damper file with a [drive] table (configs/dampers/*.toml)")
      ->required()
      ->check(existing_input());
  cmd->add_option("--duration", o->duration, "Simulated seconds (replaces drive.duration_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rpm", o->rpm, "Gear speed in rpm (replaces drive.speed_rpm)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--dim", o->dim, "2 or 3 (replaces damper.dimension)")
      ->check(CLI::IsMember({2, 3}));
  cmd->add_option("--threads", o->threads,
                  "Threads stepping the holes (default: all cores; results do not depend on it)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--set", o->set, "Override a key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  cmd->callback([o, &global] { run(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("42-dem", add_dem_command);
}  // namespace damprig::cli
