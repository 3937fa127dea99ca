#pragma once
// Spectra of one channel, with scipy 1.10's conventions (x = segment of length M, w = window,
// X = rfft(w x), f_s = sample rate, df = f_s / M):
//  * Peak amplitude spectrum  A[k] = 2 |X[k]| / sum(w), factor 1 (not 2) at k = 0 and, for
//    even M, at k = M/2. A bin-centred sine of amplitude a (m/s^2) reads exactly a; off-bin it
//    reads a times the window's scalloping (Hann: down to 0.849 half a bin off). RMS format
//    is A / sqrt(2).
//  * PSD ("density")          S[k] = 2 |X[k]|^2 / (f_s sum(w^2)), same DC/Nyquist rule, in
//    (m/s^2)^2/Hz; sum_k S[k] df equals the mean square of w x / sqrt(mean w^2) (Parseval).
//  * Power spectrum ("spectrum") P[k] = 2 |X[k]|^2 / (sum w)^2: a tone's peak bin reads a^2/2;
//    summing P over bins over-counts power by the ENBW (1.5 bins for Hann).
// Welch averages segments of nperseg samples stepping nperseg - noverlap; the number of
// segments is (N - noverlap) / (nperseg - noverlap) (scipy drops the tail).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "damprig/analysis/real_fft.hpp"
#include "damprig/analysis/window.hpp"

namespace damprig::analysis {

/// Per-segment trend removal before windowing (scipy's `detrend` argument).
enum class Detrend { kNone, kConstant, kLinear };
/// "none" | "constant" (alias "mean") | "linear"; throws ConfigError.
Detrend detrend_from_string(const std::string& name);
const char* to_string(Detrend d) noexcept;
/// Removes the mean (constant) or the least-squares line (linear) from x in place.
void detrend_inplace(std::span<double> x, Detrend d) noexcept;

/// Scaling of a power spectrum: density (PSD, unit^2/Hz) or spectrum (unit^2).
enum class PsdScaling { kDensity, kSpectrum };
/// How Welch combines its segments. Median divides by scipy's median bias
/// 1 + sum_{i=1}^{(n-1)/2} (1/(2i+1) - 1/(2i)); peak-hold keeps each bin's maximum.
enum class Averaging { kMean, kMedian, kPeakHold };
PsdScaling psd_scaling_from_string(const std::string& name);  ///< "density" | "spectrum"
Averaging averaging_from_string(const std::string& name);     ///< "mean" | "median" | "peak_hold"
const char* to_string(PsdScaling s) noexcept;
const char* to_string(Averaging a) noexcept;

/// scipy's median bias for n segments (1 for n = 1 or 2).
double median_bias(std::size_t n) noexcept;

/// Parameters of a Welch estimate (scipy.signal.welch with nfft = nperseg, one-sided).
struct WelchSpec {
  std::size_t nperseg = 8192;   ///< segment length, samples (>= 1)
  std::size_t noverlap = 4096;  ///< overlap, samples (< nperseg)
  WindowKind window = WindowKind::kHann;
  bool periodic = true;  ///< scipy get_window default
  Detrend detrend = Detrend::kNone;
  PsdScaling scaling = PsdScaling::kDensity;
  Averaging average = Averaging::kMean;
};

/// A one-sided power spectrum on bins f_k = k df, k = 0..values.size()-1.
struct PowerSpectrum {
  double df_hz = 0.0;
  std::vector<double> values;          ///< (unit^2/Hz) for density, unit^2 for spectrum
  std::size_t n_segments = 0;          ///< segments averaged
  std::size_t n_segments_skipped = 0;  ///< segments refused because they held bad samples
  double frequency_hz(std::size_t k) const noexcept { return df_hz * static_cast<double>(k); }
};

/// Welch estimator with its window and FFT plan made once; reuse it across channels.
class WelchEstimator {
 public:
  /// Throws ConfigError if nperseg == 0, noverlap >= nperseg or f_s <= 0.
  WelchEstimator(const WelchSpec& spec, double sample_rate_hz);
  ~WelchEstimator();
  WelchEstimator(WelchEstimator&&) noexcept;
  WelchEstimator& operator=(WelchEstimator&&) noexcept;

  const WelchSpec& spec() const noexcept { return spec_; }
  /// Number of bins nperseg/2 + 1.
  std::size_t n_bins() const noexcept { return spec_.nperseg / 2 + 1; }
  /// Segment starts used for a signal of n samples.
  std::size_t n_segments(std::size_t n) const noexcept;

  /// Welch estimate of x. If `bad` is non-empty (same length as x, nonzero = bad sample),
  /// segments holding a bad sample are skipped and counted. Throws DataError when no segment
  /// remains (x shorter than nperseg, or every segment bad).
  PowerSpectrum compute(std::span<const double> x, std::span<const std::uint8_t> bad = {});

  /// Per-segment spectra (scipy.signal.spectrogram with the same window, overlap, detrend
  /// and scaling, mode='psd'): rows are segments, segment i centred at
  /// (i step + nperseg/2) / f_s seconds. Throws DataError if x is shorter than nperseg.
  std::vector<std::vector<double>> spectrogram(std::span<const double> x,
                                               std::vector<double>* times_s = nullptr);

 private:
  void segment_power(const double* seg, double* out);  // scaled one-sided power of one segment
  WelchSpec spec_;
  double fs_;
  std::vector<double> window_;
  double scale_ = 0.0;
  RealFft fft_;
};

/// scipy.signal.periodogram(x, fs, window, detrend=..., scaling=...): one segment, the whole x.
PowerSpectrum periodogram(std::span<const double> x, double sample_rate_hz,
                          WindowKind window = WindowKind::kRectangular,
                          Detrend detrend = Detrend::kConstant,
                          PsdScaling scaling = PsdScaling::kDensity);

/// One windowed FFT over a whole segment, from which both the peak amplitude spectrum and the
/// density periodogram are read bin by bin (nothing but the FFT buffer and window is stored,
/// which matters for hour-long segments). Reuse one object across channels of equal length.
class SegmentSpectrum {
 public:
  /// Plans an n-point transform with the given window. Throws ConfigError if n < 2 or f_s <= 0.
  SegmentSpectrum(std::size_t n, WindowKind window, bool periodic, double sample_rate_hz);
  ~SegmentSpectrum();

  std::size_t size() const noexcept { return n_; }
  std::size_t n_bins() const noexcept { return n_ / 2 + 1; }
  double df_hz() const noexcept { return fs_ / static_cast<double>(n_); }
  const WindowFactors& window_factors() const noexcept { return factors_; }

  /// Windows and transforms x (x.size() == size()). Never throws.
  void transform(std::span<const double> x) noexcept;
  /// Peak amplitude of bin k, unit of x (see the header comment).
  double amplitude(std::size_t k) const noexcept;
  /// One-sided density of bin k, unit^2/Hz.
  double density(std::size_t k) const noexcept;
  /// All amplitudes, out.size() == n_bins().
  void amplitudes(std::span<double> out) const noexcept;
  /// All densities, out.size() == n_bins().
  void densities(std::span<double> out) const noexcept;

 private:
  double one_sided(std::size_t k) const noexcept;
  std::size_t n_;
  double fs_;
  WindowGenerator window_;  // generated piecewise while copying: no stored full-length window
  WindowFactors factors_;
  RealFft fft_;
};

}  // namespace damprig::analysis
