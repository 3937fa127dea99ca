#pragma once
#include "cli_support.hpp"

namespace damprig::cli {
void add_version_command(CLI::App& app, GlobalOptions& global);
}  // namespace damprig::cli
