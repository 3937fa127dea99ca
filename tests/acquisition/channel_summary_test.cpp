#include "damprig/acquisition/channel_summary.hpp"

#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

#include "damprig/common/recording.hpp"

using namespace damprig;
using namespace damprig::acquisition;

TEST_CASE("channel summary of a sine, with NaN and Inf left out", "[acquisition]") {
  ChannelInfo ci;
  ci.name = "s";
  SignalBlock b({ci}, 5120 + 3, 5120.0);
  auto x = b.channel(0);
  for (std::size_t i = 0; i < 5120; ++i) {
    x[i] = 2.0 * std::sin(2 * std::numbers::pi * 50.0 * static_cast<double>(i) / 5120.0);
  }
  x[5120] = kNaN;
  x[5121] = kNaN;
  x[5122] = std::numeric_limits<double>::infinity();
  const auto s = summarize(b).at(0);
  CHECK(s.n_samples == 5123);
  CHECK(s.nan_count == 2);
  CHECK(s.inf_count == 1);
  // 50 whole periods: RMS is exactly A/sqrt(2) up to summation rounding (~1e-15).
  CHECK(s.rms == Approx(2.0 / std::sqrt(2.0)).epsilon(1e-12));
  CHECK(s.peak == Approx(2.0).epsilon(1e-12));
  CHECK(s.mean == Approx(0.0).margin(1e-12));
  CHECK(s.min == Approx(-2.0).epsilon(1e-12));
}

TEST_CASE("channel summary of no finite sample is NaN", "[acquisition]") {
  ChannelAccumulator acc;
  acc.add(kNaN);
  const auto s = acc.summary();
  CHECK(s.nan_count == 1);
  CHECK(std::isnan(s.rms));
  CHECK(std::isnan(s.peak));
}
