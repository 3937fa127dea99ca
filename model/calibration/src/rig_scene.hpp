#pragma once
// The real rig behind a calibration scene: gear-pair model (damprig::model) + particle damper
// at one fidelity level (damprig::model_dem) coupled as an ExternalLoad + the analysis profile
// (damprig::analysis) on the simulated accelerometer block. Internal to the library.
#include <string>

#include "damprig/calibration/scene_simulator.hpp"

namespace damprig::calibration::detail {

SceneSimulator make_rig_simulator(const ConfigDocument& scene, const SceneSimulatorOptions& o);
/// Sets a fitted parameter in a calibration scene's damper interactions (by writing the
/// scene's [calibration.parameters] table that the rig simulator applies).
void set_rig_parameter(toml::table& root, const std::string& name, double value);

}  // namespace damprig::calibration::detail
