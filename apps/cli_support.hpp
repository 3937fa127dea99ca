#pragma once
// Options shared by every subcommand, and the registry through which each cmd_<name>.cpp
// adds its subcommand: a new command is one new file, with no edit elsewhere.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace damprig::cli {

/// Global flags, parsed before any subcommand runs.
struct GlobalOptions {
  bool json = false;   ///< machine-readable output on stdout
  bool quiet = false;  ///< no progress, no informational messages
  int verbosity = 0;   ///< -v: info, -vv: debug
};

/// A function that adds one subcommand (and its callback) to the app.
using CommandAdder = void (*)(CLI::App& app, GlobalOptions& global);

/// Every registered command, in the order listed by --help (sorted by the given key).
struct CommandEntry {
  std::string sort_key;
  CommandAdder add;
};
std::vector<CommandEntry>& command_registry();

/// Static registration helper used by DAMPRIG_COMMAND.
struct CommandRegistration {
  CommandRegistration(const char* sort_key, CommandAdder add) {
    command_registry().push_back({sort_key, add});
  }
};

/// True if stderr is a terminal (progress bars are drawn only then).
bool stderr_is_terminal();

/// Sizes the process-wide thread pool from a command's --threads (0 = DAMPRIG_THREADS if
/// set, else all cores) and returns the threads it has.
int use_threads(int requested);

/// Check of an input path: a missing one is the I/O error "<path>: no such file" (exit 4, as
/// every reader reports it), not a command-line error. `directories` also accepts a folder.
CLI::Validator existing_input(bool directories = false);

}  // namespace damprig::cli

/// Registers `adder` (a CommandAdder) as a subcommand; `key` orders --help.
#define DAMPRIG_COMMAND(key, adder) \
  static const ::damprig::cli::CommandRegistration damprig_command_##adder { key, adder }
