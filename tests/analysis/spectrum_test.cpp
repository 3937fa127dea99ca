#include "damprig/analysis/spectrum.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <catch2/catch.hpp>

#include "damprig/analysis/statistics.hpp"
#include "damprig/common/errors.hpp"
#include "scipy_bridge.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig;
using namespace damprig::analysis;

namespace {
std::vector<double> test_signal(std::size_t n, double fs, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 0.5);
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / fs;
    x[i] = 0.7 + 0.01 * t + g(rng) + 2.0 * std::sin(2 * kPi * 310.3 * t) +
           0.5 * std::sin(2 * kPi * 620.0 * t);
  }
  return x;
}
}  // namespace

TEST_CASE("spectrum: Welch, periodogram and spectrogram equal scipy", "[scipy]") {
  // Built with += : GCC 12 warns falsely (-Wrestrict) on "literal" + std::string.
  auto key = [](const char* p, std::size_t i) {
    std::string s(p);
    s += std::to_string(i);
    return s;
  };
  const double fs = 5120;
  const auto x = test_signal(51200, fs, 11);
  const auto xp = test_signal(10007, fs, 12);  // prime length
  struct W {
    std::string x, window, detrend, scaling, average;
    std::size_t nperseg, noverlap;
  };
  const std::vector<W> cases = {
      {"x", "hann", "none", "density", "mean", 8192, 4096},
      {"x", "hann", "constant", "spectrum", "mean", 8192, 4096},
      {"x", "hann", "linear", "density", "median", 8192, 4096},
      {"x", "hamming", "constant", "density", "median", 1000, 250},
      {"x", "flattop", "none", "spectrum", "mean", 4096, 0},
      {"x", "blackmanharris", "none", "density", "mean", 1001, 500},  // odd nperseg
      {"xp", "hann", "constant", "density", "mean", 2048, 1024},
      {"xp", "boxcar", "none", "density", "median", 10007, 0},  // one prime-length segment
  };
  test::ScipyJob job;
  job.input("x", x);
  job.input("xp", xp);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto& c = cases[i];
    job.task({{"op", "welch"},
              {"x", c.x},
              {"fs", fs},
              {"window", c.window},
              {"nperseg", c.nperseg},
              {"noverlap", c.noverlap},
              {"detrend", c.detrend},
              {"scaling", c.scaling},
              {"average", c.average},
              {"out", key("w", i)}});
  }
  job.task({{"op", "periodogram"},
            {"x", "xp"},
            {"fs", fs},
            {"window", "boxcar"},
            {"detrend", "constant"},
            {"scaling", "density"},
            {"out", "p0"}});
  job.task({{"op", "periodogram"},
            {"x", "x"},
            {"fs", fs},
            {"window", "hann"},
            {"detrend", "none"},
            {"scaling", "spectrum"},
            {"out", "p1"}});
  job.task({{"op", "spectrogram"},
            {"x", "x"},
            {"fs", fs},
            {"window", "hann"},
            {"nperseg", 4096},
            {"noverlap", 1024},
            {"detrend", "constant"},
            {"scaling", "density"},
            {"out", "s0"}});
  job.task({{"op", "detrend"}, {"x", "xp"}, {"type", "linear"}, {"out", "d0"}});
  job.run();

  // Every comparison: 1e-10 relative to the largest value (the brief's bound). The FFTs
  // differ (FFTW vs pocketfft) by ~1e-15 relative to the largest bin; the observed maximum is
  // ~1e-13 because bins far below the peak carry the peak's absolute rounding.
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto& c = cases[i];
    INFO("case " << i << ": " << c.window << " " << c.nperseg << "/" << c.noverlap << " "
                 << c.detrend << " " << c.scaling << " " << c.average);
    WelchSpec s;
    s.nperseg = c.nperseg;
    s.noverlap = c.noverlap;
    s.window = window_kind_from_string(c.window);
    s.detrend = detrend_from_string(c.detrend);
    s.scaling = psd_scaling_from_string(c.scaling);
    s.average = averaging_from_string(c.average);
    WelchEstimator est(s, fs);
    const auto p = est.compute(c.x == "x" ? x : xp);
    CHECK(test::max_rel_diff(p.values, job.output(key("w", i))) < 1e-10);
  }
  const auto p0 =
      periodogram(xp, fs, WindowKind::kRectangular, Detrend::kConstant, PsdScaling::kDensity);
  CHECK(test::max_rel_diff(p0.values, job.output("p0")) < 1e-10);
  const auto p1 = periodogram(x, fs, WindowKind::kHann, Detrend::kNone, PsdScaling::kSpectrum);
  CHECK(test::max_rel_diff(p1.values, job.output("p1")) < 1e-10);

  WelchSpec s;
  s.nperseg = 4096;
  s.noverlap = 1024;
  s.detrend = Detrend::kConstant;
  WelchEstimator est(s, fs);
  std::vector<double> times;
  const auto rows = est.spectrogram(x, &times);
  std::vector<double> flat = times;
  for (const auto& r : rows) flat.insert(flat.end(), r.begin(), r.end());
  CHECK(test::max_rel_diff(flat, job.output("s0")) < 1e-10);

  std::vector<double> d = xp;
  detrend_inplace(d, Detrend::kLinear);
  // Residuals are O(1); both solve the same least-squares problem by different routes.
  CHECK(test::max_rel_diff(d, job.output("d0")) < 1e-10);
}

