#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "damprig/common/version.hpp"

namespace damprig::cli {
namespace {

void add_version_command(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand("version", "Print the damprig version and git hash");
  cmd->callback([&global] {
    if (global.json) {
      fmt::print("{}\n", nlohmann::json{{"version", kVersion}, {"git_hash", kGitHash}}.dump());
    } else {
      fmt::print("damprig {} ({})\n", kVersion, kGitHash);
    }
  });
}

}  // namespace
DAMPRIG_COMMAND("zz-version", add_version_command);
}  // namespace damprig::cli
