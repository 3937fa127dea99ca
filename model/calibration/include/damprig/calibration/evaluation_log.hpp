#pragma once
// The evaluation log makes a calibration resumable: every finished model run (parameters,
// seed, features, wall time) is appended to a JSON-lines file and flushed at once, so a
// calibration killed at any moment loses at most the runs in flight. The first line is a
// header whose fingerprint (parameters, bounds, features, search settings) must match for a
// resume; a torn last line (killed mid-write) is dropped with a warning.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace damprig::calibration {

/// One finished model run.
struct EvaluationRecord {
  std::int64_t id = 0;           ///< evaluation id, dense from 0 in the order the search asks
  std::vector<double> theta;     ///< parameter values, physical units, fitted order
  std::uint64_t seed = 0;        ///< seed handed to the simulator
  bool ok = true;                ///< false: the run failed (error says why)
  std::string error;             ///< message of the SimulationError, if any
  std::vector<double> features;  ///< simulator output in Simulator::features() order
  double wall_time_s = 0.0;      ///< wall-clock time of the run, s (not used by the fit)
  std::string worker;            ///< "thread 3", "rank 2": where it ran
  int level = 0;  ///< model level of a two-level calibration: 0 cheap (or the only), 1 expensive
};

/// Append-only log file. Thread-safe appends.
class EvaluationLog {
 public:
  /// Opens `path`. With `resume` an existing file is read: its header fingerprint must equal
  /// `fingerprint` (ConfigError otherwise, naming the first differing field) and its records
  /// become available through find(). Without `resume` the file is started afresh.
  /// Throws IoError if the file cannot be read or written.
  EvaluationLog(const std::filesystem::path& path, const std::string& fingerprint, bool resume);

  /// Record `id` from a previous run, or nullptr.
  const EvaluationRecord* find(std::int64_t id) const;
  std::size_t reused_count() const noexcept { return previous_.size(); }
  /// Appends and flushes one record. Throws IoError when the write fails.
  void append(const EvaluationRecord& record);
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  std::filesystem::path path_;
  std::map<std::int64_t, EvaluationRecord> previous_;
  std::ofstream out_;
  std::mutex mutex_;
};

/// JSON text of a record (one line) and back; used by the log and the MPI transport.
std::string record_to_json_line(const EvaluationRecord& record);
/// Throws DataError on malformed text.
EvaluationRecord record_from_json_line(const std::string& line);

}  // namespace damprig::calibration
