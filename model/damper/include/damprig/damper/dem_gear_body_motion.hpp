#pragma once
// What the gear model hands the damper each gear step, and what it gets back.
//
// Frames: the inertial frame has z along the gear axis and x, y in the gear plane; the gear
// frame rotates about z by `angle_rad`. A vector with gear-frame components a_g and inertial
// components a_i are related by a_i = Rz(angle) a_g.
#include <array>
#include <limits>

#include "damprig/damper/dem_damper_spec.hpp"

namespace damprig::damper {

/// Rigid-body motion of the gear body at one instant.
struct GearBodyMotion {
  /// Simulated time of this motion, s, from the caller's step index (drive_motion(), the gear
  /// model's clock); NaN lets dem_step() count the state's own time on by h.
  double time_s = std::numeric_limits<double>::quiet_NaN();
  double angle_rad = 0.0;         ///< rotation of the gear frame about +z, rad
  double rate_rad_per_s = 0.0;    ///< Omega, rad/s
  double accel_rad_per_s2 = 0.0;  ///< dOmega/dt (including angular vibration), rad/s^2
  std::array<double, 3> centre_accel_m_per_s2 = {0.0, 0.0,
                                                 0.0};  ///< gear-centre acceleration, inertial
  std::array<double, 3> gravity_m_per_s2 = {0.0, -9.81, 0.0};  ///< inertial
};

/// Load the damper exerts on the gear body, averaged over the gear step (impulse / dt_gear,
/// so a multi-rate caller conserves momentum). Signs: force and torque ON the gear.
struct DamperLoad {
  std::array<double, 3> force_n = {0.0, 0.0, 0.0};             ///< inertial components, N
  std::array<double, 3> force_gear_frame_n = {0.0, 0.0, 0.0};  ///< gear-frame components, N
  double torque_n_m = 0.0;                                     ///< about the gear axis (+z), N m
};

/// Motion of the gear body under a stand-alone drive at time t >= 0:
///   Omega(t) = Omega_f min(t/T_up, 1) + (A/w) sin(w t),  alpha = dOmega/dt,
///   theta(t) = integral of Omega, a_O = A_tr sin(w t) x, with w = 2 pi vibration_hz,
///   A = vibration_accel_rad_per_s2. Gravity as given. Never throws.
/// The drive's motion at run time t (s): at rest under gravity for t < rest_settle_s, then
/// the spin-up, speed and vibration on the drive's own clock t - rest_settle_s.
GearBodyMotion drive_motion(const DemDriveSpec& drive, double t) noexcept;

/// Rotates gear-frame components to inertial ones: Rz(angle) v.
std::array<double, 3> gear_to_inertial(const std::array<double, 3>& v, double angle) noexcept;
/// Rotates inertial components to gear-frame ones: Rz(-angle) v.
std::array<double, 3> inertial_to_gear(const std::array<double, 3>& v, double angle) noexcept;

}  // namespace damprig::damper
