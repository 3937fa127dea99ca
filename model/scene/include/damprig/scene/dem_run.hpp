#pragma once
// A damper-only run (a damper file with its [drive]): what a designer asks of a bed before
// putting it in a gear scene. Which level the selector would pick for this drive, and what the
// DEM says: the wall load in the gear frame, the energy audit per hole, speed and anomalies.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_damper_spec.hpp"
#include "damprig/damper/dem_gear_body_motion.hpp"
#include "damprig/damper/dem_selector.hpp"
#include "damprig/damper/dem_simulation.hpp"
#include "damprig/damper/dem_state.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/gear/simulation.hpp"

namespace damprig::scene {

// Names of the libraries this one builds on, used unqualified below.
using damper::compile;
using damper::DamperLoad;
using damper::DamperModel;
using damper::DamperScene;
using damper::DamperSelection;
using damper::DamperSelectorInput;
using damper::dem_initialize;
using damper::dem_instant_load;
using damper::dem_policy_status;
using damper::dem_run;
using damper::dem_step;
using damper::DemAnomalyCounters;
using damper::DemDriveSpec;
using damper::DemEnergy;
using damper::DemState;
using damper::drive_motion;
using damper::select_damper_level;
using damper::total_energy;
using gear::compile;
using gear::thread_cpu_seconds;

struct DamperSceneResult {
  int dimension = 3;
  int beads = 0;
  double dt_s = 0;
  double steps_per_contact = 0;  ///< shortest contact / dt
  std::string shortest_pair;     ///< the pair that sets the step
  double longest_contact_s = 0;  ///< of the softest pair, at the design impact speed
  DamperSelection selection;     ///< the selector on the drive's peaks
  double simulated_s = 0;
  std::int64_t steps = 0;
  double cpu_s = 0, wall_s = 0;
  double particle_steps_per_cpu_s = 0;
  /// Mean load on the gear after the spin-up (the whole run without one), gear frame.
  double mean_force_x_n = 0, mean_force_y_n = 0, mean_torque_n_m = 0;
  double averaged_from_s = 0;          ///< start of that window (run time, s)
  /// The rest settle before the spin ([drive] rest_settle_s), its CPU cost, and the beds'
  /// mean load on the gear over its last fifth, inertial (N): their weight once at rest.
  double rest_settle_s = 0, settle_cpu_s = 0;
  std::array<double, 2> settled_load_n{};
  /// The audit of each hole from the spin start (after the rest settle), J; cpu_s is the
  /// run's from there too.
  std::vector<DemEnergy> hole_energy;
  DemEnergy total;                     ///< their sum, J
  DemAnomalyCounters anomalies;
  Status status;  ///< ok, or why the damper's anomaly policy stopped the run
};

/// Runs `scene` with the DEM of the damper's dimension for its drive's duration. The selector's
/// input is the drive: speed_rpm, the peak angular and translational accelerations and the
/// in-plane gravity (mesh period unknown: the impulsive-contact rule is skipped). Throws
/// ConfigError for an invalid damper, SimulationError when the anomaly policy stops the run.
DamperSceneResult run_damper_scene(const DamperScene& scene);

}  // namespace damprig::scene
