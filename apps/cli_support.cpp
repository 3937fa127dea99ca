#include "cli_support.hpp"

#include <unistd.h>

namespace damprig::cli {

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

}  // namespace damprig::cli
