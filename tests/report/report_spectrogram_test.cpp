#include "damprig/report/report_spectrogram.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig;

using namespace damprig::report;

namespace {
constexpr double kRateHz = 5120.0;

std::size_t peak_bin(const Spectrogram& s, std::size_t c) {
  const std::size_t nf = s.freq_hz.size();
  const auto b = s.level_db.begin() + static_cast<std::ptrdiff_t>(c * nf);
  return static_cast<std::size_t>(std::max_element(b, b + static_cast<std::ptrdiff_t>(nf)) - b);
}
}  // namespace

TEST_CASE("report spectrogram follows a run-up in both modes") {
  // Linear sweep 200 -> 1200 Hz over 60 s: instantaneous frequency f(t) = f0 + k t.
  const double f0 = 200, k = 1000.0 / 60.0;
  const std::size_t n = static_cast<std::size_t>(60 * kRateHz);
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / kRateHz;
    x[i] = std::sin(2 * kPi * (f0 * t + 0.5 * k * t * t));
  }
  for (std::size_t cols : {std::size_t{2000}, std::size_t{100}}) {
    SpectrogramSpec spec;
    spec.nperseg = 512;
    spec.max_columns = cols;
    const auto s = compute_spectrogram(x, {}, kRateHz, 0, spec);
    CHECK(s.welch_columns == (cols == 100));
    REQUIRE(s.freq_hz.size() == 257);
    REQUIRE(s.level_db.size() == s.times_s.size() * s.freq_hz.size());
    const double df = kRateHz / 512;
    for (std::size_t c = 0; c < s.times_s.size(); ++c) {
      const double expect = f0 + k * s.times_s[c];
      // One bin (10 Hz) of resolution, plus half a column of sweep for the averaged columns
      // (0.6 s x 16.7 Hz/s / 2 = 5 Hz), is the most the peak may sit off the true frequency.
      const double tol = df + (s.welch_columns ? 0.5 * s.column_s[c] * k : 0.0) + 1e-9;
      REQUIRE(std::fabs(s.freq_hz[peak_bin(s, c)] - expect) <= tol);
    }
  }
}

TEST_CASE("report spectrogram columns integrate to the mean square (Parseval)") {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 2.0);
  std::vector<double> a(static_cast<std::size_t>(30 * kRateHz)), b(a.size());
  for (auto& v : a) v = g(rng);
  for (auto& v : b) v = 0.5 * g(rng);
  SpectrogramSpec spec;
  spec.max_columns = 20;
  const auto s = compute_spectrogram(a, b, kRateHz, 5120, spec);
  CHECK(s.welch_columns);
  CHECK(s.times_s.front() > 1.0);  // first sample index 5120 puts the record at t = 1 s
  const std::size_t nf = s.freq_hz.size();
  const double df = s.freq_hz[1];
  for (std::size_t c = 0; c < s.times_s.size(); ++c) {
    double ms = 0;
    for (std::size_t j = 0; j < nf; ++j) ms += std::pow(10.0, s.level_db[c * nf + j] / 10) * df;
    // Radial power of variances 4 + 1 = 5. A column averages ~29 Hann segments of 512 white
    // samples: the estimate scatters by about 1/sqrt(29 * 512 / 1.5) = 1 %; 5 % is 5 sigma.
    CHECK(ms == Approx(5.0).epsilon(0.05));
  }
}

TEST_CASE("report spectrogram refuses what it cannot compute") {
  std::vector<double> x(100, 0.0);
  SpectrogramSpec spec;
  CHECK_THROWS_AS(compute_spectrogram(x, {}, kRateHz, 0, spec), DataError);
  spec.nperseg = 4;
  CHECK_THROWS_AS(compute_spectrogram(x, {}, kRateHz, 0, spec), ConfigError);
  // A slice with a NaN is a blank column, not NaN spread over the map nor a hidden gap.
  std::vector<double> y(static_cast<std::size_t>(20 * kRateHz), 1.0);
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = std::sin(0.3 * static_cast<double>(i));
  y[100] = std::nan("");
  SpectrogramSpec s2;
  s2.max_columns = 10;
  const auto s = compute_spectrogram(y, {}, kRateHz, 0, s2);
  const std::size_t nf = s.freq_hz.size();
  CHECK(std::isnan(s.level_db[0]));
  CHECK(std::isfinite(s.level_db[nf + 5]));
}
