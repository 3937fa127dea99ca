#pragma once
// SceneSpec: the editable description of one simulated test rig, one-to-one with a
// configs/scenes/*.toml file. Plain aggregates with defaults and no invariants: compile()
// (model.hpp) validates every field, converts to SI and derives the coefficients.
// Config keys carry their unit (`module_mm`, `face_width_mm`, `rpm`); fields here are SI
// except where the name says otherwise.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "damprig/common/config.hpp"

namespace damprig::gear {

/// The rolling-element law of a shaft's bearings. `linear`: one isotropic spring at the gear
/// plane (bearing_stiffness_n_per_m). `ball`: Hertzian point contacts summed over the balls
/// that are loaded, F = K sum_j <d.n_j - c>^1.5 n_j, with the balls carried round by the cage
/// (varying compliance) and contact lost inside the radial clearance c.
struct BearingLawSpec {
  std::string law = "linear";  ///< linear | ball
  int balls = 9;
  double ball_diameter_m = 0.0;            ///< ball: for the cage speed
  double pitch_diameter_m = 0.0;           ///< ball: for the cage speed
  double contact_stiffness_n_per_m1p5 = 0.0;  ///< ball: K of one ball, both races in series
  double radial_clearance_m = 0.0;         ///< ball: c, between the balls and the races
};

/// One gear body: tooth count, face, profile shift, bore and its bearing support.
struct GearSpec {
  int teeth = 31;
  double face_width_m = 0.030;
  double profile_shift = 0.0;              ///< x, in modules (dimensionless)
  double bore_radius_m = 0.0125;           ///< hub/shaft radius, for inertia and fillet foundation
  double mass_kg = 0.0;                    ///< 0 = solid disc to the pitch circle minus bore/holes
  double inertia_kg_m2 = 0.0;              ///< polar inertia; 0 = from the same disc
  double bearing_stiffness_n_per_m = 3e8;  ///< radial, isotropic (x and y)
  double bearing_damping_n_s_per_m = 3e3;  ///< radial viscous damping
  BearingLawSpec bearing;
  /// The shaft between its two bearings. A diameter of 0 leaves the shaft rigid. Otherwise its
  /// bending at the gear, a^2 b^2 / (3 E I L) for a load at a from one bearing and b = L - a
  /// from the other, acts in series with the bearings.
  double shaft_diameter_m = 0.0;
  double bearing_span_m = 0.0;  ///< L, between the two bearings' mid-planes
  double gear_offset_m = 0.0;   ///< a, first bearing to the gear's mid-plane; 0 = L / 2
};

/// Tooth geometry shared by the pair, and the mesh stiffness / damping / backlash choices.
struct MeshSpec {
  double module_m = 0.005;
  double pressure_angle_rad = 0.3490658503988659;  ///< 20 deg
  double addendum_coefficient = 1.0;               ///< h_a / m
  double dedendum_coefficient = 1.25;              ///< h_f / m (ISO basic rack)
  /// potential_energy | iso_rectangular | rectangular | sinusoidal | constant
  std::string stiffness_model = "potential_energy";
  double single_pair_stiffness_n_per_m = 0.0;  ///< rectangular: k_s
  double double_pair_stiffness_n_per_m = 0.0;  ///< rectangular: k_d
  double double_pair_fraction = 0.0;           ///< rectangular: d; 0 = eps_alpha - 1
  double mean_stiffness_n_per_m = 0.0;         ///< sinusoidal / constant: k_m
  double stiffness_variation = 0.0;            ///< sinusoidal: eps in k_m (1 + eps cos)
  double damping_ratio = 0.05;                 ///< zeta_m of the mesh mode (k_mean, m_e)
  double backlash_m = 0.0;                     ///< total circumferential backlash 2b on the LOA
  std::string phase = "pinion_angle";          ///< pinion_angle | nominal
  int table_points = 64;                       ///< samples per contact zone (potential_energy)
  /// Coulomb friction along the flanks, mu of f = mu W_j per tooth pair j; 0 leaves it out.
  /// Its direction follows the sliding velocity, which changes sign at the pitch point.
  double tooth_friction = 0.0;
  /// Sliding speed over which the friction's sign is smoothed (tanh(v_s / v0)), m/s. Below
  /// it the flanks are treated as in micro-slip: the integrator never sees a jump.
  double tooth_friction_slip_m_per_s = 0.01;
};

/// The driven gear's defaults: 37 teeth, 30 mm face.
inline GearSpec gear_defaults() {
  GearSpec g;
  g.teeth = 37;
  g.face_width_m = 0.030;
  return g;
}

/// Elastic properties shared by both gears.
struct MaterialSpec {
  double youngs_modulus_pa = 206e9;
  double poisson_ratio = 0.3;
  double density_kg_per_m3 = 7850.0;
};

/// Bearing housings of both shafts: each a lumped mass on an elastic mount.
struct HousingSpec {
  double mass_kg = 5.0;
  double mount_stiffness_n_per_m = 5e7;
  double mount_damping_n_s_per_m = 2e3;
};

/// One gearbox body carrying both bearing seats, on isolators. Lab frame: origin at the
/// pinion axis, X towards the gear axis, Y up. The pinion seat is at (0, 0), the gear seat at
/// (a_w, 0). The isolators act at the centre of mass in x, y and rocking about the axial axis.
struct GearboxSpec {
  bool enabled = false;  ///< a [gearbox] table replaces the per-bearing housings
  bool rocking = true;   ///< false: the box translates only (its rocking DOF is locked)
  double mass_kg = 30.0;
  double inertia_kg_m2 = 0.0;  ///< about the axial axis through the centre of mass
  double centre_x_m = 0.0;     ///< centre of mass
  double centre_y_m = 0.0;
  double isolator_stiffness_x_n_per_m = 5e6;
  double isolator_stiffness_y_n_per_m = 5e6;
  double isolator_stiffness_rocking_n_m_per_rad = 1e5;
  double isolator_damping_x_n_s_per_m = 1e3;
  double isolator_damping_y_n_s_per_m = 1e3;
  double isolator_damping_rocking_n_m_s_per_rad = 20.0;
  /// Named points of the body (a sensor's place), besides input_seat and output_seat.
  std::vector<std::pair<std::string, std::array<double, 2>>> points;
};

/// How the pinion is driven.
struct DriveSpec {
  std::string kind = "speed";  ///< speed: motor angle prescribed through a coupling | torque
  /// Seen from the motor: counterclockwise puts the line of action (sin a_w, cos a_w), so the
  /// mesh force lifts the driven gear; clockwise mirrors it, (sin a_w, -cos a_w).
  std::string pinion_rotation = "counterclockwise";
  double coupling_stiffness_n_m_per_rad = 2e3;
  double coupling_damping_n_m_s_per_rad = 2.0;
};

/// Operating point: input speed profile and load.
struct OperatingSpec {
  std::vector<double> profile_time_s = {0.0};  ///< breakpoints of the piecewise-linear profile
  std::vector<double> profile_rpm = {800.0};   ///< input (pinion) speed at each breakpoint
  double load_torque_n_m = 0.0;                ///< brake torque on the output shaft
  double power_w = 0.0;                        ///< if > 0: load = P / omega_out(profile)
};

/// Manufacturing errors that excite the mesh, as displacement along the line of action.
struct ErrorSpec {
  std::vector<double> te_amplitudes_m;  ///< amplitude of mesh harmonic 1, 2, ...
  std::vector<double> te_phases_rad;    ///< phase of each harmonic (same length or empty)
  double pinion_eccentricity_m = 0.0;
  double gear_eccentricity_m = 0.0;
  double eccentricity_phase_rad = 0.0;
};

/// One set of equally spaced cavities bored axially through a gear body.
struct CavitySetSpec {
  std::string body = "gear";  ///< pinion | gear
  int count = 6;
  double pitch_radius_m = 0.05;  ///< radius of the circle the cavity centres lie on
  double first_angle_rad = 0.0;
  double hole_radius_m = 0.0075;
  double hole_depth_m = 0.030;
};

/// The particle damper in the cavities.
struct SceneDamperSpec {
  /// none | equivalent_mass (the beads locked rigidly in their holes) | bolted_mass (the
  /// seed's control group: the beads' mass as semi-annular pieces bolted to both faces, the
  /// holes empty) | particles (the beads of the DEM damper file `dem`, coupled at `level`)
  std::string kind = "none";
  double ring_inner_radius_m = 0.0;  ///< bolted_mass: 0 = the cavities' pitch minus hole radius
  double ring_outer_radius_m = 0.0;  ///< bolted_mass: 0 = pitch plus hole radius
  std::filesystem::path dem;   ///< particles: configs/dampers/*.toml, resolved
  std::string level = "auto";  ///< particles: a ladder level, or auto = the selector
  double tolerance = 0.05;     ///< particles: relative error the selector may accept
  /// particles: before t = 0 the beds settle at rest under gravity for bed_settle_s, then
  /// their bodies spin up linearly over run_up_s to the scene's start speed, the damper
  /// alone (the gear model starts at t = 0 at speed, as without). 0 and 0: the beds start
  /// as a lattice at speed.
  double bed_settle_s = 0.0;
  double run_up_s = 0.0;
  /// pinion | gear | both: the bodies whose holes hold the beads. The controls follow it, so
  /// an equivalent or bolted mass sits where the beads would (like for like): only the
  /// [[damper.cavities]] sets on these bodies are filled.
  std::string body = "gear";
  /// particles: contact coefficients replacing the DEM file's, by calibration name
  /// (restitution_pw, friction_pw: bead-wall; restitution_pp, friction_pp: bead-bead), so a
  /// calibrated value is one scene key (or one --set) away from a simulation.
  std::vector<std::pair<std::string, double>> contact_overrides;
  /// particles: the beads' mass (kg) and polar inertia about the gear axis (kg m^2) when
  /// locked in place, carried by `body` in the gear model itself. Set by the coupled scene
  /// from the bead layout, not read from a file: the coupling then passes only the load
  /// beyond the locked bed, so the rigid part has no co-simulation lag.
  double carried_mass_kg = 0.0;
  double carried_inertia_kg_m2 = 0.0;
  /// body = both: the pinion's locked bed (the fields above are the gear's).
  double carried_pinion_mass_kg = 0.0;
  double carried_pinion_inertia_kg_m2 = 0.0;
  /// particles: true once the coupled scene (SceneModel) has set carried_* from the bed.
  /// gear::compile refuses a particle scene without it: compiled alone, the gear would run
  /// without its beads and print the numbers of an empty gear.
  bool bed_compiled = false;
  std::string material = "steel";
  double bead_density_kg_per_m3 = 7850.0;
  double bead_diameter_m = 0.003;
  double fill_ratio = 0.0;  ///< bead volume / cavity volume
  std::vector<CavitySetSpec> cavities;
  /// True when cavity sets on `b` ("pinion" or "gear") hold the beads or their control.
  bool fills(const std::string& b) const noexcept { return body == "both" || body == b; }
};

/// The accelerometer on a bearing housing and the acquisition chain in front of it.
struct SensorSpec {
  std::string housing = "output";  ///< output | input (the seat, with a gearbox)
  std::string point;               ///< gearbox: a named point; empty = the seat of `housing`
  char horizontal_axis = 'x';      ///< sensor axis along the housing horizontal
  char vertical_axis = 'y';
  char axial_axis = 'z';
  double sensitivity_mv_per_g = 100.0;
  double noise_rms_m_per_s2 = 0.0;  ///< white noise added per channel at the output rate
  std::uint64_t noise_seed = 1;
  double sample_rate_hz = 5120.0;
  int anti_alias_order = 8;  ///< Butterworth order (even)
  double anti_alias_cutoff_hz = 2200.0;
  std::string sensor_id = "sim-acc-0";
};

/// Integrator choice, step selection and the divergence policy.
struct NumericsSpec {
  std::string integrator = "rk4";  ///< rk4 | verlet | dp45
  double steps_per_mesh_period = 50.0;
  double steps_per_shortest_period = 20.0;  ///< of the highest linearised mode
  double relative_tolerance = 1e-8;         ///< dp45
  double absolute_tolerance = 1e-12;        ///< dp45, on positions in m / rad
  bool allow_unstable_step = false;         ///< run even past the explicit stability limit
  /// Stop when |residual| exceeds this fraction of (dissipated + |excitation| + |external|).
  double max_energy_residual = 0.25;
  double max_deflection_m = 0.01;  ///< stop when |mesh deflection| exceeds this
};

/// Length of the run.
struct RunSpec {
  double duration_s = 1.0;  ///< recorded duration
  double settle_s = 0.2;    ///< simulated before recording starts (transient discarded)
  int trial = 1;
};

/// A scene value not known well enough, for `damprig identify` to fit from baseline
/// recordings: one parameter that sets every key of `keys` (TOML key paths of the scene, an
/// array element as `key[i]`), with a uniform prior [lo, hi]. mode "value": each key takes the
/// parameter's value (in the key's own unit); mode "scale": each key's scene value is
/// multiplied by it.
struct UnknownSpec {
  std::string name;
  std::vector<std::string> keys;
  std::string mode = "value";  ///< value | scale
  double lo = 0.0, hi = 1.0;
  std::string note;  ///< why it is unknown, or where a prior comes from
};

/// The whole scene.
struct SceneSpec {
  std::string name = "scene";
  std::string description;
  bool lateral = true;  ///< false: torsional DOFs only (bearings rigid, no housing)
  bool gravity = false;  ///< gravity (9.80665 m/s^2, -Y) on gears, shafts and housings or gearbox
  GearSpec pinion;
  GearSpec gear = gear_defaults();
  MeshSpec mesh;
  MaterialSpec material;
  HousingSpec housing;
  GearboxSpec gearbox;
  DriveSpec drive;
  OperatingSpec operating;
  ErrorSpec errors;
  SceneDamperSpec damper;
  SensorSpec sensor;
  NumericsSpec numerics;
  RunSpec run;
  std::vector<UnknownSpec> unknowns;  ///< [[identify.unknowns]]
};

/// Reads a scene from a parsed document with the strict ConfigReader: every key is read,
/// unknown keys are rejected, units are converted to SI. Throws ConfigError naming the key.
SceneSpec load_scene(const ConfigDocument& doc);
/// Parses and loads a scene file. Throws IoError or ConfigError.
SceneSpec load_scene_file(const std::filesystem::path& path);

/// Command-line changes to a scene document, applied before it is read.
struct SceneOverrides {
  std::vector<std::string> set;       ///< `key.path=value` (damprig::apply_override)
  std::optional<double> rpm;          ///< constant input speed: replaces any profile
  std::optional<double> duration_s;   ///< run.duration_s
  std::optional<std::uint64_t> seed;  ///< sensor.noise_seed
};
/// Applies the overrides to the document (so the document's text records them). Throws
/// ConfigError for a malformed assignment or a negative rpm / duration.
void apply_scene_overrides(ConfigDocument& doc, const SceneOverrides& overrides);
/// The document as TOML text (for RecordingMeta::config_toml).
std::string to_toml_text(const ConfigDocument& doc);

}  // namespace damprig::gear
