#pragma once
// Shared fixtures: a log sink that fails on unexpected warnings, temporary directories,
// paths to the source tree and the built CLI, and a way to run child processes.
#include <filesystem>
#include <string>
#include <vector>

namespace damprig::test {

/// Installs a sink that records every message and fails the current test on a warning
/// or error unless an ExpectWarnings is alive.
void install_strict_log_sink();
/// Prints and counts warnings logged outside an ExpectWarnings scope from other threads.
int unexpected_warnings_from_other_threads();

/// While alive, warnings are collected instead of failing the test.
class ExpectWarnings {
 public:
  ExpectWarnings();
  ~ExpectWarnings();
  ExpectWarnings(const ExpectWarnings&) = delete;
  ExpectWarnings& operator=(const ExpectWarnings&) = delete;
  const std::vector<std::string>& messages() const;
};

/// A fresh directory under the system temp dir, removed on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "damprig");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// Root of the source tree (for configs/ and tests/data).
std::filesystem::path source_dir();
/// Path of the built `damprig` CLI (from $DAMPRIG_CLI, set by CTest).
std::filesystem::path cli_path();

/// Result of a child process.
struct ProcessResult {
  int exit_code = -1;   ///< exit status, or 128 + signal number
  std::string out;      ///< standard output
  std::string err;      ///< standard error
};
/// Runs argv[0] with the arguments, capturing stdout and stderr. No shell is involved.
ProcessResult run_process(const std::vector<std::string>& argv);
/// The whole file as bytes ("" if it cannot be read).
std::string slurp(const std::filesystem::path& p);
/// Debian's python3 (with numpy/scipy/h5py), never a user-installed interpreter.
std::string system_python();

}  // namespace damprig::test
