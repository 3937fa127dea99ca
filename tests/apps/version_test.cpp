#include <catch2/catch.hpp>

#include "test_support.hpp"

using namespace damprig::test;

TEST_CASE("cli: version and exit codes", "[cli]") {
  auto r = run_process({cli_path().string(), "--json", "version"});
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("\"version\"") != std::string::npos);
  auto bad = run_process({cli_path().string(), "no-such-command"});
  CHECK(bad.exit_code == 2);
}
