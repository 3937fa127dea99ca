#include "test_support.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include <catch2/catch.hpp>

#include "damprig/common/log.hpp"

namespace damprig::test {
namespace {
std::mutex g_mutex;
int g_expect_depth = 0;
std::vector<std::string> g_collected;
std::vector<std::string> g_unexpected;
std::thread::id g_test_thread;
}  // namespace

void install_strict_log_sink() {
  g_test_thread = std::this_thread::get_id();
  set_log_sink([](LogLevel level, std::string_view msg) {
    if (level < LogLevel::kWarning) return;
    std::unique_lock lock(g_mutex);
    if (g_expect_depth > 0) {
      g_collected.emplace_back(msg);
      return;
    }
    if (std::this_thread::get_id() == g_test_thread) {
      lock.unlock();
      FAIL_CHECK("unexpected library warning: " << std::string(msg));
    } else {
      // Catch2 v2 assertions are not thread-safe: keep it for the end of the run.
      g_unexpected.emplace_back(msg);
    }
  });
}

int unexpected_warnings_from_other_threads() {
  std::lock_guard lock(g_mutex);
  for (const auto& m : g_unexpected) std::fprintf(stderr, "unexpected library warning: %s\n", m.c_str());
  return static_cast<int>(g_unexpected.size());
}

ExpectWarnings::ExpectWarnings() {
  std::lock_guard lock(g_mutex);
  if (g_expect_depth++ == 0) g_collected.clear();
}
ExpectWarnings::~ExpectWarnings() {
  std::lock_guard lock(g_mutex);
  --g_expect_depth;
}
const std::vector<std::string>& ExpectWarnings::messages() const { return g_collected; }

TempDir::TempDir(const std::string& tag) {
  std::random_device rd;
  const auto base = std::filesystem::temp_directory_path();
  for (int attempt = 0; attempt < 100; ++attempt) {
    auto p = base / (tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    if (std::filesystem::create_directory(p)) {
      path_ = p;
      return;
    }
  }
  throw std::runtime_error("cannot create a temporary directory");
}
TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::filesystem::path source_dir() { return DAMPRIG_SOURCE_DIR; }

std::filesystem::path cli_path() {
  if (const char* p = std::getenv("DAMPRIG_CLI")) return p;
  return std::filesystem::path(DAMPRIG_BINARY_DIR) / "apps" / "damprig";
}

std::string system_python() {
  return std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

ProcessResult run_process(const std::vector<std::string>& argv) {
  TempDir dir("damprig-proc");
  const auto out_path = dir / "out";
  const auto err_path = dir / "err";
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    std::FILE* o = std::freopen(out_path.c_str(), "w", stdout);
    std::FILE* e = std::freopen(err_path.c_str(), "w", stderr);
    (void)o;
    (void)e;
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    std::_Exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ProcessResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out_path);
  r.err = slurp(err_path);
  return r;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace damprig::test
