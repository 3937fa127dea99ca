#include "damprig/common/signal_block.hpp"

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"

using namespace damprig;

TEST_CASE("signal block time base comes from the integer index", "[signal]") {
  SignalBlock b(triaxial_channels("S1"), 10, 5120.0, 5120LL * 3600 * 24);
  // One day in, the time of a sample is still exact (no accumulated dt).
  CHECK(b.time_s(0) == 86400.0);
  CHECK(b.time_s(5) == (5120.0 * 86400.0 + 5.0) / 5120.0);
  CHECK(b.find_axis('y') == 1);
  CHECK(b.find_axis('q') == -1);
  CHECK(b.info(2).name == "acc_z");
}

TEST_CASE("append, slice and resize keep channel data", "[signal]") {
  SignalBlock a(triaxial_channels(), 3, 100.0);
  for (std::size_t c = 0; c < 3; ++c)
    for (std::size_t i = 0; i < 3; ++i) a.channel(c)[i] = 10.0 * c + i;
  SignalBlock b = a;
  a.append(b);
  REQUIRE(a.n_samples() == 6);
  CHECK(a.channel(2)[4] == 21.0);
  auto s = a.slice(2, 3);
  CHECK(s.first_sample_index() == 2);
  CHECK(s.channel(1)[0] == 12.0);
  CHECK(s.channel(1)[1] == 10.0);
  SignalBlock other(triaxial_channels(), 3, 200.0);
  CHECK_THROWS_AS(a.append(other), DataError);
  CHECK_THROWS_AS(SignalBlock(triaxial_channels(), 3, 0.0), DataError);
}
