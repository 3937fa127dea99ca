#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <cstdlib>

#include "test_support.hpp"

int main(int argc, char* argv[]) {
  // CTest runs one test process per core: each one, and the CLI runs it starts, uses one
  // thread of the shared pool unless a test asks for more (DAMPRIG_THREADS set outside wins).
  ::setenv("DAMPRIG_THREADS", "1", 0);
  // Any library warning that a test did not expect fails the run.
  damprig::test::install_strict_log_sink();
  const int failed = Catch::Session().run(argc, argv);
  return failed != 0 ? failed : (damprig::test::unexpected_warnings_from_other_threads() ? 1 : 0);
}
