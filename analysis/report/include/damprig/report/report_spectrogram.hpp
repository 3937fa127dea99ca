#pragma once
// Spectrogram of a whole record for run-ups and speed changes, computed with the analysis
// Welch estimator (spectrum.hpp). A record short enough for at most max_columns segments of
// nperseg samples at 50 % overlap is shown exactly as scipy.signal.spectrogram(x, fs,
// window='hann', nperseg, noverlap=nperseg/2, detrend='constant', scaling='density') computes
// it. A longer record is cut into at most max_columns equal slices of a whole number of
// segment steps (nperseg / 2) and each column is the Welch PSD of its slice (same window,
// segment length and overlap), so an hour stays a few hundred columns and every sample
// contributes (but the last n mod slice). Values are 10 log10(S / 1 (m/s^2)^2/Hz), dB.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace damprig::report {

/// How the spectrogram is cut.
struct SpectrogramSpec {
  std::size_t nperseg = 512;  ///< Hann segment length, samples (frequency resolution fs/nperseg)
  std::size_t max_columns = 150;  ///< time columns at most (>= 1)
  double f_max_hz = 0.0;          ///< highest bin kept; <= 0 keeps up to Nyquist
};

/// A time x frequency map of power spectral density in dB.
struct Spectrogram {
  std::vector<double> times_s;   ///< column centres, s (from the record's first sample index)
  std::vector<double> column_s;  ///< column widths, s
  std::vector<double> freq_hz;   ///< bin frequencies k fs / nperseg
  std::vector<double> level_db;  ///< column-major: level_db[c * freq_hz.size() + k]
  bool welch_columns = false;    ///< true when each column averages several segments
  std::size_t segments_per_column = 1;
};

/// Spectrogram of `a`, or of the summed power of `a` and `b` when `b` is non-empty (the radial
/// power S_h + S_v of two orthogonal axes; same length as a). Bad samples should have been
/// bridged: NaN yields NaN columns. Throws DataError if the record is shorter than nperseg,
/// ConfigError if nperseg < 8 or max_columns == 0.
Spectrogram compute_spectrogram(std::span<const double> a, std::span<const double> b,
                                double sample_rate_hz, std::int64_t first_sample_index,
                                const SpectrogramSpec& spec);

}  // namespace damprig::report
