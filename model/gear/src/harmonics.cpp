#include "damprig/gear/harmonics.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include "damprig/common/numbers.hpp"

namespace damprig::gear {

double rms(std::span<const double> x) noexcept {
  if (x.empty()) return 0.0;
  double s = 0;
  for (double v : x) s += v * v;
  return std::sqrt(s / static_cast<double>(x.size()));
}

double hann_amplitude(std::span<const double> x, double fs_hz, double f_hz) noexcept {
  const std::size_t n = x.size();
  if (n == 0) return 0.0;
  // Recurrences for the window and the complex exponential keep this O(N) with no trig
  // per sample; re-anchored every 1024 samples so rounding cannot accumulate.
  std::complex<double> acc{0.0, 0.0};
  double wsum = 0;
  const double dw = kTwoPi / static_cast<double>(n);
  const double dphi = -kTwoPi * f_hz / fs_hz;
  const std::complex<double> rot_e = std::polar(1.0, dphi), rot_w = std::polar(1.0, dw);
  std::complex<double> e{1.0, 0.0}, w{1.0, 0.0};
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 1024 == 0) {
      e = std::polar(1.0, dphi * static_cast<double>(i));
      w = std::polar(1.0, dw * static_cast<double>(i));
    }
    const double win = 0.5 * (1.0 - w.real());
    acc += win * x[i] * e;
    wsum += win;
    e *= rot_e;
    w *= rot_w;
  }
  return 2.0 * std::abs(acc) / wsum;
}

std::vector<double> harmonic_amplitudes(std::span<const double> x, double fs_hz, double f1_hz,
                                        double max_hz) {
  std::vector<double> a;
  if (f1_hz <= 0) return a;
  for (int h = 1; h * f1_hz < max_hz; ++h) a.push_back(hann_amplitude(x, fs_hz, h * f1_hz));
  return a;
}

}  // namespace damprig::gear
