// damprig: gear test rigs with particle dampers — record, analyse, simulate, calibrate.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "cli_support.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/version.hpp"

namespace {

// Levenshtein distance, for "did you mean" on a misspelt subcommand.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0u : 1u)});
      diag = up;
    }
  }
  return row[b.size()];
}

bool is_report_path(const std::string& s) {
  const auto ext = std::filesystem::path(s).extension().string();
  return ext == ".json" || ext == ".csv" || ext == ".html" || ext == ".htm" || ext == ".txt";
}

// Checks the words before CLI11 sees them: `--json` is a flag (JSON on stdout), so a report
// path after it that does not exist yet was meant as an output and would otherwise be read
// as an input; a first word that is no subcommand gets the nearest names.
int precheck(const CLI::App& app, int argc, char** argv) {
  std::vector<std::string> names;
  for (const auto* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    names.push_back(sub->get_name());
  bool seen_command = false;
  // Commands whose positional arguments are all inputs: a report path there is never meant as
  // one when it does not exist (convert's second positional is its output).
  bool inputs_only = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (!seen_command && !a.empty() && a[0] != '-') {
      seen_command = true;
      inputs_only = a == "analyze" || a == "report" || a == "info";
      if (std::find(names.begin(), names.end(), a) != names.end()) continue;
      std::vector<std::string> near;
      for (const auto& n : names) {
        if (edit_distance(a, n) <= 2 || (a.size() >= 3 && n.rfind(a, 0) == 0)) near.push_back(n);
      }
      std::fprintf(stderr, "damprig: '%s' is not a command%s%s (damprig help lists them)\n",
                   a.c_str(), near.empty() ? "" : "; did you mean ",
                   near.empty() ? "" : fmt::format("'{}'", fmt::join(near, "' or '")).c_str());
      return static_cast<int>(damprig::ExitCode::kUsage);
    }
    if (inputs_only && a == "--json" && i + 1 < argc && is_report_path(argv[i + 1])) {
      std::error_code ec;
      if (!std::filesystem::exists(argv[i + 1], ec)) {
        std::fprintf(stderr,
                     "damprig: --json prints JSON on stdout and takes no file; write '%s' with "
                     "-o %s\n",
                     argv[i + 1], argv[i + 1]);
        return static_cast<int>(damprig::ExitCode::kUsage);
      }
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace damprig;
  acquisition::prepare_hdf5_for_process();
  CLI::App app{"damprig — gear test rigs with particle dampers", "damprig"};
  app.require_subcommand(1);
  // Global flags are accepted after the subcommand too (`damprig info f.h5 --json`).
  app.fallthrough();
  cli::GlobalOptions global;
  app.add_flag("--json", global.json, "Machine-readable JSON on stdout");
  app.add_flag("-q,--quiet", global.quiet, "No progress bars or informational messages");
  app.add_flag("-v,--verbose", global.verbosity, "More messages (-vv for debug)");
  app.set_version_flag("--version", std::string("damprig ") + kVersion + " (" + kGitHash + ")");
  app.footer(
      "Exit codes: 0 ok, 1 internal error, 2 usage, 3 config, 4 file I/O, 5 bad data,\n"
      "6 device, 7 simulation diverged, 130 interrupted. See docs/cli.md.");

  auto& commands = cli::command_registry();
  std::sort(commands.begin(), commands.end(),
            [](const auto& a, const auto& b) { return a.sort_key < b.sort_key; });
  for (const auto& c : commands) c.add(app, global);
  // `damprig help [CMD]` prints the same text as --help.
  std::string help_topic;
  auto* help = app.add_subcommand("help", "Show the commands, or one command's options");
  help->add_option("command", help_topic, "A command name");
  help->callback([&app, &help_topic] {
    if (help_topic.empty()) {
      fmt::print("{}", app.help());
      return;
    }
    for (const auto* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      if (sub->get_name() == help_topic) {
        fmt::print("{}", sub->help());
        return;
      }
    }
    throw Error(fmt::format("help {}: no such command", help_topic), ExitCode::kUsage);
  });
  if (const int rc = precheck(app, argc, argv); rc != 0) return rc;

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
