#pragma once
// Reducing long traces and spectra to what a chart can draw without hiding a peak.
//
// Time traces use a min/max envelope: the n samples are cut into consecutive buckets of
// b = ceil(n / max_buckets) samples (the last may be shorter) and each bucket keeps its
// smallest and largest finite sample, in the order in which they occur. Drawn as a line through
// (t_a, first extreme), (t_b, second extreme) per bucket, the envelope covers every sample:
// no extreme of the record is lost whatever the zoom, and an hour at 5120 Hz (18.4 M samples)
// becomes 2 max_buckets points per channel. With b = 1 the envelope is the signal itself.
//
// Spectra use peak decimation: bins are cut into buckets of B = ceil(n_bins / max_points) and
// each series keeps its largest value in the bucket; the bucket is placed at the bin where the
// largest value over all series lies, so a tone's peak height is exact and its frequency is
// off by less than B bins for a series whose peak is not the largest in that bucket.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace damprig::report {

/// Min/max envelope of one channel (see the header comment).
struct MinMaxEnvelope {
  double sample_rate_hz = 0.0;
  std::int64_t first_sample_index = 0;  ///< index of sample 0 of the trace
  std::size_t n_samples = 0;            ///< samples of the trace
  std::size_t bucket_samples = 1;       ///< b, samples per bucket (the last may hold fewer)
  std::vector<double> first;   ///< per bucket, the extreme that occurs first; NaN if none finite
  std::vector<double> second;  ///< per bucket, the other extreme (equal to first when b = 1)
  std::vector<double> min;     ///< per bucket, smallest finite sample; NaN if none finite
  std::vector<double> max;     ///< per bucket, largest finite sample; NaN if none finite

  std::size_t n_buckets() const noexcept { return min.size(); }
  /// Offset in samples of bucket i's first sample.
  std::size_t bucket_begin(std::size_t i) const noexcept { return i * bucket_samples; }
  /// Time in s of bucket i's first sample, from the integer index.
  double bucket_start_s(std::size_t i) const noexcept {
    return static_cast<double>(first_sample_index + static_cast<std::int64_t>(bucket_begin(i))) /
           sample_rate_hz;
  }
};

/// Envelope of x sampled at sample_rate_hz with at most max_buckets buckets (>= 1).
/// Non-finite samples never enter a min or max. Allocates O(max_buckets); one pass over x.
/// DAMPRIG_CHECKs max_buckets >= 1 and sample_rate_hz > 0.
MinMaxEnvelope min_max_envelope(std::span<const double> x, double sample_rate_hz,
                                std::int64_t first_sample_index, std::size_t max_buckets);

/// Chart points of an envelope: for bucket i, x = (t_i, t_i + b / (2 f_s)) and y = (first,
/// second); with b = 1 one point per sample. `times_s` and `values` are overwritten.
void envelope_points(const MinMaxEnvelope& env, std::vector<double>& times_s,
                     std::vector<double>& values);

/// Peak-decimated spectra on shared bucket positions (see the header comment).
struct PeakDecimated {
  std::size_t bucket_bins = 1;              ///< B
  std::vector<double> freq_hz;              ///< one per kept bucket
  std::vector<std::vector<double>> values;  ///< per series, per kept bucket
};

/// Decimates equally long spectra on bins f_k = k df (k < n) up to f_max_hz (inclusive; <= 0
/// means all bins) to at most max_points buckets (>= 1). Non-finite values are ignored; a
/// bucket with no finite value in a series holds NaN there. DAMPRIG_CHECKs equal lengths.
PeakDecimated peak_decimate(const std::vector<std::span<const double>>& series, double df_hz,
                            double f_max_hz, std::size_t max_points);

/// Indices of the values a trimmed mean drops (trial_stats.hpp): with n >= 3 finite values,
/// the smallest and the largest in a stable ascending sort (so ties drop the first-sorted
/// minimum and the last-sorted maximum); none for n < 3. NaNs are never dropped nor counted.
std::vector<std::size_t> trimmed_indices(std::span<const double> values);

}  // namespace damprig::report
