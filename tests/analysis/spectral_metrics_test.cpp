#include "damprig/analysis/spectral_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

#include "damprig/analysis/spectrum.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig::analysis;

namespace {
std::vector<double> tones(std::size_t n, double fs, std::vector<std::pair<double, double>> fa) {
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (auto [f, a] : fa) x[i] += a * std::sin(2 * kPi * f * static_cast<double>(i) / fs);
  }
  return x;
}
}  // namespace

TEST_CASE("spectral_metrics: band edges are included") {
  std::vector<double> ones(4097, 1.0);
  // df = 0.625: bins 16 (10 Hz) .. 1600 (1000 Hz) inclusive = 1585 bins.
  CHECK(band_mean_square(ones, 0.625, 10.0, 1000.0) == Approx(1585 * 0.625));
  CHECK(band_mean_square(ones, 0.625, 10.1, 1000.0) == Approx(1584 * 0.625));
}

TEST_CASE("spectral_metrics: velocity RMS of a tone") {
  const double fs = 5120, a = 3.0, f = 100.0;
  const auto x = tones(51200, fs, {{f, a}});
  WelchEstimator est(WelchSpec{}, fs);
  const auto p = est.compute(x);
  const double expect = a / std::sqrt(2.0) / (2 * kPi * f) * 1e3;
  // Hann spreads the tone over +-1 bin; weighting those by 1/f^2 instead of 1/f0^2 errs by
  // ~(df/f)^2 = 4e-5 in mean square, so 1e-4 relative.
  CHECK(velocity_rms_mm_s(p.values, p.df_hz, 10, 1000) == Approx(expect).epsilon(1e-4));
  // Out of band: nothing.
  CHECK(velocity_rms_mm_s(p.values, p.df_hz, 200, 1000) < 1e-6 * expect);
}

TEST_CASE("spectral_metrics: IEC 61260 base-10 third-octave bands") {
  std::vector<double> flat(4097, 2.0);
  const auto bands = third_octave_bands(flat, 0.625, 10.0, 2000.0);
  REQUIRE(!bands.empty());
  bool saw_1k = false;
  for (const auto& b : bands) {
    if (b.index == 0) {
      saw_1k = true;
      CHECK(b.center_hz == 1000.0);
      CHECK(b.lower_hz == Approx(1000 * std::pow(10.0, -0.05)));
      CHECK(b.upper_hz == Approx(1000 * std::pow(10.0, 0.05)));
    }
    CHECK(b.mean_square == Approx(2.0 * 0.625 * static_cast<double>(b.n_bins)));
  }
  CHECK(saw_1k);
  CHECK(bands.front().center_hz == Approx(10.0).epsilon(1e-12));
  CHECK(bands.back().center_hz == Approx(1995.26).epsilon(1e-5));
  CHECK(bands.front().resolved);  // 10 Hz band: 2.31 Hz wide, over 2 bins of 0.625 Hz
  const auto coarse = third_octave_bands(flat, 1.25, 10.0, 2000.0);
  CHECK_FALSE(coarse.front().resolved);  // under 2 bins of 1.25 Hz
  // IEC 61260-1 nominal labels of the exact base-10 mid-bands.
  std::vector<std::string> labels;
  for (const auto& b : bands) labels.push_back(nominal_label(b));
  CHECK(labels.front() == "10");
  CHECK(std::find(labels.begin(), labels.end(), "31.5") != labels.end());
  CHECK(std::find(labels.begin(), labels.end(), "315") != labels.end());
  CHECK(std::find(labels.begin(), labels.end(), "1250") != labels.end());
  CHECK(labels.back() == "2000");
}

TEST_CASE("spectral_metrics: GMF harmonics table from a 10 s Hann spectrum") {
  const double fs = 5120;
  const std::size_t n = 51200;
  const auto x = tones(n, fs, {{310.0, 2.0}, {620.0, 1.0}, {320.0, 0.3}, {930.025, 0.5}});
  SegmentSpectrum s(n, WindowKind::kHann, true, fs);
  s.transform(x);
  HarmonicSpec hs;
  hs.gmf_hz = 310.0;
  hs.harmonics = 3;
  hs.shaft_hz = 10.0;
  hs.sidebands = 1;
  const auto t = harmonic_table(
      hs, s.n_bins(), s.df_hz(), [&](std::size_t k) { return s.amplitude(k); },
      [&](std::size_t k) { return s.density(k); });
  REQUIRE(t.size() == 9);
  auto line = [&](int h, int m) {
    for (const auto& l : t) {
      if (l.order == h && l.sideband == m) return l;
    }
    FAIL("missing line");
    return HarmonicLine{};
  };
  // Bin-centred tones: Hann leaks only into +-1 bins, so both readings are exact (1e-9 for
  // the other tones' far leakage).
  CHECK(line(1, 0).amplitude == Approx(2.0).epsilon(1e-9));
  CHECK(line(1, 0).band_rms == Approx(2.0 / std::sqrt(2.0)).epsilon(1e-9));
  CHECK(line(2, 0).amplitude == Approx(1.0).epsilon(1e-9));
  CHECK(line(1, 1).amplitude == Approx(0.3).epsilon(1e-9));
  // 0.25 bin off (930.025 Hz vs 930 Hz): the nearest bin scallops to 0.96, the +-2-bin energy
  // keeps the amplitude to 3e-4 (research table: -2.9e-4).
  CHECK(line(3, 0).amplitude == Approx(0.5 * 0.9603).epsilon(2e-3));
  CHECK(line(3, 0).band_rms == Approx(0.5 / std::sqrt(2.0)).epsilon(5e-4));
}

TEST_CASE("spectral_metrics: a sideband inside its harmonic's band is unresolved, not read") {
  // 0.4 s at 5120 Hz: df 2.5 Hz, so a 5 Hz shaft puts the sidebands 2 bins from the harmonic,
  // inside its +-2-bin band; at 1.6 s (df 0.625 Hz) they are 8 bins away and read.
  const double fs = 5120;
  for (const std::size_t n : {std::size_t{2048}, std::size_t{8192}}) {
    const auto x = tones(n, fs, {{185.0, 1.0}, {190.0, 0.2}});
    SegmentSpectrum s(n, WindowKind::kHann, true, fs);
    s.transform(x);
    HarmonicSpec hs;
    hs.gmf_hz = 185.0;
    hs.harmonics = 1;
    hs.shaft_hz = 5.0;
    hs.sidebands = 1;
    const auto t = harmonic_table(
        hs, s.n_bins(), s.df_hz(), [&](std::size_t k) { return s.amplitude(k); },
        [&](std::size_t k) { return s.density(k); });
    REQUIRE(t.size() == 3);
    for (const auto& l : t) {
      CHECK_FALSE(l.outside_band);
      if (l.sideband == 0) {
        CHECK_FALSE(l.unresolved);
        CHECK(std::isfinite(l.band_rms));
      } else if (n == 2048) {
        CHECK(l.unresolved);
        CHECK(std::isnan(l.band_rms));
        CHECK(std::isnan(l.amplitude));
      } else {
        CHECK_FALSE(l.unresolved);
        if (l.sideband == 1) CHECK(l.amplitude == Approx(0.2).epsilon(1e-9));
      }
    }
  }
}
