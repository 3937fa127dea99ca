#pragma once
// Libraries never print. They report through one replaceable sink; the CLI installs one
// that writes to stderr, tests install one that fails on any unexpected warning.
#include <functional>
#include <string_view>

namespace damprig {

enum class LogLevel { kDebug, kInfo, kWarning, kError };

/// The sink receives every message at or above the threshold set with set_log_level().
using LogSink = std::function<void(LogLevel, std::string_view)>;

/// Replaces the process-wide sink and returns the previous one. Thread-safe.
LogSink set_log_sink(LogSink sink);
void set_log_level(LogLevel threshold);
/// Sends one message to the sink. Thread-safe; cheap when below the threshold.
void log(LogLevel level, std::string_view message);

inline void log_info(std::string_view m) { log(LogLevel::kInfo, m); }
inline void log_warning(std::string_view m) { log(LogLevel::kWarning, m); }

}  // namespace damprig
