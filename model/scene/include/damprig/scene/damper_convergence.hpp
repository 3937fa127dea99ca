#pragma once
// Speed against error of the particle damper inside a coupled scene (model.md section 7,
// docs/speed-vs-error.md): each numerical knob of the DEM (steps per contact, modulus
// softening, contact law, 2D against 3D) and each level of the ladder is run on the same scene
// and compared with a reference run (3D DEM, real modulus, a fine step). The error of a knob
// depends on the observable, so each row reports the housing's radial RMS, every mesh-harmonic
// amplitude and the damper's dissipated power separately.
//
// The selector check runs the same comparison for the level the selector picks, over a set of
// operating points and beds (speed, fill, bead material), against the 3D reference.
#include <optional>
#include <string>
#include <vector>

#include "damprig/gear/convergence.hpp"

#include "damprig/damper/dem_contact_law.hpp"
#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_damper_spec.hpp"
#include "damprig/damper/dem_particle_damper.hpp"
#include "damprig/damper/dem_state.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/gear/scene_spec.hpp"
#include "damprig/gear/simulation.hpp"

namespace damprig::scene {

// Names of the libraries this one builds on, used unqualified below.
using damper::compile;
using damper::ContactEnd;
using damper::damper_level_name;
using damper::DamperLevel;
using damper::DamperSpec;
using damper::DemEnergy;
using damper::DemMaterialSpec;
using damper::HertzMindlinParams;
using damper::LinearSpringDashpotParams;
using gear::compile;
using gear::configure_numerics;
using gear::ConvergenceCase;
using gear::ConvergenceReport;
using gear::ConvergenceRow;
using gear::housing_measures;
using gear::HousingMeasures;
using gear::Model;
using gear::SceneSpec;
using gear::SimulationDiagnostics;
using gear::SimulationResult;
using gear::steady_operating_point;

/// One configuration of the damper in the sweep.
struct DamperConvergenceCase {
  std::string label;
  DamperLevel level = DamperLevel::kDem3d;
  double steps_per_contact = 30.0;  ///< design steps per shortest contact (DEM levels), >= 10
  double stiffness_scale = 1.0;     ///< E_soft / E for every material, in (0, 1]
  /// Linear spring-dashpot with the contact time of the Hertz law's shortest contact at the
  /// design speed (so the step is the same), instead of Hertz-Mindlin.
  bool linear_law = false;
};

/// The reference: 3D DEM, real modulus, Hertz-Mindlin, 100 steps per contact.
DamperConvergenceCase damper_reference_case();

/// The sweep: 3D DEM at 10, 20, 50 steps per contact and at the file's own step; E x 0.1 and
/// E x 0.01 at the file's step; the linear law; 2D DEM; and the reduced levels none, locked bed,
/// slug, pendulum and effective mass. `file_steps_per_contact` is the damper file's setting.
std::vector<DamperConvergenceCase> default_damper_convergence_cases(double file_steps_per_contact);

/// What one coupled run gives.
struct DamperRunMeasures {
  bool ok = false;
  std::string failure;              ///< the run's status message when !ok
  double dt_s = 0;                  ///< DEM step (largest sub-step of the level), s
  double steps_per_contact = 0;     ///< shortest contact / dt (DEM levels), else 0
  double wall_per_simulated_s = 0;  ///< settle included
  double cpu_per_simulated_s = 0;   ///< thread CPU s per simulated s
  double radial_rms = 0;            ///< housing sqrt(rms_h^2 + rms_v^2), m/s^2
  std::vector<double> harmonics;    ///< radial amplitude per mesh harmonic, m/s^2
  double dissipated_power_w = 0;    ///< damper dissipation over the recorded window / window
  double collision_power_w = 0;     ///< of which normal damping
  double friction_power_w = 0;      ///< of which tangential (and rolling)
  /// |damper audit residual| / (bed kinetic energy + dissipation), whole run: the reduced
  /// levels dissipate little or nothing, so dissipation alone is no scale for them.
  double energy_residual_ratio = 0;
};

/// One row of the sweep: the case, its measures and their errors against the reference.
struct DamperConvergenceRow {
  DamperConvergenceCase config;
  DamperRunMeasures run;
  double rms_error = 0;                 ///< |rms - ref| / ref
  std::vector<double> harmonic_errors;  ///< per harmonic, |a - ref| / ref
  double power_error = 0;               ///< |P - P_ref| / P_ref (P_ref > 0)
};

struct DamperConvergenceReport {
  std::string scene;
  std::string damper_file;
  int beads = 0;
  double gear_rpm = 0;  ///< speed of the body the beads ride on
  double mesh_frequency_hz = 0;
  double duration_s = 0;  ///< recorded (settle not included)
  double settle_s = 0;
  DamperConvergenceCase reference;
  DamperRunMeasures reference_run;
  std::vector<DamperConvergenceRow> rows;
};

/// The gear model's speed-vs-error sweep (model.md section 7) of a whole scene: the reference
/// (DP45, rtol 1e-11) and every case on `spec` with sensor noise off and a constant speed (the
/// profile's first value), each run through SceneModel and SceneRun exactly as `damprig
/// simulate` runs it, so a particle scene keeps its beads (at the level the reference's
/// selector picked) in every row. Harmonics are the mesh orders below the anti-alias cutoff.
/// Throws ConfigError for an invalid scene and SimulationError if the reference itself
/// diverges; a diverging case is reported in its row.
ConvergenceReport run_convergence(SceneSpec spec, const std::vector<ConvergenceCase>& cases);

/// Runs the reference and every case on `spec` (damper.kind must be "particles") with sensor
/// noise off and a constant speed (the profile's first value). For softened cases the overlap
/// bound of the anomaly policy grows with the softening (overlaps scale as E^-2/5), so a row
/// stops only for a real anomaly. Throws ConfigError for a scene without particles and
/// SimulationError if the reference run stops; a case that stops is reported in its row.
DamperConvergenceReport run_damper_convergence(SceneSpec spec,
                                               const std::vector<DamperConvergenceCase>& cases);

/// One scene of the selector check: an operating point and a bed.
struct SelectorCheckScene {
  double rpm = 600;          ///< input speed, rpm
  std::string material;      ///< bead material of every hole (a material of the damper file)
  double fill_ratio = 0.36;  ///< of every hole, (0, 0.74]
};

struct SelectorCheckRow {
  SelectorCheckScene scene;
  int beads = 0;
  double slip_number = 0, lift_number = 0;
  double steps_per_contact = 0;  ///< of the reference run
  DamperLevel pick = DamperLevel::kNone;
  std::vector<std::string> reasons;
  /// Means over the packings (a run that stopped is reported instead); locked: the beads
  /// locked (the baseline).
  DamperRunMeasures picked, reference, locked;
  /// Radial RMS of each packing's run (sensor.noise_seed, +1, ...), m/s^2: a rattling gear
  /// pair scatters by several percent between packings, which a single one cannot show.
  std::vector<double> picked_rms_runs, reference_rms_runs, locked_rms_runs;
  double rms_error = 0;    ///< |picked - reference| / reference of the mean radial RMS
  double power_error = 0;  ///< of the dissipated power (reference > 0)
  double tolerance = 0;    ///< the scene's damper.tolerance
  /// Bead packings run.
  int packings() const noexcept { return static_cast<int>(reference_rms_runs.size()); }
  bool within() const noexcept { return reference.ok && picked.ok && rms_error <= tolerance; }
  /// CPU of the reference / CPU of the pick (1 when the pick is the reference's level).
  double speedup() const noexcept {
    return picked.cpu_per_simulated_s > 0
               ? reference.cpu_per_simulated_s / picked.cpu_per_simulated_s
               : 0.0;
  }
};

struct SelectorCheckReport {
  std::string scene;
  std::string damper_file;
  double duration_s = 0, settle_s = 0;
  double reference_steps_per_contact = 0;
  std::vector<SelectorCheckRow> rows;
};

/// For each scene: sets every hole's bead material and fill, lets the selector pick a level
/// (its locked-bed probe included), runs the pick, the beads locked and the 3D reference
/// (real modulus, Hertz-Mindlin, `reference_steps_per_contact`) for the scene's duration with
/// sensor noise off, and compares the housing's radial RMS. With `packings` > 1 each of the
/// three runs again from other bead packings (noise seeds sensor.noise_seed + 1, ...) and the
/// means are compared. Throws ConfigError for a scene without particles, an unknown material
/// or packings < 1; a run that stops is reported in its row.
SelectorCheckReport run_selector_check(SceneSpec spec,
                                       const std::vector<SelectorCheckScene>& scenes,
                                       double reference_steps_per_contact, int packings = 1);

}  // namespace damprig::scene
