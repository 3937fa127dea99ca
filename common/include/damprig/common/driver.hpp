#pragma once
// One interface for every source of samples (file replay, signal generator, network sensor,
// sound card, simulated rig). It lives in common so that the model's simulated rig
// implements it without depending on the acquisition library. A driver is opened from a URI through
// the registry, describes its stream before it starts, and then hands out blocks whose sample index
// is the authoritative timeline: lost samples are reported as gaps, never closed by shifting.
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "damprig/common/recording.hpp"
#include "damprig/common/signal_block.hpp"

namespace damprig {

/// A parsed `scheme://target?key=value&key=value` string.
struct Uri {
  std::string text;    ///< as given
  std::string scheme;  ///< e.g. "siggen", "udp", "file", "alsa", "rig"
  std::string target;  ///< what follows "://" up to '?', e.g. "127.0.0.1:9000" or a path
  std::map<std::string, std::string> query;

  /// Throws ConfigError naming the URI when it has no "scheme://".
  static Uri parse(const std::string& text);
  /// Query value or fallback; number() throws ConfigError if present but not a number.
  std::string get(const std::string& key, const std::string& fallback) const;
  double number(const std::string& key, double fallback) const;
  /// Throws ConfigError for any query key not in `allowed`, naming the nearest one.
  void check_keys(const std::vector<std::string>& allowed) const;
};

/// What a stream carries, known before start().
struct StreamDescriptor {
  std::vector<ChannelInfo> channels;
  double sample_rate_hz = 0.0;   ///< nominal rate reported by the device
  std::string uri;               ///< the URI it was opened with
  std::string driver;            ///< scheme of the driver
  std::string model;             ///< device model, if known
  std::string serial;            ///< device serial, if known
  std::size_t block_frames = 0;  ///< typical frames per read
  bool paced = false;            ///< true if reads follow the wall clock (real time)
  bool finite = false;           ///< true if the stream ends by itself (file replay)
};

/// Outcome of one read. kOverrun and kOk may both carry samples; gaps always precede them.
enum class ReadStatus {
  kOk,            ///< block filled (it may still be preceded by gaps)
  kTimeout,       ///< nothing arrived within the timeout; block empty
  kOverrun,       ///< samples were lost before this block (see gaps / lost)
  kDisconnected,  ///< the device went away; no more data
  kEndOfStream,   ///< a finite source is exhausted
};
const char* to_string(ReadStatus s) noexcept;

/// Per-read bookkeeping; the recorder stores these in the block table.
struct ReadResult {
  ReadStatus status = ReadStatus::kTimeout;
  std::vector<Gap> gaps;            ///< gaps in [previous end, block start), in order
  std::int64_t duplicates = 0;      ///< frames dropped as duplicates since the last read
  std::int64_t host_mono_ns = 0;    ///< CLOCK_MONOTONIC when the block was taken
  std::int64_t host_utc_ns = 0;     ///< CLOCK_REALTIME when the block was taken
  std::int64_t device_time_ns = 0;  ///< device clock at the block's first sample; 0 unknown
  std::uint32_t flags = 0;          ///< kFlag* bits
  std::int64_t lost() const noexcept;
};

inline constexpr std::uint32_t kFlagClipped = 1u << 1;  ///< over-range in the block

/// A source of SignalBlocks. Lifetime: describe() -> start() -> read()* -> stop().
/// read() is called from one thread only (the recorder's reader thread).
class Driver {
 public:
  virtual ~Driver() = default;
  virtual StreamDescriptor describe() const = 0;
  /// Begins streaming. Throws DeviceError when the device cannot start.
  virtual void start() = 0;
  /// Stops streaming; idempotent and safe before start().
  virtual void stop() noexcept = 0;
  /// Fills `block` (resized as needed, channels as described) with the next samples and
  /// sets its first_sample_index. Never throws; waits at most `timeout`.
  virtual ReadResult read(SignalBlock& block, std::chrono::milliseconds timeout) = 0;
  /// What the source knows about the trial (a replayed file's metadata, a simulated rig's
  /// scene and operating point); the recorder merges it under the command line's values.
  virtual std::optional<RecordingMeta> source_metadata() const { return std::nullopt; }
};

/// Scheme -> factory. Registration is explicit (no static-initialisation magic), so the
/// set of drivers a program has is visible in one place: register_builtin_drivers().
class DriverRegistry {
 public:
  using Factory = std::function<std::unique_ptr<Driver>(const Uri&)>;
  /// Adds a scheme; throws ConfigError if it is already registered.
  void add(const std::string& scheme, std::string summary, Factory factory);
  /// Opens a driver for the URI. Throws ConfigError for an unknown scheme (listing the
  /// known ones) or a bad URI, DeviceError when the device cannot be opened.
  std::unique_ptr<Driver> open(const std::string& uri) const;
  /// (scheme, one-line summary) pairs, sorted by scheme.
  std::vector<std::pair<std::string, std::string>> schemes() const;

 private:
  struct Entry {
    std::string summary;
    Factory factory;
  };
  std::map<std::string, Entry> entries_;
};

/// CLOCK_MONOTONIC and CLOCK_REALTIME in ns.
std::int64_t monotonic_ns() noexcept;
std::int64_t realtime_ns() noexcept;

}  // namespace damprig
