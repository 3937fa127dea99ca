#include "damprig/gear/anti_alias_filter.hpp"

#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

using namespace damprig::gear;

TEST_CASE("anti-alias filter: Butterworth magnitude", "[gear]") {
  const double fs = 20480, fc = 2000;
  const AntiAliasDesign d = design_butterworth_lowpass(8, fc, fs);
  CHECK(d.n_sections == 4);
  CHECK(d.magnitude(0.0) == Approx(1.0).epsilon(1e-12));
  // -3.01 dB at the (pre-warped) cutoff, exactly by construction.
  CHECK(d.magnitude(fc) == Approx(1.0 / std::sqrt(2.0)).epsilon(1e-9));
  // Bilinear Butterworth: |H|^2 = 1 / (1 + (tan(pi f/fs) / tan(pi fc/fs))^16).
  for (double f : {500.0, 1500.0, 2560.0, 4000.0}) {
    const double r = std::tan(std::numbers::pi * f / fs) / std::tan(std::numbers::pi * fc / fs);
    CHECK(d.magnitude(f) == Approx(1.0 / std::sqrt(1.0 + std::pow(r, 16))).epsilon(1e-9));
  }
}

TEST_CASE("anti-alias filter: time-domain gain of a tone and settled DC", "[gear]") {
  const double fs = 20480, fc = 2000, f0 = 1000;
  const AntiAliasDesign d = design_butterworth_lowpass(8, fc, fs);
  AntiAliasState st;
  double peak = 0;
  for (int n = 0; n < 40960; ++n) {
    const double y = st.process(d, std::sin(2 * std::numbers::pi * f0 * n / fs));
    if (n > 20480) peak = std::max(peak, std::abs(y));
  }
  // The peak of a sampled sine is within cos(pi f0/fs) of its amplitude: 0.3 % here.
  CHECK(peak == Approx(d.magnitude(f0)).epsilon(4e-3));
  AntiAliasState dc;
  dc.settle_to(d, 3.5);
  CHECK(dc.process(d, 3.5) == Approx(3.5).epsilon(1e-12));
}
