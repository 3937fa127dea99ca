#pragma once
// The network tri-axial sensor: a receiver driver (`udp://host:port`) and an emulator that
// streams generated or recorded samples with injected loss, duplication, reordering,
// jitter and restarts, for tests and for people without hardware (`damprig sensor-sim`).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "damprig/acquisition/sensor_frame.hpp"
#include "damprig/common/driver.hpp"

namespace damprig::acquisition {

/// Opens `udp://HOST:PORT?channels=3&rate_hz=5120&scale=1&window=8&queue_s=30`.
/// Binds to 127.0.0.1 unless HOST says otherwise (0.0.0.0 to listen on every interface).
/// Integer formats are scaled by the descriptor message's per-channel `scale` (or the
/// URI's `scale`). Throws DeviceError if the socket cannot be bound.
std::unique_ptr<Driver> open_udp_driver(const Uri& uri);

/// Faults the emulator injects, each drawn per message from a seeded generator.
struct FaultPlan {
  double loss = 0.0;       ///< probability that a message is not sent
  double duplicate = 0.0;  ///< probability that a message is sent twice
  double reorder = 0.0;    ///< probability that a message swaps places with the next one
  double jitter_s = 0.0;   ///< uniform extra delay in [0, jitter_s] before a send (paced mode)
  std::int64_t restart_after_messages = -1;  ///< restart the device index after N messages
  std::uint64_t seed = 1;
};

/// Emulator settings.
struct EmulatorConfig {
  std::string host = "127.0.0.1";
  int port = 0;
  std::uint32_t stream_id = 1;
  std::uint16_t frames_per_message = 100;  ///< 100 float32 x 3 fits a 1472-byte datagram
  SampleFormat format = SampleFormat::kFloat32;
  double counts_per_unit = 1.0;       ///< integer formats: counts per m/s^2
  bool paced = false;                 ///< send in real time instead of as fast as possible
  double descriptor_period_s = 10.0;  ///< resend the descriptor this often
  FaultPlan faults;
};

/// What the emulator did, so that a test can predict the receiver's gap table exactly.
struct EmulatorReport {
  std::int64_t messages = 0;  ///< data messages produced (before faults)
  std::int64_t frames = 0;    ///< frames produced
  std::int64_t sent = 0;      ///< datagrams sent (data, including duplicates)
  /// Runs of frames never sent, indexed by frames produced since the start (which is the
  /// receiver's recording index when the first message arrives and nothing is paced).
  std::vector<Gap> lost;
  std::int64_t duplicated = 0;
  std::int64_t reordered = 0;
  std::int64_t restart_at_frame = -1;  ///< frame count at which the index restarted
};

/// A source of samples for the emulator: fills the block and returns false at the end.
using BlockSource = std::function<bool(SignalBlock& block)>;

/// Streams `source` as ACC1 frames to host:port. Blocks until the source ends, then sends
/// an end-of-stream message carrying the final index. Throws DeviceError on socket errors.
EmulatorReport run_sensor_emulator(const EmulatorConfig& config, const BlockSource& source,
                                   const std::vector<ChannelInfo>& channels, double rate_hz);

}  // namespace damprig::acquisition
