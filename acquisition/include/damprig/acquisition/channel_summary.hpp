#pragma once
// Per-channel statistics over a whole recording, used by `damprig info` and by the
// summary a RecordingWriter stores when it closes a file.
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "damprig/common/signal_block.hpp"

namespace damprig::acquisition {

/// Statistics of one channel. Non-finite samples (NaN in gaps, corrupt Inf) are counted
/// and left out of min/max/RMS/peak, so one lost frame does not poison the figures.
struct ChannelSummary {
  std::int64_t n_samples = 0;                              ///< all samples, finite or not
  std::int64_t nan_count = 0;                              ///< samples that are NaN
  std::int64_t inf_count = 0;                              ///< samples that are +-Inf
  double min = std::numeric_limits<double>::quiet_NaN();   ///< channel unit; NaN if no finite
  double max = std::numeric_limits<double>::quiet_NaN();   ///< channel unit
  double mean = std::numeric_limits<double>::quiet_NaN();  ///< channel unit
  /// sqrt(sum x_i^2 / n_finite) over finite samples (RMS including DC), channel unit.
  double rms = std::numeric_limits<double>::quiet_NaN();
  double peak = std::numeric_limits<double>::quiet_NaN();  ///< max |x_i|, channel unit
};

/// Incremental accumulator for ChannelSummary; add() allocates nothing and never throws.
class ChannelAccumulator {
 public:
  /// Adds samples to the running figures.
  void add(std::span<const double> x) noexcept;
  /// Adds one sample.
  void add(double x) noexcept;
  /// The figures so far.
  ChannelSummary summary() const noexcept;

 private:
  std::int64_t n_ = 0;
  std::int64_t nan_ = 0;
  std::int64_t inf_ = 0;
  std::int64_t finite_ = 0;
  double min_ = 0.0;
  double max_ = 0.0;
  double sum_ = 0.0;
  double sum_sq_ = 0.0;
};

/// Summary of every channel of a block, in channel order.
std::vector<ChannelSummary> summarize(const SignalBlock& block);

}  // namespace damprig::acquisition
