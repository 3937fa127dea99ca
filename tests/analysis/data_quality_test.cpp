#include "damprig/analysis/data_quality.hpp"

#include <cmath>
#include <limits>

#include <catch2/catch.hpp>

using namespace damprig;
using namespace damprig::analysis;

TEST_CASE("data_quality: NaN, Inf, clipped runs and gaps are found per channel") {
  Recording rec;
  auto ch = triaxial_channels();
  ch[0].full_scale = 50.0;
  rec.data = SignalBlock(ch, 1000, 5120, 100);
  auto x = rec.data.channel(0);
  x[10] = std::numeric_limits<double>::quiet_NaN();
  x[20] = std::numeric_limits<double>::infinity();
  for (int i = 30; i < 35; ++i) x[static_cast<std::size_t>(i)] = 50.0;  // clipped run of 5
  x[40] = -50.0;                                                        // lone sample: not a run
  rec.gaps.push_back({100 + 500, 7, GapCause::kSequenceGap});           // recording index
  const auto q = scan_channel(rec, 0, QualitySpec{});
  CHECK(q.n_nan == 1);
  CHECK(q.n_inf == 1);
  CHECK(q.n_clipped == 5);
  CHECK(q.n_clipped_runs == 1);
  CHECK(q.n_gap == 7);
  REQUIRE(q.bad.size() == 4);
  CHECK(q.bad[3].begin == 500);
  CHECK(q.bad[3].end == 507);
  // Channel 1 has no full scale: clipping is not judged, gaps still apply.
  const auto q1 = scan_channel(rec, 1, QualitySpec{});
  CHECK(q1.n_clipped == 0);
  CHECK(q1.n_gap == 7);

  std::vector<double> y(x.begin(), x.end());
  bridge_bad_samples(y, q.bad);
  for (double v : y) CHECK(std::isfinite(v));
  CHECK(y[10] == 0.0);  // between two zero neighbours

  const auto w = widen_and_merge(q.bad, 10, 1000);
  CHECK(w.front().begin == 0);
  CHECK(w.front().end == 45);  // NaN..clip merged
}
