#include "damprig/common/recording.hpp"

#include <chrono>
#include <ctime>

#include <fmt/format.h>

namespace damprig {

const char* to_string(GapCause cause) noexcept {
  switch (cause) {
    case GapCause::kSequenceGap: return "sequence_gap";
    case GapCause::kDeviceOverrun: return "device_overrun";
    case GapCause::kHostOverrun: return "host_overrun";
    case GapCause::kCorrupt: return "corrupt";
    case GapCause::kRestart: return "restart";
    case GapCause::kUnknown: break;
  }
  return "unknown";
}

const char* to_string(SampleType type) noexcept {
  return type == SampleType::kFloat64 ? "float64" : "float32";
}

double GearTrain::mesh_frequency_hz(double rpm) const noexcept {
  const int z = rpm_shaft == "output" ? gear_teeth : pinion_teeth;
  if (z <= 0) return kNaN;
  return z * rpm / 60.0;
}

double GearTrain::shaft_frequency_hz(double rpm, const std::string& shaft) const noexcept {
  if (shaft == rpm_shaft) return rpm / 60.0;
  if (pinion_teeth <= 0 || gear_teeth <= 0) return kNaN;
  // Both shafts share the mesh frequency: f_in * z_pinion = f_out * z_gear.
  const double fm = mesh_frequency_hz(rpm);
  return shaft == "output" ? fm / gear_teeth : fm / pinion_teeth;
}

std::int64_t Recording::frames_lost() const noexcept {
  std::int64_t n = 0;
  for (const auto& g : gaps) n += g.length;
  return n;
}

std::pair<std::string, std::int64_t> utc_now() {
  const auto now = std::chrono::system_clock::now();
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch());
  const std::time_t secs = static_cast<std::time_t>(ns.count() / 1000000000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  const long micros = static_cast<long>((ns.count() % 1000000000) / 1000);
  return {fmt::format("{:04d}-{:02d}-{:02d}T{:02d}:{:02d}:{:02d}.{:06d}Z", tm.tm_year + 1900,
                      tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, micros),
          ns.count()};
}

}  // namespace damprig
