#pragma once
// Speed-versus-error sweep of the gear model (model.md section 7): the same scene run with
// each integrator and step against a fine reference run, reporting wall time per simulated
// second and the errors that matter downstream: housing RMS, each mesh-harmonic amplitude
// and the energy-balance residual.
#include <string>
#include <vector>

#include "damprig/common/signal_block.hpp"
#include "damprig/gear/scene_spec.hpp"

namespace damprig::gear {

struct Model;

/// What the sweeps compare: the housing's radial RMS sqrt(rms_h^2 + rms_v^2) (m/s^2) and the
/// radial amplitude of every mesh harmonic below the anti-alias cutoff (m/s^2), of a recording
/// of model `m`.
struct HousingMeasures {
  double radial_rms = 0;
  std::vector<double> harmonics;
};
HousingMeasures housing_measures(const Model& m, const SignalBlock& accel);

/// The scene at one operating point with nothing random: sensor noise off and the speed held
/// at the profile's first value. The sweeps compare runs of it sample for sample.
SceneSpec steady_operating_point(SceneSpec spec);

/// One numerical configuration of the sweep.
struct ConvergenceCase {
  std::string label;       ///< e.g. "rk4 T_mesh/50"
  std::string integrator;  ///< rk4 | verlet | dp45
  double steps_per_mesh_period = 1;
  double steps_per_shortest_period = 1;
  double relative_tolerance = 1e-8;  ///< dp45
};

/// The sweep of the protocol: RK4 at T_mesh/25, /50, /100 and at T_min/10, /20, /40;
/// Verlet at T_min/20, /40, /80; DP45 at rtol 1e-5, 1e-7, 1e-9.
std::vector<ConvergenceCase> default_convergence_cases();

/// Result of one case.
struct ConvergenceRow {
  ConvergenceCase config;
  bool ok = false;
  std::string failure;                  ///< the SimulationError message when !ok
  double dt_s = 0;                      ///< fixed step, or mean accepted step (dp45)
  double steps_per_mesh_period = 0;     ///< actual T_mesh / dt
  double stability_product = 0;         ///< omega_max dt
  double wall_per_simulated_s = 0;      ///< wall-clock s per simulated s (settle included)
  double cpu_per_simulated_s = 0;       ///< thread CPU s per simulated s
  double rms_error = 0;                 ///< relative error of the radial housing RMS
  std::vector<double> harmonic_errors;  ///< relative error of each mesh-harmonic amplitude
  double energy_residual = 0;           ///< |residual| / dissipated
};

/// The whole sweep.
struct ConvergenceReport {
  std::string scene;
  double mesh_frequency_hz = 0;
  double duration_s = 0;
  ConvergenceCase reference;
  double reference_rms = 0;                 ///< m/s^2, radial sqrt(rms_h^2 + rms_v^2)
  std::vector<double> reference_harmonics;  ///< m/s^2, radial amplitude per harmonic
  double reference_wall_per_simulated_s = 0;
  double reference_cpu_per_simulated_s = 0;
  std::string damper_level =
      "none";  ///< level of the scene's beads in every run ("none": no beads)
  std::vector<ConvergenceRow> rows;
};

/// `s` with the numerics of case `c` (integrator, step, tolerances; an unstable step allowed so
/// that the sweep can show it). The sweep itself runs whole scenes, beads included:
/// run_convergence in damper_convergence.hpp.
SceneSpec configure_numerics(SceneSpec s, const ConvergenceCase& c);

}  // namespace damprig::gear
