#pragma once
// The compiled gear-pair model: compile(SceneSpec) validates the scene, converts it to SI,
// derives every coefficient (inertias, effective mass, mesh-stiffness table, damping,
// linearised modes, time step, anti-alias filter, static equilibrium) and returns a Model
// that is const forever. Everything that changes during a run lives in State (state.hpp).
//
// clang-format off
// Degrees of freedom (lab frame: origin at the pinion axis, X horizontal from pinion to gear
// centre, Y up):
//   q = [theta1, theta2, X1, Y1, X2, Y2, Xh1, Yh1, Xh2, Yh2, Xj1, Yj1, Xj2, Yj2, Xb, Yb, phib]
// theta2 is positive in the driven sense, so rb1 theta1 = rb2 theta2 under rigid kinematics.
// A scene activates only the DOFs its structure has: the per-bearing housings (h) or one
// gearbox body (b: translation of its centre of mass and rocking about the axial axis); the
// journals (j) exist where a ball bearing acts in series with an elastic shaft.
// Mesh deflection along the line of action n = (sin a_w, +-cos a_w):
//   delta = rb1 theta1 - rb2 theta2 + n.(u1 - u2) - e(p, theta)
//   f(delta) = delta - b (delta > b),   0 (|delta| <= b),   delta + b (delta < -b);   2b = backlash
//   W = k(p) f(delta) + c_m d(delta)/dt in contact, 0 when the teeth are separated.
//   J1 theta1'' = T_drive - rb1 W          J2 theta2'' = rb2 W - T_load
//   m1 u1'' = -W n - F_b1 - m1 g           m2 u2'' = +W n - F_b2 - m2 g
// Each shaft's support carries F_bi from the gear centre (or its journal) to its seat:
//   linear: F = k_i (u_i - u_seat) + c_i (u_i' - u_seat'), k_i the bearings in series with
//           the shaft's bending;
//   ball:   F = K sum_j <(u_i - u_seat).n_j - c>^1.5 n_j + c_i (u_i' - u_seat'), n_j the
//           direction of ball j at cage angle psi = kappa theta_shaft + 2 pi j / Z;
//           with a journal, k_shaft (u_centre - u_journal) loads the journal instead.
// Seats: housings:  mh uh_i'' = F_bi - k_mount uh_i - c_mount uh_i' - mh g
//        gearbox:   u_seat,i = (Xb - phib (y_i - y_c), Yb + phib (x_i - x_c)); the box takes
//                   every F_bi at its seat, and its isolators act at its centre of mass.
// clang-format on
// This is the classical (Newtonian) form: the energy balance carries the parametric work
// of the time-varying stiffness (Oh, Grosh & Barber 2005) and of the rolling balls as
// "excitation work".
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "damprig/common/signal_block.hpp"
#include "damprig/gear/anti_alias_filter.hpp"
#include "damprig/gear/gear_geometry.hpp"
#include "damprig/gear/mesh_stiffness.hpp"
#include "damprig/gear/scene_spec.hpp"

namespace damprig::gear {

/// Indices into the position / velocity vectors.
enum Dof : int {
  kTheta1 = 0,
  kTheta2,
  kX1,
  kY1,
  kX2,
  kY2,
  kXh1,
  kYh1,
  kXh2,
  kYh2,
  kXj1,
  kYj1,
  kXj2,
  kYj2,
  kXb,
  kYb,
  kPhib,
  kNumDof
};
/// The DOFs gravity acts along (-Y), whatever the structure activates.
inline constexpr std::array<int, 7> kVerticalDofs = {kY1, kY2, kYh1, kYh2, kYj1, kYj2, kYb};

/// Energy integrals carried with the state: motor input work, work taken by the load,
/// mesh excitation (parametric + transmission-error) work, viscous dissipation, work of
/// external loads on the gear bodies.
enum EnergyIndex : int {
  kWorkIn = 0,
  kWorkOut,
  kWorkExcitation,
  kDissipated,
  kWorkExternal,
  kNumEnergy
};
inline constexpr int kStateSize = 2 * kNumDof + kNumEnergy;

enum class Integrator { kRk4, kVerlet, kDp45 };
enum class DriveKind { kSpeed, kTorque };
enum class PhaseSource { kPinionAngle, kNominal };

/// Piecewise-linear input-speed profile, held constant after the last breakpoint.
/// omega(t) in rad/s; angle(t) = integral of omega from 0, in closed form.
class SpeedProfile {
 public:
  SpeedProfile() = default;
  /// Precondition: times strictly increasing from 0, same length as omegas (>= 1).
  SpeedProfile(std::vector<double> times_s, std::vector<double> omegas_rad_per_s);
  double omega(double t) const noexcept;
  double alpha(double t) const noexcept;  ///< d omega / dt, rad/s^2
  double angle(double t) const noexcept;
  double max_omega() const noexcept;

