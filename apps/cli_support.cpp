#include "cli_support.hpp"

#include <unistd.h>

#include <filesystem>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/thread_pool.hpp"

namespace damprig::cli {

std::vector<CommandEntry>& command_registry() {
  static std::vector<CommandEntry> registry;
  return registry;
}

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

int use_threads(int requested) {
  ThreadPool::set_threads(requested > 0 ? static_cast<std::size_t>(requested) : 0);
  return static_cast<int>(ThreadPool::shared().size());
}

CLI::Validator existing_input(bool directories) {
  return CLI::Validator(
      [directories](std::string& path) -> std::string {
        std::error_code ec;
        const auto st = std::filesystem::status(path, ec);
        if (!std::filesystem::exists(st)) throw IoError(fmt::format("{}: no such file", path));
        if (std::filesystem::is_directory(st) && !directories) {
          throw IoError(fmt::format("{}: is a folder, not a file", path));
        }
        return {};
      },
      directories ? "PATH" : "FILE");
}

}  // namespace damprig::cli
