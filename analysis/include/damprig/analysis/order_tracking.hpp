#pragma once
// What a gear lab runs weekly beside RMS: the shaft's own clock from a tacho, computed order
// tracking, time-synchronous averaging and envelope spectra.
//
//  * Tacho pulses: rising crossings of the level halfway between the signal's 1st and 99th
//    percentiles, with hysteresis of +-20 % of that range (a pulse counts once the signal has
//    fallen below 30 % and risen above 70 %), each crossing time interpolated linearly between
//    the two samples around the mid level.
//  * Shaft angle: pulse k is at angle 2 pi k / ppr. Between pulses k and k + 1 the angle is the
//    quadratic through pulses k, k + 1, k + 2 (k - 1, k, k + 1 at the last interval): exact for
//    a constant angular acceleration (a linear run-up), the computed-order-tracking scheme of
//    Fyfe and Munck (1997).
//  * Resampling to angle: the filtered signal is read at the times of equal angle steps by
//    Kaiser-windowed sinc interpolation (32 taps, beta = 10), flat to 1e-4 up to 0.4 fs, so a
//    signal limited to fs / 2.56 keeps its amplitudes.
//  * Order spectrum: a periodic-Hann amplitude spectrum of a whole number R of revolutions at
//    S samples per revolution; bin j is order j / R, so integer orders sit on bins and read
//    their amplitude exactly.
//  * Time-synchronous average: the mean of the R revolutions, sample by sample. A component at
//    a non-integer order o keeps |sin(pi o R) / (R sin(pi o))| of its amplitude; white noise
//    keeps 1 / sqrt(R) of its RMS.
//  * Envelope: |x + j H{x}| with the FFT Hilbert transform of scipy.signal.hilbert (the
//    analytic signal's spectrum doubled for 0 < k < N/2, zeroed above), after an optional band
//    pass; its spectrum shows the rate of repeated impacts.
//  * Envelope spectrum of a record (EnvelopeEstimator): Welch-style blocks of nperseg samples
//    every nperseg - noverlap, the first at sample 0 (scipy.signal.welch's placement). In each
//    block the band [f_lo, f_hi] is kept by the same FFT that forms the analytic signal (bins
//    outside it zeroed, the two-sided doubling of scipy.signal.hilbert inside), the magnitude
//    is the envelope, its block mean is removed, and a periodic Hann gives a peak-amplitude
//    spectrum (2 |E_k| / sum w). Blocks are averaged in power, so a steady modulation line
//    keeps its amplitude: (1 + a cos 2 pi f_m t) cos 2 pi f_c t with f_c in the band reads a
//    at f_m and a mean envelope of 1. The Hann taper also hides the block ends, where the
//    FFT's periodic Hilbert transform is wrong. Blocks that hold a masked sample are skipped.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

namespace damprig::analysis {

/// Rising-edge times of a tacho signal, s from its first sample (see the header comment).
/// Fewer than two pulses give an empty vector.
std::vector<double> tacho_pulse_times(std::span<const double> x, double sample_rate_hz);

/// The shaft angle as a function of time from pulse times (ppr pulses per revolution).
class ShaftAngle {
 public:
  /// Throws DataError with fewer than three pulses or non-increasing times.
  ShaftAngle(std::vector<double> pulse_times_s, double pulses_per_rev);
  double first_time() const noexcept { return t_.front(); }
  double last_time() const noexcept { return t_.back(); }
  /// Angle in revolutions at time t (first_time() <= t <= last_time()).
  double revolutions(double t_s) const noexcept;
  /// Time at which the shaft reaches `rev` revolutions (within the pulses' span).
  double time_at(double rev) const noexcept;
  /// Mean speed in rpm between two times, from the angle.
  double mean_rpm(double t0_s, double t1_s) const noexcept;
  /// Speed at each pulse interval's midpoint (s, rpm), for a speed track.
  std::vector<std::pair<double, double>> speed_track() const;

