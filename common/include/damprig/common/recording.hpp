#pragma once
// A recording is one trial: samples, the metadata that says what was measured and under
// which condition, and the exact list of samples that were lost. The HDF5 layout that
// stores it is documented in docs/file-format.md.
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "damprig/common/signal_block.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig {

/// Why samples are missing from a recording.
enum class GapCause : std::uint8_t {
  kUnknown = 0,
  kSequenceGap = 1,    ///< network frames missing (sequence numbers jumped)
  kDeviceOverrun = 2,  ///< the device reported its FIFO overflowed
  kHostOverrun = 3,    ///< the host ring was full and the reader had to drop
  kCorrupt = 4,        ///< frames arrived but failed their CRC
  kRestart = 5,        ///< the sensor restarted; its index began again
};
const char* to_string(GapCause cause) noexcept;

/// A run of lost samples: [start_index, start_index + length) in the recording's index.
struct Gap {
  std::int64_t start_index = 0;
  std::int64_t length = 0;
  GapCause cause = GapCause::kUnknown;
  bool operator==(const Gap&) const = default;
};

/// Operating point of the rig during the trial.
struct OperatingPoint {
  double rpm = kNaN;      ///< speed of the shaft named by GearTrain::rpm_shaft, rev/min
  double load_n_m = kNaN;  ///< load torque on the output shaft, N m
  double power_w = kNaN;  ///< transmitted power, W
};

/// The damper fitted to the gear during the trial.
struct DamperConfig {
  std::string kind = "none";   ///< none | equivalent_mass | particles | slug
  std::string material;        ///< bead material, e.g. steel, lead, rubber
  double bead_diameter_m = kNaN;
  double fill_ratio = kNaN;    ///< bead volume / cavity volume, 0..1
  int holes = 0;               ///< number of cavities filled
};

/// What the analysis needs to find gear-mesh orders.
struct GearTrain {
  int pinion_teeth = 0;               ///< teeth of the driving gear; 0 = not known
  int gear_teeth = 0;                 ///< teeth of the driven gear; 0 = not known
  std::string rpm_shaft = "input";    ///< which shaft OperatingPoint::rpm refers to: input | output
  /// Gear-mesh frequency in Hz from the operating point, or NaN when unknown.
  double mesh_frequency_hz(double rpm) const noexcept;
  /// Rotation frequency in Hz of the given shaft ("input"/"output") at the operating point.
  double shaft_frequency_hz(double rpm, const std::string& shaft) const noexcept;
};

/// Which sensor axis points which way on the bearing housing.
struct AxisRoles {
  char horizontal = 'x';
  char vertical = 'y';
  char axial = 'z';
};

/// Everything a recording says about itself apart from the samples.
struct RecordingMeta {
  std::string start_time_utc;        ///< ISO-8601 with microseconds and Z
  std::int64_t start_time_unix_ns = 0;
  std::string rig_id;
  std::string campaign;              ///< campaign name; empty for a lone recording
  std::string condition_id;          ///< groups trials of one condition
  int trial = 0;                     ///< trial index within the condition, from 1
  std::string operator_name;
  std::string notes;
  std::string source;                ///< driver URI or program that produced the samples
  OperatingPoint operating_point;
  DamperConfig damper;
  GearTrain gears;
  AxisRoles axes;
  std::string software_version;
  std::string git_hash;
  std::string config_toml;           ///< the exact scene/rig/campaign text used, for provenance
  std::map<std::string, std::string> extra;  ///< free key/value pairs kept verbatim
};

/// The precision samples were stored at. Samples are float64 in memory either way; a copy of
/// a recording keeps its type, so converting a float64 source does not round it.
enum class SampleType : std::uint8_t { kFloat32, kFloat64 };
const char* to_string(SampleType type) noexcept;

/// One trial, as read from or written to a recording file.
struct Recording {
  RecordingMeta meta;
  SignalBlock data;
  SampleType sample_type = SampleType::kFloat32;  ///< what the source held (float32 for DAQ streams)
  std::vector<Gap> gaps;
  std::int64_t frames_lost() const noexcept;
};

/// Current UTC time as (ISO-8601 string with microseconds, unix ns).
std::pair<std::string, std::int64_t> utc_now();

}  // namespace damprig
