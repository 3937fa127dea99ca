#pragma once
// Error policy: user input (configs, files, devices) is checked at setup and reported by
// throwing one of the types below; programmer errors trip DAMPRIG_CHECK, which aborts with
// file:line. Hot paths (filter, process, step) never throw. Only main() and tests catch.
#include <stdexcept>
#include <string>

namespace damprig {

/// Process exit codes, documented in docs/cli.md. main() maps each error type to one.
enum class ExitCode : int {
  kOk = 0,
  kFailure = 1,      ///< unexpected internal error
  kUsage = 2,        ///< bad command line
  kConfig = 3,       ///< bad configuration file or override
  kIo = 4,           ///< file missing, unreadable, truncated, corrupt, or not writable
  kData = 5,         ///< input data that cannot be analysed faithfully (NaN, mismatch, ...)
  kDevice = 6,       ///< a driver could not open, or lost its device
  kSimulation = 7,   ///< a model run diverged or broke an invariant it is policed for
  kInterrupted = 130 ///< stopped by SIGINT/SIGTERM after a clean close
};

/// Base of every error damprig reports to a user. The message is complete on its own:
/// it names the file, location, key and the allowed range where those apply.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what, ExitCode code = ExitCode::kFailure)
      : std::runtime_error(what), code_(code) {}
  ExitCode code() const noexcept { return code_; }

 private:
  ExitCode code_;
};

/// A configuration file or `--set` override is malformed, has an unknown key, a wrong
/// type or a value out of range.
class ConfigError : public Error {
 public:
  explicit ConfigError(const std::string& what) : Error(what, ExitCode::kConfig) {}
};

/// A file cannot be opened, read or written, or its structure is corrupt or truncated.
class IoError : public Error {
 public:
  explicit IoError(const std::string& what) : Error(what, ExitCode::kIo) {}
};

/// Input samples that cannot be analysed faithfully: non-finite values where they are
/// refused, mismatched rates or channel counts, too short a record for the profile.
class DataError : public Error {
 public:
  explicit DataError(const std::string& what) : Error(what, ExitCode::kData) {}
};

/// A driver cannot open or keep its device.
class DeviceError : public Error {
 public:
  explicit DeviceError(const std::string& what) : Error(what, ExitCode::kDevice) {}
};

/// A model run stopped by its divergence policy (NaN, energy growth, overlap limit, ...).
class SimulationError : public Error {
 public:
  explicit SimulationError(const std::string& what) : Error(what, ExitCode::kSimulation) {}
};

namespace detail {
[[noreturn]] void check_failed(const char* expr, const char* file, int line, const char* msg);
}  // namespace detail

}  // namespace damprig

/// Always-on invariant check for programmer errors (never for user input).
#define DAMPRIG_CHECK(cond, msg)                                                 \
  do {                                                                           \
    if (!(cond)) ::damprig::detail::check_failed(#cond, __FILE__, __LINE__, msg); \
  } while (0)
