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

TEST_CASE("block-wise accumulation equals sample-wise, bit for bit, NaN and Inf included",
          "[acquisition]") {
  std::vector<double> x(3000);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = std::sin(0.37 * static_cast<double>(i)) * (1.0 + 1e-3 * static_cast<double>(i));
  }
  x[1000] = kNaN;
  x[2500] = -std::numeric_limits<double>::infinity();
  ChannelAccumulator by_block, by_sample;
  // Blocks of 0, 1, 7, 512 ... samples; some hold a NaN or Inf, most do not.
  std::size_t pos = 0;
  for (std::size_t n : {0, 1, 7, 512, 480, 1000, 0, 999, 1}) {
    by_block.add(std::span<const double>(x.data() + pos, n));
    pos += n;
  }
  REQUIRE(pos == x.size());
  for (double v : x) by_sample.add(v);
  const auto a = by_block.summary(), b = by_sample.summary();
  CHECK(a.n_samples == b.n_samples);
  CHECK(a.nan_count == 1);
  CHECK(a.inf_count == 1);
  CHECK(a.min == b.min);
  CHECK(a.max == b.max);
  CHECK(a.mean == b.mean);
  CHECK(a.rms == b.rms);
  CHECK(a.peak == b.peak);
}
