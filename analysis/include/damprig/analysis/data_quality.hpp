#pragma once
// Finding samples that must not enter a metric: NaN, +-Inf, clipped runs at the channel's full
// scale, and the recorded gaps of a Recording. The scan is per channel and returns both
// counts (for the report) and the bad intervals (for masking and refusal decisions).
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "damprig/common/recording.hpp"

namespace damprig::analysis {

/// Why a sample is bad.
enum class BadCause : std::uint8_t { kNaN, kInf, kClipped, kGap };
const char* to_string(BadCause c) noexcept;

/// Half-open run [begin, end) of bad samples, in sample offsets from the block start.
struct BadInterval {
  std::size_t begin = 0;
  std::size_t end = 0;
  BadCause cause = BadCause::kNaN;
};

/// Clip detection parameters.
struct QualitySpec {
  double clip_fraction = 0.999;  ///< |x| >= clip_fraction * full_scale counts as at full scale
  std::size_t clip_min_run = 3;  ///< consecutive full-scale samples that make a clipped run
};

/// What the scan found on one channel.
struct ChannelQuality {
  std::string channel;  ///< channel name
  std::size_t n_nan = 0;
  std::size_t n_inf = 0;
  std::size_t n_clipped = 0;  ///< samples inside clipped runs
  std::size_t n_clipped_runs = 0;
  std::size_t n_gap = 0;         ///< samples inside recorded gaps
  std::vector<BadInterval> bad;  ///< merged-by-cause runs, sorted by begin
  bool clean() const noexcept { return bad.empty(); }
};

/// Scans channel c of `rec`. Gaps are mapped from the recording index through
/// data.first_sample_index(); clip detection runs only when ChannelInfo::full_scale > 0.
ChannelQuality scan_channel(const Recording& rec, std::size_t c, const QualitySpec& spec);

/// Sorted, merged union of intervals each widened by `margin` on both sides and clipped
/// to [0, n).
std::vector<BadInterval> widen_and_merge(const std::vector<BadInterval>& bad, std::size_t margin,
                                         std::size_t n);

/// Replaces non-finite samples (and all samples inside `bad`) by linear interpolation between
/// the nearest good neighbours (constant extension at the ends) so an IIR filter can run
/// without spreading NaN through the record. The replaced samples stay marked as bad.
void bridge_bad_samples(std::span<double> x, const std::vector<BadInterval>& bad) noexcept;

}  // namespace damprig::analysis
