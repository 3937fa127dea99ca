#pragma once
// Options shared by every subcommand, and the small helpers the commands use to print.
#include <string>

#include <CLI/CLI.hpp>

namespace damprig::cli {

/// Global flags, parsed before any subcommand runs.
struct GlobalOptions {
  bool json = false;    ///< machine-readable output on stdout
  bool quiet = false;   ///< no progress, no informational messages
  int verbosity = 0;    ///< -v: info, -vv: debug
};

/// Every subcommand registers itself through one of these, declared in commands.hpp.
using CommandAdder = void (*)(CLI::App& app, GlobalOptions& global);

/// True if stderr is a terminal (progress bars are drawn only then).
bool stderr_is_terminal();

}  // namespace damprig::cli
