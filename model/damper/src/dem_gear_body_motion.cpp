#include "damprig/damper/dem_gear_body_motion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace damprig::damper {

GearBodyMotion drive_motion(const DemDriveSpec& drive, double t_run) noexcept {
  GearBodyMotion m;
  m.time_s = t_run;
  m.gravity_m_per_s2 = drive.gravity_m_per_s2;
  // At rest while the bed settles; the drive's own clock starts after it.
  if (t_run < drive.rest_settle_s) return m;
  const double t = t_run - drive.rest_settle_s;
  const double omega_f = drive.speed_rpm * 2.0 * std::numbers::pi / 60.0;
  // Linear spin-up, then constant speed.
  if (drive.spin_up_s > 0.0 && t < drive.spin_up_s) {
    const double a = omega_f / drive.spin_up_s;
    m.rate_rad_per_s = a * t;
    m.accel_rad_per_s2 = a;
    m.angle_rad = 0.5 * a * t * t;
  } else {
    const double t0 = drive.spin_up_s;
    m.rate_rad_per_s = omega_f;
    m.angle_rad = 0.5 * omega_f * t0 + omega_f * (t - t0);
  }
  // Angular vibration alpha_v cos(w t), so Omega gains (alpha_v/w) sin(w t) and theta gains
  // (alpha_v/w^2)(1 - cos(w t)); the gear centre shakes along inertial x.
  if (drive.vibration_hz > 0.0) {
    const double w = 2.0 * std::numbers::pi * drive.vibration_hz;
    const double av = drive.vibration_accel_rad_per_s2;
    m.accel_rad_per_s2 += av * std::cos(w * t);
    m.rate_rad_per_s += av / w * std::sin(w * t);
    m.angle_rad += av / (w * w) * (1.0 - std::cos(w * t));
    m.centre_accel_m_per_s2[0] = drive.translational_accel_m_per_s2 * std::sin(w * t);
  }
  m.gravity_m_per_s2 = drive.gravity_m_per_s2;
  return m;
}

std::array<double, 3> gear_to_inertial(const std::array<double, 3>& v, double angle) noexcept {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]};
}

std::array<double, 3> inertial_to_gear(const std::array<double, 3>& v, double angle) noexcept {
  return gear_to_inertial(v, -angle);
}

}  // namespace damprig::damper
