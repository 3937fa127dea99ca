#include "damprig/report/report_decimation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <catch2/catch.hpp>

#include "damprig/analysis/trial_stats.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig::analysis;
using damprig::kNaN;
using namespace damprig::report;

namespace {

// Noise with rare, isolated spikes: the samples a naive decimation (every k-th) would lose.
std::vector<double> spiky(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_int_distribution<std::size_t> pos(0, n - 1);
  std::vector<double> x(n);
  for (auto& v : x) v = g(rng);
  for (int k = 0; k < 40; ++k) x[pos(rng)] = (k % 2 ? 1 : -1) * (50.0 + k);
  return x;
}
}  // namespace

TEST_CASE("report envelope: every bucket holds exactly its extremes") {
  const std::size_t n = 1'000'003;  // not a multiple of the bucket count: a short last bucket
  const auto x = spiky(n, 7);
  const auto e = min_max_envelope(x, 5120.0, 100, 2000);
  REQUIRE(e.bucket_samples == (n + 1999) / 2000);
  REQUIRE(e.n_buckets() == (n + e.bucket_samples - 1) / e.bucket_samples);
  for (std::size_t b = 0; b < e.n_buckets(); ++b) {
    const auto begin = x.begin() + static_cast<std::ptrdiff_t>(e.bucket_begin(b));
    const auto end =
        x.begin() + static_cast<std::ptrdiff_t>(std::min(n, e.bucket_begin(b) + e.bucket_samples));
    const auto [lo, hi] = std::minmax_element(begin, end);
    REQUIRE(e.min[b] == *lo);
    REQUIRE(e.max[b] == *hi);
    // The drawn pair is the same two values, in the order they occur.
    const bool min_first = lo - begin <= hi - begin;
    REQUIRE(e.first[b] == (min_first ? *lo : *hi));
    REQUIRE(e.second[b] == (min_first ? *hi : *lo));
  }
  // Every spike is a global or bucket extreme, and the plotted points carry all of them.
  std::vector<double> t, v;
  envelope_points(e, t, v);
  REQUIRE(v.size() == 2 * e.n_buckets());
  CHECK(*std::max_element(v.begin(), v.end()) == *std::max_element(x.begin(), x.end()));
  CHECK(*std::min_element(v.begin(), v.end()) == *std::min_element(x.begin(), x.end()));
  for (std::size_t i = 0; i < n; ++i) {
    if (std::fabs(x[i]) < 50) continue;
    CHECK(std::find(v.begin(), v.end(), x[i]) != v.end());
  }
  CHECK(std::is_sorted(t.begin(), t.end()));
  CHECK(t.front() == 100.0 / 5120.0);  // time from the integer first-sample index
}

TEST_CASE("report envelope: short traces are drawn sample by sample, NaN never enters") {
  std::vector<double> x = {1, kNaN, -2, 3, kNaN, kNaN, kNaN, kNaN};
  const auto e1 = min_max_envelope(x, 10.0, 0, 100);
  CHECK(e1.bucket_samples == 1);
  std::vector<double> t, v;
  envelope_points(e1, t, v);
  REQUIRE(v.size() == x.size());
  CHECK(v[0] == 1);
  CHECK(std::isnan(v[1]));
  CHECK(t[3] == 0.3);

  const auto e2 = min_max_envelope(x, 10.0, 0, 2);  // buckets of 4
  REQUIRE(e2.n_buckets() == 2);
  CHECK(e2.min[0] == -2);
  CHECK(e2.max[0] == 3);
  CHECK(std::isnan(e2.min[1]));  // a bucket of NaN only stays a gap in the line
  CHECK(std::isnan(e2.max[1]));
}

TEST_CASE("report peak decimation keeps every tone height exactly") {
  const std::size_t n = 25601;  // a 10 s, 5120 Hz amplitude spectrum
  const double df = 0.1;
  std::vector<double> a(n, 1e-3), b(n, 2e-3);
  a[3100] = 2.0;   // 310 Hz
  a[3101] = 0.5;   // leakage into the next bin must not mask the peak
  b[6200] = 0.75;  // 620 Hz in another series
  b[25000] = 9.0;  // above the plotted limit
  const auto d = peak_decimate({a, b}, df, 2000.0, 4000);
  CHECK(d.bucket_bins == 6);  // 20001 bins up to 2000 Hz in at most 4000 points
  REQUIRE(d.values.size() == 2);
  CHECK(d.freq_hz.size() == d.values[0].size());
  CHECK(d.freq_hz.back() <= 2000.0);
  CHECK(*std::max_element(d.values[0].begin(), d.values[0].end()) == 2.0);
  CHECK(*std::max_element(d.values[1].begin(), d.values[1].end()) == 0.75);
  // Placed at the bin of the largest value in its bucket, so the GMF peak reads 310 Hz.
  const auto i = std::max_element(d.values[0].begin(), d.values[0].end()) - d.values[0].begin();
  CHECK(d.freq_hz[static_cast<std::size_t>(i)] == Approx(310.0).epsilon(1e-12));
  // No decimation when the points suffice.
  const auto full = peak_decimate({a}, df, 0.0, 30000);
  CHECK(full.bucket_bins == 1);
  CHECK(full.values[0] == a);
}

TEST_CASE("report trimmed indices drop what the trimmed mean drops") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  for (int rep = 0; rep < 50; ++rep) {
    std::vector<double> v(3 + rep % 5);
    for (auto& x : v) x = u(rng);
    if (rep % 7 == 0) v[1] = v[0];  // ties
    const auto drop = trimmed_indices(v);
    REQUIRE(drop.size() == 2);
    double s = 0;
    std::size_t k = 0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (std::find(drop.begin(), drop.end(), i) != drop.end()) continue;
      s += v[i];
      ++k;
    }
    // Same values summed in another order: equal to a few ulps of a value near 1.
    CHECK(s / static_cast<double>(k) == Approx(trial_stats(v).trimmed_mean).epsilon(1e-14));
  }
  CHECK(trimmed_indices(std::vector<double>{1, 2}).empty());
  const std::vector<double> with_nan = {kNaN, 3, 1, 2};
  CHECK(trimmed_indices(with_nan) == std::vector<std::size_t>{2, 1});
}
