#pragma once
// The compiled gear-pair model: compile(SceneSpec) validates the scene, converts it to SI,
// derives every coefficient (inertias, effective mass, mesh-stiffness table, damping,
// linearised modes, time step, anti-alias filter, static equilibrium) and returns a Model
// that is const forever. Everything that changes during a run lives in State (state.hpp).
//
// clang-format off
// Degrees of freedom (lab frame, X horizontal from pinion to gear centre, Y vertical):
//   q = [theta1, theta2, X1, Y1, X2, Y2, Xh1, Yh1, Xh2, Yh2]
// theta2 is positive in the driven sense, so rb1 theta1 = rb2 theta2 under rigid kinematics.
// Mesh deflection along the line of action n = (sin a_w, cos a_w):
//   delta = rb1 theta1 - rb2 theta2 + n.(u1 - u2) - e(p, theta)
//   f(delta) = delta - b (delta > b),   0 (|delta| <= b),   delta + b (delta < -b);   2b = backlash
//   W = k(p) f(delta) + c_m d(delta)/dt in contact, 0 when the teeth are separated.
//   J1 theta1'' = T_drive - rb1 W          J2 theta2'' = rb2 W - T_load
//   m1 u1'' = -W n - F_b1                  m2 u2'' = +W n - F_b2
//   mh uh_i'' = F_bi - k_mount uh_i - c_mount uh_i'
//   F_bi = k_bi (u_i - uh_i) + c_bi (u_i' - uh_i')
// clang-format on
// This is the classical (Newtonian) form: the energy balance carries the parametric work
// of the time-varying stiffness (Oh, Grosh & Barber 2005) as "excitation work".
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
enum Dof : int { kTheta1 = 0, kTheta2, kX1, kY1, kX2, kY2, kXh1, kYh1, kXh2, kYh2, kNumDof };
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
  double k_bearing1 = 0, c_bearing1 = 0, k_bearing2 = 0, c_bearing2 = 0;
  double k_mount = 0, c_mount = 0;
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
  std::vector<ChannelInfo> channels;    ///< acc_x, acc_y, acc_z
  std::array<int, 3> channel_source{};  ///< per channel: 0 horizontal, 1 vertical, 2 axial
  double noise_rms = 0;
  std::uint64_t noise_seed = 1;

  // Initial condition (static equilibrium at t = 0) and checks.
  std::array<double, kNumDof> q0{}, v0{};
  double k_iso_mean = 0;         ///< ISO 6336 c_gamma_alpha * b, N/m (check only)
  double static_deflection = 0;  ///< F_m / k_mean at t = 0, m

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