 private:
  int segment(double t) const noexcept;
  std::vector<double> t_, w_, phi_;
};

/// Mass added rigidly to one gear body by the equivalent-mass damper.
struct AddedMass {
  double mass_kg = 0;
  double inertia_kg_m2 = 0;  ///< about the gear axis: n m_b (r_c^2 + R_h^2 / 2)
};

enum class Structure { kHousings, kGearbox };

/// One shaft's support between its gear (or journal) and its seat, compiled.
struct ShaftSupport {
  bool ball = false;     ///< Hertzian ball law, else linear
  bool journal = false;  ///< ball law in series with an elastic shaft: a journal node carries it
  double k_linear = 0;   ///< linear: bearings in series with the shaft, N/m
  double damping = 0;    ///< viscous, on the relative velocity across the bearing, N s/m
  double k_shaft = 0;    ///< shaft bending at the gear (journal only), N/m
  double hertz_k = 0;    ///< ball: equivalent K at the gear plane, N/m^1.5
  double clearance = 0;  ///< ball: radial clearance c, m
  int balls = 0;
  double ball_step_cos = 1, ball_step_sin = 0;  ///< of 2 pi / Z
  double cage_ratio = 0;           ///< cage angle / shaft angle (outer ring fixed)
  double seat_x = 0, seat_y = 0;   ///< seat position in the lab frame, m
  double journal_mass_kg = 0;      ///< the shaft's share at its bearings
  double shaft_compliance = 0;     ///< a^2 b^2 / (3 E I L), m/N (0 = rigid shaft)
  double bearing_compliance = 0;   ///< linear: 1 / bearing_stiffness, m/N
};

/// Force of a ball bearing for relative displacement (dx, dy) at cage angle psi; fills the
/// tangent stiffness (kxx, kxy, kyy) and the explicit rate dV/dpsi if asked. Returns the
/// number of loaded balls.
int ball_bearing_force(const ShaftSupport& b, double dx, double dy, double psi, double& fx,
                       double& fy, double* tangent = nullptr, double* dv_dpsi = nullptr,
                       double* energy = nullptr) noexcept;

/// Linearised modes at the mean mesh stiffness (contact closed).
struct ModalSummary {
  std::vector<double> frequencies_hz;  ///< undamped, ascending, rigid-body modes excluded
  double max_frequency_hz = 0;         ///< at the maximum of k(p), for the step choice
};

/// A compiled scene. Immutable; one Model can drive many independent States.
struct Model {
  SceneSpec spec;  ///< the scene it was compiled from (for provenance)
  GearPairGeometry geometry;
  MeshStiffness stiffness;

  // Bodies.
  std::array<double, kNumDof> mass{};      ///< diagonal mass matrix, kg or kg m^2
  std::array<double, kNumDof> inv_mass{};  ///< 0 for locked DOFs
  std::array<bool, kNumDof> active{};
  AddedMass added_pinion, added_gear;
  double rb1 = 0, rb2 = 0;    ///< base radii, m
  double nx = 0, ny = 0;      ///< line-of-action direction (force on the gear)
  double z1 = 0;              ///< pinion teeth (as double, for the phase)
  double effective_mass = 0;  ///< m_e = J1 J2 / (J1 rb2^2 + J2 rb1^2), kg

