#include "damprig/analysis/trial_stats.hpp"

#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

using namespace damprig::analysis;

TEST_CASE("trial_stats: drop one max and one min, average the rest") {
  const std::vector<double> v = {4.0, 100.0, 2.0, 3.0, 1.0};
  const auto s = trial_stats(v);
  CHECK(s.n == 5);
  CHECK(s.trimmed);
  CHECK(s.trimmed_mean == 3.0);
  CHECK(s.median == 3.0);
  CHECK(s.mean == 22.0);
  CHECK(s.trimmed_std == Approx(1.0));
  CHECK(s.trimmed_sem == Approx(1.0 / std::sqrt(3.0)));
  const auto two = trial_stats(std::vector<double>{1.0, 3.0});
  CHECK_FALSE(two.trimmed);
  CHECK(two.trimmed_mean == 2.0);
  const auto nan = trial_stats(std::vector<double>{1.0, NAN, 3.0, 2.0});
  CHECK(nan.n == 3);
  CHECK(nan.trimmed_mean == 2.0);
}

TEST_CASE("trial_stats: reduction against the baseline with propagated uncertainty") {
  const auto base = trial_stats(std::vector<double>{9.0, 10.0, 11.0, 10.0, 10.0});
  const auto cond = trial_stats(std::vector<double>{7.0, 7.0, 7.0, 6.0, 8.0});
  const auto r = reduction_vs_baseline(cond, base);
  CHECK(r.percent == Approx(30.0));
  CHECK(cond.trimmed_sem == 0.0);
  // u = 100 (T/T0) sqrt(0 + (u0/T0)^2) with u0 = 0 as well: both trimmed sets are constant.
  CHECK(r.uncertainty_percent == 0.0);
  const auto base2 = trial_stats(std::vector<double>{9.0, 10.0, 11.0, 12.0, 8.0});
  const auto r2 = reduction_vs_baseline(cond, base2);
  const double u0 = 1.0 / std::sqrt(3.0);  // kept {9, 10, 11}: std 1
  CHECK(r2.uncertainty_percent == Approx(100 * 0.7 * u0 / 10.0));
}
