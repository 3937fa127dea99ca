#pragma once
// Turns network frames, which may arrive lost, duplicated, reordered or from a sensor that
// restarted, into an ordered stream of samples and exact gap records in the recording's
// own index. The device's first-sample index is authoritative; samples are never shifted.
#include <cstdint>
#include <deque>
#include <map>
#include <vector>

#include "damprig/acquisition/sensor_frame.hpp"
#include "damprig/common/recording.hpp"

namespace damprig::acquisition {

/// One output of the tracker, in recording order.
struct TrackedEvent {
  bool is_gap = false;
  std::int64_t index = 0;   ///< recording index of the first sample (or first missing one)
  std::int64_t length = 0;  ///< frames
  GapCause cause = GapCause::kUnknown;
  SensorFrame frame;  ///< the data, when !is_gap
  /// Host arrival time (as passed to push) of the message that carried the data, also for
  /// a message held back for reordering.
  std::int64_t host_mono_ns = 0;
};

/// Counters since construction.
struct TrackerCounters {
  std::int64_t frames_in = 0;    ///< data messages accepted
  std::int64_t duplicates = 0;   ///< messages dropped because their samples were already out
  std::int64_t reordered = 0;    ///< messages that arrived after a later one and were put back
  std::int64_t gaps = 0;         ///< gap records emitted
  std::int64_t frames_lost = 0;  ///< samples covered by gap records
  std::int64_t restarts = 0;     ///< sensor index restarts detected
};

/// Reorders within a window of `window_messages` held messages; a hole still open when
/// the window is full becomes a gap. A restart (the device index goes back to
/// an index already passed in a message not seen before: sequence number, index and device
/// time are compared, so sensors should send their clock) re-bases it; the
/// length of the restart gap is estimated from host arrival times (the only clock left)
/// and the gap is marked GapCause::kRestart; it is recorded even with length 0.
class SequenceTracker {
 public:
  explicit SequenceTracker(std::size_t window_messages = 8) : window_(window_messages) {}

  /// Feeds one data message that arrived at `host_mono_ns`; appends events to `out`.
  void push(SensorFrame frame, std::int64_t host_mono_ns, std::vector<TrackedEvent>& out);
  /// Emits everything still held (end of stream), declaring the holes between as gaps.
  void flush(std::vector<TrackedEvent>& out);

  const TrackerCounters& counters() const noexcept { return counters_; }
  /// Recording index of the next sample expected.
  std::int64_t expected() const noexcept { return expected_; }

 private:
  void emit(SensorFrame&& frame, std::int64_t index, std::int64_t host_ns,
            std::vector<TrackedEvent>& out);
  void gap(std::int64_t index, std::int64_t length, GapCause cause, std::vector<TrackedEvent>& out);
  // Emits held messages in order; a hole becomes a gap once the window is full, or at once
  // when `force` (end of stream).
  void drain(std::vector<TrackedEvent>& out, bool force = false);

  std::size_t window_;
  bool started_ = false;
  std::int64_t offset_ = 0;    // recording index = device index + offset_
  std::int64_t expected_ = 0;  // next recording index to emit
  std::int64_t last_host_ns_ = 0;
  double rate_hz_ = 0.0;
  struct Held {
    SensorFrame frame;
    std::int64_t host_ns;  // arrival
  };
  std::map<std::int64_t, Held> held_;  // by recording index
  struct Seen {
    std::uint32_t seq;
    std::int64_t index;
    std::int64_t device_time_ns;
  };
  std::deque<Seen> recent_;  // the last messages accepted, to tell duplicates from restarts
  TrackerCounters counters_;
};

}  // namespace damprig::acquisition
