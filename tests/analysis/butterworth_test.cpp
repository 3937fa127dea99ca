#include "damprig/analysis/butterworth.hpp"

#include <cmath>

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"
#include "scipy_bridge.hpp"

using namespace damprig;
using namespace damprig::analysis;

namespace {
struct Case {
  int order;
  const char* btype;
  std::vector<double> corners;
  double fs;
};
const std::vector<Case> kCases = {
    {1, "highpass", {2.0}, 5120},          {2, "highpass", {2.0}, 5120},
    {3, "highpass", {2.0}, 5120},          {4, "highpass", {2.0}, 5120},
    {8, "highpass", {2.0}, 5120},          {4, "lowpass", {2000.0}, 5120},
    {5, "lowpass", {2000.0}, 5120},        {7, "lowpass", {300.0}, 5120},
    {2, "lowpass", {2.0}, 5120},           {3, "bandpass", {100.0, 400.0}, 5120},
    {4, "bandpass", {2.0, 2000.0}, 5120},  {2, "bandstop", {45.0, 55.0}, 5120},
    {5, "bandstop", {300.0, 320.0}, 5120}, {6, "highpass", {10.0}, 48000},
};
}  // namespace

TEST_CASE("butterworth: SOS coefficients equal scipy's butter(output='sos')", "[scipy]") {
  test::ScipyJob job;
  for (std::size_t i = 0; i < kCases.size(); ++i) {
    const auto& c = kCases[i];
    job.task({{"op", "butter"},
              {"order", c.order},
              {"btype", c.btype},
              {"corners_hz", c.corners},
              {"fs", c.fs},
              {"out", "sos" + std::to_string(i)}});
  }
  job.run();
  for (std::size_t i = 0; i < kCases.size(); ++i) {
    const auto& c = kCases[i];
    const auto sos = design_butterworth(c.order, filter_band_from_string(c.btype), c.corners, c.fs);
    const auto ref = job.output("sos" + std::to_string(i));
    INFO(c.btype << " order " << c.order << " at " << c.corners[0] << " Hz");
    REQUIRE(ref.size() == 6 * sos.n_sections());
    // Per section and per polynomial, relative to that polynomial's largest coefficient: the
    // first numerator carries the overall gain (1e-14 for the 2 Hz low pass), so one global
    // scale would hide its errors. 1e-10 is the brief's bound; the observed error is ~1e-15
    // (both sides compute the same complex arithmetic in the same order).
    for (std::size_t s = 0; s < sos.n_sections(); ++s) {
      for (int half = 0; half < 2; ++half) {
        double scale = 0, diff = 0;
        for (int k = 0; k < 3; ++k) {
          const std::size_t j = static_cast<std::size_t>(half * 3 + k);
          scale = std::max(scale, std::abs(ref[6 * s + j]));
          diff = std::max(diff, std::abs(ref[6 * s + j] - sos.sections[s][j]));
        }
        CHECK(diff <= 1e-10 * scale);
      }
    }
  }
}

TEST_CASE("butterworth: 8th-order 2 Hz high pass at 5120 Hz is exact in SOS") {
  const double fs = 5120, fc = 2;
  const auto sos = design_butterworth(8, FilterBand::kHighPass, std::vector<double>{fc}, fs);
  CHECK(sos.n_sections() == 4);
  CHECK(max_pole_radius(sos) < 1.0);
  // Bilinear Butterworth: |H(f)|^2 = 1 / (1 + (tan(pi fc/fs) / tan(pi f/fs))^(2N)). 1e-9 relative
  // allows the conditioning of poles at |z| = 0.998 (product of 4 sections near the corner);
  // the 1e-12 absolute margin covers the deep stop band (2e-10 at 0.5 Hz), where evaluating the
  // zeros (1 - z^-1) next to z = 1 cancels to a few eps of absolute error per section.
  for (double f : {0.5, 1.0, 2.0, 2.5, 3.0, 10.0, 100.0, 1000.0}) {
    const double r = std::tan(std::numbers::pi * fc / fs) / std::tan(std::numbers::pi * f / fs);
    const double expect = 1.0 / (1.0 + std::pow(r, 16));
    CHECK(std::norm(frequency_response(sos, f, fs)) == Approx(expect).epsilon(1e-9).margin(1e-12));
  }
}

TEST_CASE("butterworth: zero-phase gain is -6 dB at a per-pass corner, -3 dB when pre-corrected") {
  const double fs = 5120;
  for (int order : {2, 4, 8}) {
    const auto hp = design_butterworth(order, FilterBand::kHighPass, std::vector<double>{2.0}, fs);
    // Forward-backward gain |H|^2; 1e-9: see the 8th-order case above.
    CHECK(std::norm(frequency_response(hp, 2.0, fs)) == Approx(0.5).epsilon(1e-9));
    const auto c =
        zero_phase_minus3db_corners(order, FilterBand::kHighPass, std::vector<double>{2.0}, fs);
    const auto hp3 = design_butterworth(order, FilterBand::kHighPass, c, fs);
    CHECK(std::norm(frequency_response(hp3, 2.0, fs)) == Approx(std::sqrt(0.5)).epsilon(1e-9));
    const auto cl =
        zero_phase_minus3db_corners(order, FilterBand::kLowPass, std::vector<double>{2000.0}, fs);
    const auto lp3 = design_butterworth(order, FilterBand::kLowPass, cl, fs);
    CHECK(std::norm(frequency_response(lp3, 2000.0, fs)) == Approx(std::sqrt(0.5)).epsilon(1e-9));
    CHECK(cl[0] > 2000.0);
  }
  // The value quoted in the profile: 4th order, 2 Hz -> 1.7914 Hz per pass.
  const auto c4 =
      zero_phase_minus3db_corners(4, FilterBand::kHighPass, std::vector<double>{2.0}, fs);
  CHECK(c4[0] == Approx(1.7914).margin(1e-4));
}

TEST_CASE("butterworth: impossible designs throw ConfigError naming the range") {
  const std::vector<double> nyq{2560.0}, zero{0.0}, rev{400.0, 100.0};
  CHECK_THROWS_AS(design_butterworth(4, FilterBand::kLowPass, nyq, 5120), ConfigError);
  CHECK_THROWS_AS(design_butterworth(4, FilterBand::kHighPass, zero, 5120), ConfigError);
  CHECK_THROWS_AS(design_butterworth(4, FilterBand::kBandPass, rev, 5120), ConfigError);
  CHECK_THROWS_AS(design_butterworth(0, FilterBand::kHighPass, std::vector<double>{2.0}, 5120),
                  ConfigError);
  try {
    design_butterworth(4, FilterBand::kLowPass, nyq, 5120);
  } catch (const ConfigError& e) {
    CHECK_THAT(e.what(), Catch::Contains("(0, 2560)"));
  }
}
