#pragma once
// From a scene file to the Simulator a calibration runs, and from a result back to a scene
// file with the fitted values written in. A scene with a [synthetic] table runs the analytic
// rig (synthetic_simulator.hpp); any other scene runs its compiled scene (damprig::scene: the
// gear model with the particle damper at the level the fidelity selector picks) through the
// analysis (the RigSimulator of src/rig_simulator.hpp, internal to the library).
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "damprig/calibration/calibrator.hpp"
#include "damprig/calibration/simulator.hpp"
#include "damprig/common/config.hpp"

namespace damprig::calibration {

/// What the scene simulator needs beyond the scene.
struct SceneSimulatorOptions {
  std::vector<std::string> fitted;   ///< names of the fitted parameters
  std::optional<std::string> level;  ///< --level: overrides the selector
  std::filesystem::path scene_path;  ///< for relative paths inside the scene
  /// The cheap level of a two-level fit may be blind to a fitted parameter (the pendulum to
  /// restitution); a single-level fit at such a level is refused.
  bool allow_unseen = false;
  /// Speeds to simulate instead of the scene's `rpm` list (candidates of a proposal).
  std::vector<double> rpm_override;
  /// Overrides of this level only: `key=value` of the gear scene (after the calibration's
  /// scene_set), or `dem:key=value` of the damper file (e.g. a coarser DEM time step for the
  /// cheap level of a two-level fit).
  std::vector<std::string> set;
};

/// A simulator and the level it runs at, with the reasons for that level.
struct SimulatorChoice {
  std::unique_ptr<Simulator> simulator;
  std::string level;
  std::vector<std::string> reasons;
  /// The cheap level the scene names for two-level fits ([calibration] cheap_level, with its
  /// cheap_set overrides); empty when it names none. `damprig calibrate` uses it under a DEM
  /// level unless --low-level says otherwise.
  std::string cheap_level;
  std::vector<std::string> cheap_set;
};

/// Builds the simulator for `scene`. Throws ConfigError for an invalid scene or a level the
/// scene cannot run at.
SimulatorChoice make_scene_simulator(const ConfigDocument& scene, const SceneSimulatorOptions& o);

/// Writes `scene` with every identified parameter of `result` set to its estimate (the others
/// keep the scene's value), preceded by a comment block naming the source and the verdicts.
/// The file is read by `damprig calibrate` like the original (rig scenes keep the values in
/// [calibration.parameters]). Throws IoError.
void write_calibrated_scene(const ConfigDocument& scene, const CalibrationResult& result,
                            const std::filesystem::path& out, const std::string& provenance);

}  // namespace damprig::calibration