  // Elements.
  double mesh_damping = 0;   ///< c_m = 2 zeta sqrt(k_mean m_e), N s/m
  double half_backlash = 0;  ///< b, m
  // Tooth friction (mesh.tooth_friction > 0): pair j touches at rho1 = path_start + (u + j) p_b
  // from the pinion's tangent point T1 and rho2 = T1T2 - rho1 from the gear's; the flank
  // direction t is normal to the line of action, pointing from the pinion's centre to T1.
  double tooth_mu = 0, tooth_slip_v0 = 0.01;
  double path_start = 0, path_end = 0, base_pitch = 0, action_line = 0;  ///< m
  double tx = 0, ty = 0;
  /// One pair's stiffness over rho1 in [path_start, path_end] (uniform samples), for its share
  /// of the load when several pairs touch; all ones for the stiffness models without geometry.
  std::vector<double> pair_share_table;
  /// The stiffness segments start and end where pairs enter and leave, so the pair count is
  /// constant inside a frozen segment (false for sinusoidal, constant, or a rectangular d set
  /// away from eps_alpha - 1).
  bool pairs_follow_segments = false;
  Structure structure = Structure::kHousings;
  std::array<ShaftSupport, 2> support{};  ///< pinion, gear
  double k_mount = 0, c_mount = 0;        ///< housings
  // Gearbox: centre of mass, isolators at it (x, y, rocking), seats in support[i].
  double box_cx = 0, box_cy = 0;
  double k_iso_x = 0, k_iso_y = 0, k_iso_phi = 0, c_iso_x = 0, c_iso_y = 0, c_iso_phi = 0;
  double gravity = 0;  ///< m/s^2 along -Y, 0 without gravity
  DriveKind drive = DriveKind::kSpeed;
  double k_coupling = 0, c_coupling = 0;
  PhaseSource phase_source = PhaseSource::kPinionAngle;
  SpeedProfile profile;    ///< input (pinion) speed
  double load_torque = 0;  ///< constant brake torque (if power == 0), N m
  double load_power = 0;   ///< W; load torque = P / omega_out(profile)

  // clang-format off
  // Transmission error:
  //   sum_h A_h sin(2 pi h p + phi_h) + e1 sin(theta1 + phi) + e2 sin(theta2 + phi).
  // clang-format on
  static constexpr int kMaxHarmonics = 16;
  std::array<double, kMaxHarmonics> te_amp{}, te_phase{};
  std::array<double, kMaxHarmonics> te_cos{}, te_sin{};  ///< cos, sin of te_phase
  int te_count = 0;
  double ecc1 = 0, ecc2 = 0, ecc_phase = 0;

  // Numerics.
  Integrator integrator = Integrator::kRk4;
  ModalSummary modes;
  double mesh_frequency_max_hz = 0;  ///< z1 * max input rpm / 60
  double output_rate_hz = 5120;
  int grid_decimation = 1;       ///< output grid rate = output_rate * grid_decimation
  double grid_rate_hz = 5120;    ///< rate of the anti-alias filter input
  int substeps = 1;              ///< fixed-step integrators: steps per grid interval ...
  int grid_per_step = 1;         ///< ... or grid intervals per step (one of them is 1)
  double dt = 0;                 ///< fixed step, s
  double stability_product = 0;  ///< omega_max * dt
  double rtol = 1e-8, atol = 1e-12;
  double max_energy_residual = 0.02, max_deflection = 0.01;

  // Output.
  AntiAliasDesign anti_alias;
  std::int64_t settle_samples = 0;  ///< output samples simulated before recording
  std::int64_t record_samples = 0;
  bool output_housing_is_gear = true;   ///< sensor on the output (gear) bearing housing
  double sensor_x = 0, sensor_y = 0;    ///< gearbox: the sensor's point in the lab frame, m
  std::vector<ChannelInfo> channels;    ///< acc_x, acc_y, acc_z
  std::array<int, 3> channel_source{};  ///< per channel: 0 horizontal, 1 vertical, 2 axial
  double noise_rms = 0;
  std::uint64_t noise_seed = 1;

  /// Linearisation about the static equilibrium at the mean mesh stiffness, contact closed
  /// (the modes' and the linearised FRF's): stiffness with each ball bearing's tangent, and
  /// the viscous damping of mesh, bearings, mounts or isolators and coupling. Row-major
  /// kNumDof x kNumDof; rows of locked DOFs are ignored.
  std::vector<double> linear_stiffness, linear_damping;

  // Initial condition (static equilibrium at t = 0) and checks.
  std::array<double, kNumDof> q0{}, v0{};
  double k_iso_mean = 0;         ///< ISO 6336 c_gamma_alpha * b, N/m (check only)
  double static_deflection = 0;  ///< F_m / k_mean at t = 0, m
  int static_iterations = 0;     ///< Newton iterations of the static equilibrium

  /// Load torque on the output shaft at time t (N m).
  double load_torque_at(double t) const noexcept;
  /// Mean mesh frequency at time t from the input profile, Hz.
  double mesh_frequency_hz(double t) const noexcept;
};

/// Validates and compiles a scene. Throws ConfigError naming the key path and allowed
/// range for every invalid field or inconsistent combination, including a time step beyond
/// the explicit stability limit (omega_max dt > 2.785 for RK4, > 2 for Verlet) unless
/// numerics.allow_unstable_step is set.
Model compile(const SceneSpec& spec);

}  // namespace damprig::gear
