#include "damprig/common/log.hpp"

#include <atomic>
#include <mutex>

namespace damprig {
namespace {
std::mutex& sink_mutex() {
  static std::mutex m;
  return m;
}
LogSink& sink_ref() {
  static LogSink s;  // empty: messages are dropped until a sink is installed
  return s;
}
std::atomic<int> g_threshold{static_cast<int>(LogLevel::kInfo)};
}  // namespace

LogSink set_log_sink(LogSink sink) {
  std::lock_guard lock(sink_mutex());
  LogSink old = std::move(sink_ref());
  sink_ref() = std::move(sink);
  return old;
}

void set_log_level(LogLevel threshold) { g_threshold = static_cast<int>(threshold); }

void log(LogLevel level, std::string_view message) {
  if (static_cast<int>(level) < g_threshold.load(std::memory_order_relaxed)) return;
  std::lock_guard lock(sink_mutex());
  if (sink_ref()) sink_ref()(level, message);
}

}  // namespace damprig
