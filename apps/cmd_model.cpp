// damprig model convergence: the speed-versus-error sweep of the gear model on a scene.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "damprig/common/config.hpp"
#include "damprig/model/convergence.hpp"

namespace damprig::cli {
namespace {

struct ConvergenceOptions {
  std::string scene;
  std::vector<std::string> set;
  double duration = -1;
  double rpm = -1;
};

std::string pct(double x) { return fmt::format("{:.3f}", 100.0 * x); }

void run(const ConvergenceOptions& o, const GlobalOptions& global) {
  ConfigDocument doc = load_config_file(o.scene);
  model::SceneOverrides ov;
  ov.set = o.set;
  if (o.rpm >= 0) ov.rpm = o.rpm;
  if (o.duration > 0) ov.duration_s = o.duration;
  model::apply_scene_overrides(doc, ov);
  const model::SceneSpec spec = model::load_scene(doc);
  const model::ConvergenceReport rep =
      model::run_convergence(spec, model::default_convergence_cases());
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
                       {"rms_m_s2", rep.reference_rms},
                       {"harmonics_m_s2", rep.reference_harmonics},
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
      std::string why = r.failure;
      const auto pos = why.find("stopped at");
      if (pos != std::string::npos) why = why.substr(pos);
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

void add_model_command(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand("model", "Gear-model numerics: convergence sweeps");
  cmd->require_subcommand(1);
  auto o = std::make_shared<ConvergenceOptions>();
  auto* conv = cmd->add_subcommand(
      "convergence",
      "Sweep integrators and steps against a fine reference: wall time per simulated second, "
      "housing-RMS and mesh-harmonic errors, energy residual");
  conv->add_option("scene", o->scene, "Scene file")->required()->check(CLI::ExistingFile);
  conv->add_option("--duration", o->duration, "Recorded duration in s")->check(CLI::PositiveNumber);
  conv->add_option("--rpm", o->rpm, "Constant input speed in rpm")->check(CLI::NonNegativeNumber);
  conv->add_option("--set", o->set, "Override a scene key: key.path=value (repeatable)");
  conv->callback([o, &global] { run(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("41-model", add_model_command);
}  // namespace damprig::cli
