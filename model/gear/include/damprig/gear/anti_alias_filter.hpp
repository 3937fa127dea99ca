#pragma once
// Model of the DAQ anti-alias filter: a Butterworth low-pass of even order at the model's
// internal output-grid rate, designed by the analysis library (analysis/butterworth.hpp, the
// one Butterworth design of damprig) and held as cascaded biquads in a fixed array. The design
// is a value; AntiAliasState applies it.
#include <array>
#include <cstddef>

namespace damprig::gear {

/// One biquad section y = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2) x.
struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
};

inline constexpr std::size_t kMaxBiquads = 8;

/// Butterworth low-pass as second-order sections: |H(f)|^2 = 1 / (1 + (W(f)/W(fc))^(2N)),
/// W(f) = tan(pi f / fs). Unity gain at DC (the overall gain sits in the first section).
struct AntiAliasDesign {
  std::array<Biquad, kMaxBiquads> sections{};
  std::size_t n_sections = 0;
  double cutoff_hz = 0;
  double sample_rate_hz = 0;
  /// |H| at frequency f (Hz), from the sections.
  double magnitude(double f_hz) const;
};

/// Designs the filter. Preconditions (checked by compile()): order even in [2, 16],
/// 0 < cutoff_hz < sample_rate_hz / 2.
AntiAliasDesign design_butterworth_lowpass(int order, double cutoff_hz, double sample_rate_hz);

/// Filter memory for one channel (transposed direct form II per section).
struct AntiAliasState {
  std::array<double, 2 * kMaxBiquads> z{};
  /// Filters one sample. Allocation-free.
  double process(const AntiAliasDesign& d, double x) noexcept {
    for (std::size_t s = 0; s < d.n_sections; ++s) {
      const Biquad& q = d.sections[s];
      double& z1 = z[2 * s];
      double& z2 = z[2 * s + 1];
      const double y = q.b0 * x + z1;
      z1 = q.b1 * x - q.a1 * y + z2;
      z2 = q.b2 * x - q.a2 * y;
      x = y;
    }
    return x;
  }
  /// Sets the memory to the steady state of a constant input x0 (no start-up transient).
  void settle_to(const AntiAliasDesign& d, double x0) noexcept;
};

}  // namespace damprig::gear