TEST_CASE("spectrum: a bin-centred 1 m/s^2 sine reads 1 m/s^2 in the amplitude spectrum") {
  const double fs = 5120;
  const std::size_t n = 51200;  // df = 0.1 Hz
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i)
    x[i] = 0.25 + std::sin(2 * kPi * 310.0 * static_cast<double>(i) / fs);
  for (auto w : {WindowKind::kRectangular, WindowKind::kHann, WindowKind::kFlatTop}) {
    SegmentSpectrum s(n, w, true, fs);
    s.transform(x);
    // Exact in theory; 1e-12 is the FFT's rounding on 51200 points.
    CHECK(s.amplitude(3100) == Approx(1.0).epsilon(1e-12));
    CHECK(s.amplitude(0) == Approx(0.25).epsilon(1e-12));
  }
  // Half a bin off, Hann scallops to 0.8488 (-1.42 dB).
  std::vector<double> y(n);
  for (std::size_t i = 0; i < n; ++i)
    y[i] = std::sin(2 * kPi * 310.05 * static_cast<double>(i) / fs);
  SegmentSpectrum s(n, WindowKind::kHann, true, fs);
  s.transform(y);
  CHECK(std::max(s.amplitude(3100), s.amplitude(3101)) == Approx(0.8488).margin(1e-3));
}

TEST_CASE("spectrum: Parseval, white-noise level, median bias and peak hold") {
  const double fs = 5120;
  std::mt19937_64 rng(99);
  std::normal_distribution<double> g(0.0, 1.0);
  const std::size_t n = 5120 * 60;
  std::vector<double> x(n);
  for (auto& v : x) v = g(rng);

  // Parseval with a boxcar periodogram without detrending: sum S df equals the mean square.
  const auto p = periodogram(x, fs, WindowKind::kRectangular, Detrend::kNone);
  CHECK(pairwise_sum(p.values) * p.df_hz ==
        Approx(sum_of_squares(x) / static_cast<double>(n)).epsilon(1e-12));

  // Unit-variance white noise: one-sided density 2 sigma^2 / fs. Averaged over the 4095
  // interior bins of 73 half-overlapped Hann segments, the estimate's relative standard error
  // is about 1/sqrt(4095 * 73 / 1.9) = 0.26 %; 1.5 % is a 5-sigma bound.
  WelchEstimator est(WelchSpec{}, fs);
  const auto w = est.compute(x);
  double mean_level = 0;
  for (std::size_t k = 1; k + 1 < w.values.size(); ++k) mean_level += w.values[k];
  mean_level /= static_cast<double>(w.values.size() - 2);
  CHECK(mean_level == Approx(2.0 / fs).epsilon(0.015));

  CHECK(median_bias(1) == 1.0);
  CHECK(median_bias(2) == 1.0);
  CHECK(median_bias(3) == Approx(1.0 + 1.0 / 3 - 0.5));
  WelchSpec ph;
  ph.average = Averaging::kPeakHold;
  WelchEstimator hold(ph, fs);
  const auto h = hold.compute(x);
  for (std::size_t k = 0; k < h.values.size(); ++k) CHECK(h.values[k] >= w.values[k]);

  // A segment with a bad sample is skipped and counted.
  std::vector<std::uint8_t> bad(n, 0);
  bad[100] = 1;
  const auto skipped = est.compute(x, bad);
  CHECK(skipped.n_segments_skipped == 1);  // sample 100 lies only in segment 0
  CHECK(skipped.n_segments + skipped.n_segments_skipped == w.n_segments);
  CHECK_THROWS_AS(est.compute(std::vector<double>(100, 0.0)), DataError);
}
