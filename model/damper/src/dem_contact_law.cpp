#include "damprig/damper/dem_contact_law.hpp"

#include <array>
#include <cmath>

namespace damprig::damper {

std::string contact_law_name(const ContactLawParams& p) {
  return std::holds_alternative<HertzMindlinParams>(p) ? "hertz_mindlin" : "linear";
}

double thornton_gamma(double e) noexcept {
  if (e >= 1.0) return 0.0;
  // Thornton, Cummins & Cleary (2013), Eqs. B6-B7, as coded in Yade's Chung-Ooi Test 3.
  static constexpr std::array<double, 10> kH = {-6.918798, -16.41105, 146.8049, -796.4559,
                                                2928.711,  -7206.864, 11494.29, -11342.18,
                                                6276.757,  -1489.915};
  double a = 0.0;
  for (auto it = kH.rbegin(); it != kH.rend(); ++it) a = a * e + *it;
  a *= e;
  const double x = (1.0 + e) * (1.0 + e) * std::exp(a);
  return std::sqrt(1.0 / (1.0 - x) - 1.0);
}

double hertz_max_overlap(double m_eff, double r_eff, double e_star, double v) noexcept {
  return std::pow(15.0 * m_eff * v * v / (16.0 * e_star * std::sqrt(r_eff)), 0.4);
}

double hertz_peak_force(double m_eff, double r_eff, double e_star, double v) noexcept {
  const double d = hertz_max_overlap(m_eff, r_eff, e_star, v);
  return (4.0 / 3.0) * e_star * std::sqrt(r_eff) * std::pow(d, 1.5);
}

double hertz_contact_time(double m_eff, double r_eff, double e_star, double v) noexcept {
  // t_c = 2 (delta_max / v) * integral_0^1 dx / sqrt(1 - x^(5/2)) = 2.94328 delta_max / v,
  // which is 2.8683 (m*^2 / (R* E*^2 v))^(1/5).
  return 2.9432752 * hertz_max_overlap(m_eff, r_eff, e_star, v) / v;
}

double clamped_restitution(double zeta) noexcept {
  if (zeta <= 0.0) return 1.0;
  if (zeta >= 1.0 - 1e-12) return std::exp(-2.0);
  // x = (v0/w_d) e^{-zeta w t} sin(w_d t); the force k x + c x' first vanishes at phase phi
  // with (1 - 2 zeta^2) sin phi = -2 zeta s cos phi, s = sqrt(1 - zeta^2).
  const double s = std::sqrt(1.0 - zeta * zeta);
  const double phi = std::atan2(2.0 * zeta * s, -(1.0 - 2.0 * zeta * zeta));
  return -std::exp(-zeta * phi / s) * (std::cos(phi) - (zeta / s) * std::sin(phi));
}

}  // namespace damprig::damper
