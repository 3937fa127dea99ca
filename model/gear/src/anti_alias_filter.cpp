#include "damprig/gear/anti_alias_filter.hpp"

#include <cmath>
#include <complex>
#include <numbers>

#include "damprig/common/errors.hpp"

namespace damprig::gear {

AntiAliasDesign design_butterworth_lowpass(int order, double cutoff_hz, double fs) {
  DAMPRIG_CHECK(order >= 2 && order % 2 == 0 && order <= 2 * static_cast<int>(kMaxBiquads),
                "even Butterworth order within the section budget");
  DAMPRIG_CHECK(cutoff_hz > 0 && cutoff_hz < 0.5 * fs, "cutoff below Nyquist");
  AntiAliasDesign d;
  d.cutoff_hz = cutoff_hz;
  d.sample_rate_hz = fs;
  const double K = 2.0 * fs;
  const double wc = K * std::tan(std::numbers::pi * cutoff_hz / fs);
  d.n_sections = static_cast<std::size_t>(order / 2);
  for (std::size_t k = 0; k < d.n_sections; ++k) {
    // Analog pole pair at wc exp(+-i theta): s^2 + 2 wc sin(phi) s + wc^2.
    const double phi = std::numbers::pi * (2.0 * static_cast<double>(k) + 1.0) / (2.0 * order);
    const double a1s = 2.0 * wc * std::sin(phi);
    const double a0s = wc * wc;
    const double d0 = K * K + a1s * K + a0s;
    Biquad q;
    q.b0 = a0s / d0;
    q.b1 = 2.0 * a0s / d0;
    q.b2 = a0s / d0;
    q.a1 = (2.0 * a0s - 2.0 * K * K) / d0;
    q.a2 = (K * K - a1s * K + a0s) / d0;
    d.sections[k] = q;
  }
  return d;
}

double AntiAliasDesign::magnitude(double f_hz) const {
  const std::complex<double> z1 = std::polar(1.0, -2.0 * std::numbers::pi * f_hz / sample_rate_hz);
  std::complex<double> h{1.0, 0.0};
  for (std::size_t s = 0; s < n_sections; ++s) {
    const Biquad& q = sections[s];
    h *= (q.b0 + q.b1 * z1 + q.b2 * z1 * z1) / (1.0 + q.a1 * z1 + q.a2 * z1 * z1);
  }
  return std::abs(h);
}

void AntiAliasState::settle_to(const AntiAliasDesign& d, double x0) noexcept {
  // Unity DC gain: every section's output equals x0 in steady state.
  for (std::size_t s = 0; s < d.n_sections; ++s) {
    const Biquad& q = d.sections[s];
    z[2 * s + 1] = q.b2 * x0 - q.a2 * x0;
    z[2 * s] = q.b1 * x0 - q.a1 * x0 + z[2 * s + 1];
  }
}

}  // namespace damprig::gear
