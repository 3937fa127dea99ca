#include "damprig/report/report_png.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"

extern char** environ;

namespace damprig::report {

namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The renderer's folder: the option, else $DAMPRIG_WEB_DIR, else the one installed beside the
// running executable (P/bin/damprig: P/share/damprig/web). Only an executable inside the build
// tree (the CLI, a test) without one falls back on the source tree's web/, so an installed CLI
// never reads the tree it was built from.
std::filesystem::path web_dir(const PngOptions& o) {
  namespace fs = std::filesystem;
  if (!o.web_dir.empty()) return o.web_dir;
  if (const char* e = std::getenv("DAMPRIG_WEB_DIR"); e && *e) return e;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return DAMPRIG_WEB_DIR_DEFAULT;
  const fs::path installed = (exe.parent_path() / DAMPRIG_INSTALLED_WEB_DIR).lexically_normal();
  if (fs::exists(installed / "render_png.mjs", ec)) return installed;
  const fs::path from_build = exe.lexically_relative(DAMPRIG_BUILD_DIR);
  if (!from_build.empty() && *from_build.begin() != "..") return DAMPRIG_WEB_DIR_DEFAULT;
  return installed;
}

}  // namespace

std::vector<std::filesystem::path> render_report_pngs(const std::filesystem::path& html,
                                                      const std::filesystem::path& out_dir,
                                                      const PngOptions& o) {
  namespace fs = std::filesystem;
  const fs::path web = web_dir(o);
  const fs::path script = web / "render_png.mjs";
  if (!fs::exists(script)) {
    throw IoError(
        fmt::format("--{}: renderer {} not found (set DAMPRIG_WEB_DIR to the web/ "
                    "folder of the damprig sources)",
                    o.format, script.string()));
  }
  if (!fs::exists(web / "node_modules" / "playwright-core")) {
    throw IoError(fmt::format("--{}: {} is missing; run scripts/setup.sh (npm ci in web/)",
                              o.format, (web / "node_modules" / "playwright-core").string()));
  }
  if (!fs::exists(o.chromium)) {
    throw IoError(
        fmt::format("--{}: Chromium not found at {} (apt-get install chromium)", o.format,
                    o.chromium));
  }
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw IoError(fmt::format("{}: cannot create: {}", out_dir.string(), ec.message()));

  const fs::path log_out = out_dir / (".render_" + o.format + ".stdout");
  const fs::path log_err = out_dir / (".render_" + o.format + ".stderr");
  std::vector<std::string> args = {o.node,       script.string(),
                                   "--html",     fs::absolute(html).string(),
                                   "--out",      fs::absolute(out_dir).string(),
                                   "--width",    std::to_string(o.width_px),
                                   "--height",   std::to_string(o.height_px),
                                   "--scale",    fmt::format("{:g}", o.device_scale),
                                   "--chromium", o.chromium,
                                   "--timeout",  fmt::format("{:g}", o.timeout_s),
                                   "--format",   o.format};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, log_out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, log_err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, o.node.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    throw IoError(fmt::format("--{}: cannot run {}: {} (apt-get install nodejs)", o.format, o.node,
                              std::strerror(rc)));
  }
  // The script keeps its own per-step timeouts; this bound catches a hung browser.
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(1000 * (o.timeout_s + 30)));
  int status = 0;
  for (;;) {
    const pid_t w = waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) throw IoError(fmt::format("--{}: lost the renderer process", o.format));
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      throw IoError(fmt::format("--{}: renderer timed out after {:g} s", o.format, o.timeout_s + 30));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const std::string out = slurp(log_out), err = slurp(log_err);
  fs::remove(log_out, ec);
  fs::remove(log_err, ec);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw IoError(fmt::format("--{}: rendering {} failed (status {}): {}", o.format, html.string(),
                              WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status),
                              err.empty() ? out : err));
  }
  std::vector<fs::path> files;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("wrote ", 0) == 0) files.emplace_back(line.substr(6));
  }
  return files;
}

}  // namespace damprig::report
