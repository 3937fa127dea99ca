#include "damprig/common/driver.hpp"

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"

using namespace damprig;
using Catch::Matchers::Contains;

TEST_CASE("source URIs parse into scheme, target and query", "[driver]") {
  auto u = Uri::parse("udp://127.0.0.1:9000?channels=3&rate_hz=5120");
  CHECK(u.scheme == "udp");
  CHECK(u.target == "127.0.0.1:9000");
  CHECK(u.number("rate_hz", 0) == 5120.0);
  CHECK(u.get("missing", "dflt") == "dflt");
  CHECK_NOTHROW(u.check_keys({"channels", "rate_hz"}));
  CHECK_THROWS_WITH(u.check_keys({"channel", "rate_hz"}), Contains("did you mean 'channel'?"));
  CHECK(Uri::parse("siggen://").target.empty());
  CHECK_THROWS_AS(Uri::parse("no-scheme"), ConfigError);
  CHECK_THROWS_AS(Uri::parse("siggen://?rpm"), ConfigError);
  CHECK_THROWS_WITH(Uri::parse("siggen://?rpm=fast").number("rpm", 0), Contains("not a number"));
  // A repeated key overwrote the first silently: `set` collects, any other key is refused.
  CHECK(Uri::parse("rig://s.toml?set=a=1&set=b.c[0]=2").get("set", "") == "a=1;b.c[0]=2");
  CHECK_THROWS_WITH(Uri::parse("siggen://?rpm=600&rpm=800"),
                    Contains("query key 'rpm' is given twice (600 and 800)"));
}

namespace {
class NullDriver final : public Driver {
 public:
  StreamDescriptor describe() const override { return {}; }
  void start() override {}
  void stop() noexcept override {}
  ReadResult read(SignalBlock&, std::chrono::milliseconds) override { return {}; }
};
}  // namespace

TEST_CASE("the driver registry opens by scheme and lists what it knows", "[driver]") {
  DriverRegistry reg;
  reg.add("null", "does nothing", [](const Uri&) { return std::make_unique<NullDriver>(); });
  CHECK(reg.open("null://x") != nullptr);
  CHECK_THROWS_WITH(reg.open("nope://x"), Contains("known: null://"));
  CHECK_THROWS_AS(reg.add("null", "again", nullptr), ConfigError);
  REQUIRE(reg.schemes().size() == 1);
  CHECK(reg.schemes()[0].first == "null");
  ReadResult r;
  r.gaps = {{0, 5, GapCause::kSequenceGap}, {10, 7, GapCause::kHostOverrun}};
  CHECK(r.lost() == 12);
}
