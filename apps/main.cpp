// damprig: gear test rigs with particle dampers — record, analyse, simulate, calibrate.
#include <algorithm>
#include <cstdio>
#include <exception>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "cli_support.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"

int main(int argc, char** argv) {
  using namespace damprig;
  CLI::App app{"damprig — gear test rigs with particle dampers", "damprig"};
  app.require_subcommand(1);
  cli::GlobalOptions global;
  app.add_flag("--json", global.json, "Machine-readable JSON on stdout");
  app.add_flag("-q,--quiet", global.quiet, "No progress bars or informational messages");
  app.add_flag("-v,--verbose", global.verbosity, "More messages (-vv for debug)");
  app.footer(
      "Exit codes: 0 ok, 1 internal error, 2 usage, 3 config, 4 file I/O, 5 bad data,\n"
      "6 device, 7 simulation diverged, 130 interrupted. See docs/cli.md.");

  auto& commands = cli::command_registry();
  std::sort(commands.begin(), commands.end(),
            [](const auto& a, const auto& b) { return a.sort_key < b.sort_key; });
  for (const auto& c : commands) c.add(app, global);

  // The sink is installed before parsing so that callbacks can log.
  set_log_sink([&global](LogLevel level, std::string_view msg) {
    if (global.quiet && level < LogLevel::kWarning) return;
    const char* tag = level >= LogLevel::kError     ? "error: "
                      : level >= LogLevel::kWarning ? "warning: "
                                                    : "";
    std::fprintf(stderr, "damprig: %s%.*s\n", tag, static_cast<int>(msg.size()), msg.data());
  });
  // The level must be set after the flags are parsed but before any subcommand runs.
  app.parse_complete_callback([&global] {
    set_log_level(global.verbosity >= 2   ? LogLevel::kDebug
                  : global.verbosity == 1 ? LogLevel::kInfo
                                          : LogLevel::kWarning);
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : static_cast<int>(ExitCode::kUsage);
  } catch (const Error& e) {
    std::fprintf(stderr, "damprig: %s\n", e.what());
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "damprig: internal error: %s\n", e.what());
    return static_cast<int>(ExitCode::kFailure);
  }
  return 0;
}
