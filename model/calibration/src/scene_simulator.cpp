#include "damprig/calibration/scene_simulator.hpp"

#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "damprig/calibration/synthetic_simulator.hpp"
#include "damprig/common/errors.hpp"

#include "rig_simulator.hpp"

namespace damprig::calibration {

SimulatorChoice make_scene_simulator(const ConfigDocument& scene, const SceneSimulatorOptions& o) {
  if (scene.root.contains("synthetic")) {
    auto root = ConfigReader::root(scene, "scene");
    auto spec = read_synthetic_spec(root.table("synthetic"));
    if (!o.rpm_override.empty()) {
      spec.conditions.clear();
      for (double r : o.rpm_override) spec.conditions.push_back({fmt::format("rpm{:g}", r), r, false});
    }
    (void)root.string_or("name", "synthetic");
    (void)root.string_or("description", "");
    root.finish();
    // Two levels of the analytic rig: the full one, and a cheap one without the restitution
    // effect (a stand-in for the pendulum level, for two-level tests).
    const std::string level = o.level.value_or("synthetic");
    if (level != "synthetic" && level != "synthetic_friction_only") {
      throw ConfigError(
          fmt::format("{}: --level {}: a synthetic scene runs at level 'synthetic' or "
                      "'synthetic_friction_only'",
                      scene.source, level));
    }
    if (!o.set.empty()) {
      throw ConfigError(fmt::format("{}: --low-set has no effect on a synthetic scene (its levels "
                                    "are 'synthetic' and 'synthetic_friction_only')",
                                    scene.source));
    }
    SimulatorChoice s;
    s.level = level;
    s.reasons = {"the scene has a [synthetic] table: analytic rig with known structure"};
    if (level == "synthetic_friction_only") {
      if (spec.restitution_effect > 0 && !o.allow_unseen) {
        for (const auto& n : o.fitted) {
          if (n.starts_with("restitution")) {
            throw ConfigError(fmt::format(
                "--level synthetic_friction_only cannot see {}: the level has no restitution "
                "effect; fit it at level synthetic, or with two levels (--low-level "
                "synthetic_friction_only)",
                n));
          }
        }
      }
      spec.restitution_effect = 0.0;
      spec.level = level;
      s.reasons.push_back("level synthetic_friction_only: restitution_effect = 0");
    }
    s.simulator = std::make_unique<SyntheticSimulator>(std::move(spec));
    return s;
  }
  return detail::make_rig_simulator(scene, o);
}

void write_calibrated_scene(const ConfigDocument& scene, const CalibrationResult& result,
                            const std::filesystem::path& out, const std::string& provenance) {
  if (scene.root.contains("calibration")) {
    detail::write_calibrated_gear_scene(scene, result, out, provenance);
    return;
  }
  toml::table root = scene.root;
  std::ostringstream head;
  head << "# Calibrated scene written by `damprig calibrate`.\n# " << provenance << "\n";
  const bool synthetic = root.contains("synthetic");
  for (const auto& p : result.parameters) {
    head << fmt::format("# {} = {:.4g} [{:.4g}, {:.4g}]: {}\n", p.name, p.estimate, p.ci_low,
                        p.ci_high, p.verdict);
    if (!p.identifiable) continue;
    if (synthetic) {
      root["synthetic"].as_table()->insert_or_assign(p.name, p.estimate);
    } else {
      detail::set_rig_parameter(root, p.name, p.estimate);
    }
  }
  for (const auto& p : result.parameters) {
    if (!p.identifiable)
      head << "# " << p.name << " is not identified: the scene's value is kept.\n";
  }
  std::ofstream f(out);
  f << head.str() << "\n" << toml::toml_formatter(root) << "\n";
  if (!f) throw IoError(fmt::format("{}: cannot write the calibrated scene", out.string()));
}

}  // namespace damprig::calibration
