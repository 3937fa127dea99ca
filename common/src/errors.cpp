#include "damprig/common/errors.hpp"
#include "damprig/common/status.hpp"

#include <cstdio>
#include <cstdlib>

namespace damprig::detail {

void check_failed(const char* expr, const char* file, int line, const char* msg) {
  std::fprintf(stderr, "damprig: internal invariant failed at %s:%d: %s (%s)\n", file, line, msg,
               expr);
  std::abort();
}

}  // namespace damprig::detail

namespace damprig {

void throw_if_error(const Status& s) {
  if (!s.ok()) throw SimulationError(s.message());
}

}  // namespace damprig
