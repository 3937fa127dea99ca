#pragma once
// The per-block time table of a recording (/acq/blocks, docs/file-format.md): for every
// block read from the driver, where its samples sit in the recording and when the host (and
// the device, when it has a clock) saw it. Device clocks drift by tens of ppm against the
// host's; the table lets an analysis measure that offline (fit_sample_rate) instead of
// trusting the nominal rate.
#include <cstdint>
#include <filesystem>
#include <vector>

namespace damprig::acquisition {

/// When a block was read. Filled from the driver's ReadResult.
struct BlockTime {
  std::int64_t host_utc_ns = 0;     ///< CLOCK_REALTIME when the block was read
  std::int64_t host_mono_ns = 0;    ///< CLOCK_MONOTONIC when the block was read
  std::int64_t device_time_ns = 0;  ///< device clock at the block's first sample; 0 = none
  std::uint32_t flags = 0;          ///< ReadResult::flags (kFlagClipped, ...)
};

/// One row of /acq/blocks: samples [start_index, start_index + length) of the recording
/// (same index as /data/accel@first_sample_index and /acq/gaps) and their read times.
struct BlockRecord {
  std::int64_t start_index = 0;
  std::int64_t length = 0;
  BlockTime time;
  bool has_device_time() const noexcept { return time.device_time_ns != 0; }
  bool operator==(const BlockRecord& o) const noexcept {
    return start_index == o.start_index && length == o.length &&
           time.host_utc_ns == o.time.host_utc_ns && time.host_mono_ns == o.time.host_mono_ns &&
           time.device_time_ns == o.time.device_time_ns && time.flags == o.time.flags;
  }
};

/// The block table of one recording.
struct BlockTable {
  double nominal_rate_hz = 0.0;  ///< /data/accel@sample_rate_hz
  /// /acq/blocks@source_paced: the driver delivers at the real rate, so host times follow
  /// the sample clock. False for a file replay or an unpaced generator, whose host times
  /// only say how fast the recorder ran.
  bool source_paced = false;
  std::vector<BlockRecord> blocks;  ///< in recording order; only rows whose samples are committed
};

/// Least-squares fit of host CLOCK_MONOTONIC time against the sample index of each block's
/// end (start_index + length: a block is read once its last sample exists), i.e. the
/// sample rate the host actually saw; and, when every block has a device time, the same fit
/// of the device clock against each block's start index.
struct RateFit {
  bool ok = false;               ///< at least 2 blocks spanning > 0 samples and > 0 s
  std::int64_t n_blocks = 0;     ///< rows used
  double span_s = 0.0;           ///< host time from the first to the last row used
  double nominal_rate_hz = 0.0;  ///< as recorded
  double rate_hz = 0.0;          ///< effective rate by the host clock, samples per second
  double ppm = 0.0;              ///< (rate_hz / nominal_rate_hz - 1) * 1e6
  double residual_rms_s = 0.0;   ///< host-time residuals of the fit (read jitter)
  double residual_max_s = 0.0;   ///< largest |residual|
  bool device_ok = false;        ///< the device-clock fit was possible
  double device_rate_hz = 0.0;   ///< effective rate by the device clock
  double device_ppm = 0.0;       ///< (device_rate_hz / nominal_rate_hz - 1) * 1e6
};

/// Fits the table (see RateFit). Never throws; ok = false when there is too little data.
RateFit fit_sample_rate(const BlockTable& table);

}  // namespace damprig::acquisition