 private:
  std::size_t interval(double t) const noexcept;  // k with t_k <= t < t_{k+1}
  std::vector<double> t_;                         // pulse times
  double ppr_ = 1.0;
};

/// Speed track of a record without a tacho, from one mesh line: windows of `window_s` (Hann,
/// half overlap) over x; in each, the line's local maximum near its frequency in the previous
/// window (the first within +-first_search of the nominal f_line0, the others within 5 % or 3
/// bins) refined by peak_offset_bins. Returns (window centre s from x[0], rpm = rpm0 f / f0),
/// empty when a window finds no maximum.
std::vector<std::pair<double, double>> mesh_line_speed_track(std::span<const double> x,
                                                             double sample_rate_hz,
                                                             double f_line0_hz, double rpm0,
                                                             double window_s, double first_search);

/// Pulse times of a virtual once-per-revolution tacho from the phase of a mesh line: the
/// coarse angle R_c(t) of a speed track (trapezoid, extrapolated linearly beyond its ends)
/// demodulates x at order `mesh_order` (z = x exp(-j 2 pi o R_c)), a centred moving average of
/// smooth_s keeps the line's slow residual phase psi, and R = R_c + unwrap(psi) / (2 pi o).
/// Pulse k is where R crosses k, interpolated between samples; times are t_offset + i / fs.
/// The phase makes the angle exact to the line's phase noise, where the track alone drifts.
std::vector<double> mesh_phase_pulses(std::span<const double> x, double sample_rate_hz,
                                      double t_offset_s,
                                      const std::vector<std::pair<double, double>>& track,
                                      double mesh_order, double smooth_s);

/// A signal resampled to equal shaft-angle steps.
struct AngleSignal {
  std::vector<double> values;  ///< revolutions x samples_per_rev samples
  int samples_per_rev = 0;
  int revolutions = 0;
  double start_time_s = 0.0;  ///< time of the first sample (a whole revolution of the shaft)
  double end_time_s = 0.0;
};

/// Resamples x (sampled at fs, time 0 at x[0]) over the whole revolutions that lie in
/// [t0, t1] and inside the pulses' span. Never throws; fewer than one whole revolution gives
/// revolutions = 0.
AngleSignal resample_to_angle(std::span<const double> x, double sample_rate_hz,
                              const ShaftAngle& angle, double t0_s, double t1_s,
                              int samples_per_rev);

/// Peak amplitude of order o = k / revolutions at index k (periodic Hann over the whole
/// angle signal, k = 0 .. N/2).
std::vector<double> order_amplitude_spectrum(const AngleSignal& s);

/// Time-synchronous average: one revolution of samples_per_rev samples.
std::vector<double> synchronous_average(const AngleSignal& s);

/// Envelope |x + j H{x}| (scipy.signal.hilbert's magnitude), same length as x.
std::vector<double> envelope(std::span<const double> x);

/// Peak amplitude spectrum (periodic Hann, mean removed) of the envelope of x; bin k is at
/// k fs / N.
std::vector<double> envelope_spectrum(std::span<const double> x, double sample_rate_hz);

/// How the envelope spectrum of a record is cut (see the header comment).
struct EnvelopeSpec {
  double band_lo_hz = 500.0;   ///< demodulated band, 0 < lo < hi <= fs / 2
  double band_hi_hz = 2000.0;
  std::size_t nperseg = 20480;  ///< block length, samples (resolution fs / nperseg)
  std::size_t noverlap = 10240;
  double f_max_hz = 500.0;  ///< bins kept: 0 .. f_max
};

/// The averaged envelope spectrum of one channel.
struct EnvelopeSpectrum {
  double df_hz = 0.0;
  std::vector<double> amplitude;  ///< peak amplitude of bin k at k df, k = 0 .. f_max / df
  double mean = 0.0;              ///< mean envelope over the blocks (the band's mean amplitude)
  std::size_t n_blocks = 0;
  std::size_t n_blocks_skipped = 0;  ///< blocks holding a masked sample
};

/// Plans once for a block length and rate, then runs on any number of records of that rate.
/// Not thread-safe: one estimator per thread.
class EnvelopeEstimator {
 public:
  /// Throws ConfigError if the band is empty or beyond fs / 2, or nperseg < 16, or
  /// noverlap >= nperseg.
  EnvelopeEstimator(const EnvelopeSpec& spec, double sample_rate_hz);
  ~EnvelopeEstimator();
  EnvelopeEstimator(const EnvelopeEstimator&) = delete;
  EnvelopeEstimator& operator=(const EnvelopeEstimator&) = delete;

  const EnvelopeSpec& spec() const noexcept { return spec_; }
  /// The spectrum of x. `mask` is empty or x.size() long (non-zero = a sample to avoid).
  /// A record shorter than one block gives n_blocks = 0 and an empty amplitude. Never throws
  /// once constructed (the buffers are planned).
  EnvelopeSpectrum compute(std::span<const double> x,
                           std::span<const std::uint8_t> mask = {}) noexcept;

 private:
  struct Impl;
  EnvelopeSpec spec_;
  double fs_ = 0.0;
  std::unique_ptr<Impl> impl_;
};

}  // namespace damprig::analysis
