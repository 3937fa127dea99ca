#pragma once
// The real rig behind a calibration scene: gear-pair model (damprig::gear) + particle damper
// at one fidelity level (damprig::damper, run through damprig::scene) coupled as an ExternalLoad +
// the analysis profile (damprig::analysis) on the simulated accelerometer block. Internal to the
// library.
#include <string>

#include "damprig/calibration/calibrator.hpp"
#include "damprig/calibration/scene_simulator.hpp"

namespace damprig::calibration::detail {

SimulatorChoice make_rig_simulator(const ConfigDocument& scene, const SceneSimulatorOptions& o);
/// Sets a fitted parameter in a calibration scene's damper interactions (by writing the
/// scene's [calibration.parameters] table that the rig simulator applies).
void set_rig_parameter(toml::table& root, const std::string& name, double value);
/// Writes the calibration's gear scene as a scene `damprig simulate` runs directly: the
/// particles of the calibration's damper file in damper.kind = "particles", the identified
/// contact values as damper.friction_pw etc., the calibration's scene_set applied, paths
/// relative to `out`. Throws IoError when it cannot be written.
void write_calibrated_gear_scene(const ConfigDocument& scene, const CalibrationResult& result,
                                 const std::filesystem::path& out, const std::string& provenance);

}  // namespace damprig::calibration::detail
