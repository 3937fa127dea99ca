#include "damprig/gear/anti_alias_filter.hpp"

#include <cmath>
#include <complex>
#include <numbers>

#include "damprig/analysis/butterworth.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::gear {

AntiAliasDesign design_butterworth_lowpass(int order, double cutoff_hz, double fs) {
  DAMPRIG_CHECK(order >= 2 && order % 2 == 0 && order <= 2 * static_cast<int>(kMaxBiquads),
                "even Butterworth order within the section budget");
  DAMPRIG_CHECK(cutoff_hz > 0 && cutoff_hz < 0.5 * fs, "cutoff below Nyquist");
  // The analysis library's design (scipy's butter(..., output='sos')), copied into a fixed
  // array so the filter runs in the integrator's loop without touching the heap.
  const double corner[] = {cutoff_hz};
  const auto sos = analysis::design_butterworth(order, analysis::FilterBand::kLowPass, corner, fs);
  DAMPRIG_CHECK(sos.n_sections() <= kMaxBiquads, "Butterworth sections within the budget");
  AntiAliasDesign d;
  d.cutoff_hz = cutoff_hz;
  d.sample_rate_hz = fs;
  d.n_sections = sos.n_sections();
  for (std::size_t k = 0; k < d.n_sections; ++k) {
    const auto& r = sos.sections[k];
    d.sections[k] = Biquad{r[0] / r[3], r[1] / r[3], r[2] / r[3], r[4] / r[3], r[5] / r[3]};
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
  // Steady state of a constant input, section by section: the design puts the overall gain
  // in the first section, so each section's output is its DC gain times its input.
  double u = x0;
  for (std::size_t s = 0; s < d.n_sections; ++s) {
    const Biquad& q = d.sections[s];
    const double y = u * (q.b0 + q.b1 + q.b2) / (1.0 + q.a1 + q.a2);
    z[2 * s + 1] = q.b2 * u - q.a2 * y;
    z[2 * s] = q.b1 * u - q.a1 * y + z[2 * s + 1];
    u = y;
  }
}

}  // namespace damprig::gear
