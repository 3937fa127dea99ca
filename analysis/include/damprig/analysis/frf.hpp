#pragma once
// Frequency-response functions from a force and a response channel (impact-hammer or shaker
// tests), and the FRF file a lab exchanges. With X the force's and Y the response's segment
// spectra (the same window on both) and averages over segments:
//   G_xx = <|X|^2>, G_yy = <|Y|^2>, G_xy = <conj(X) Y>      (scipy.signal.csd(x, y) convention)
//   H1 = G_xy / G_xx     best when the noise is on the response (the usual case)
//   H2 = G_yy / G_yx     best when the noise is on the force; G_yx = conj(G_xy)
//   coherence gamma^2 = |G_xy|^2 / (G_xx G_yy) = H1 / H2, in [0, 1]
// The spectra's scaling cancels in all three. Two segmentations:
//  * "welch": overlapping windowed segments of a continuous record (random or burst
//    excitation), identical to scipy's csd / welch with the same window, overlap and detrend;
//  * "impacts": one record per hammer hit, found where |force| first rises above a fraction of
//    its peak; a rectangular force window keeps the pulse and zeroes what follows it, an
//    optional exponential window on the response makes a long ring-down end inside the
//    record (it adds 1 / (tau omega) to every mode's damping ratio: the estimate reports tau).
//    A hit followed by another inside its record (a double hit) is refused and counted.
#include <complex>
#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "damprig/analysis/spectrum.hpp"

namespace damprig::analysis {

/// How the segments are chosen.
struct FrfSpec {
  std::string method = "welch";  ///< welch | impacts
  WelchSpec welch;               ///< welch: nperseg, noverlap, window, detrend (scaling unused)
  // impacts:
  std::size_t record_samples = 4096;  ///< per hit, including the pre-trigger
  double trigger_fraction = 0.1;      ///< of the record's largest |force|
  double pre_trigger_s = 0.005;       ///< kept before the trigger crossing
  double force_window_s = 0.01;       ///< after the trigger crossing; zero beyond
  double response_decay = 1.0;        ///< exponential window's value at the record end; 1 = none
};

/// An FRF on bins f_k (Hz): response unit per force unit (m/s^2 per N for accelerance).
struct FrequencyResponse {
  std::vector<double> frequency_hz;
  std::vector<std::complex<double>> h1, h2;  ///< h2 empty when read from a file without it
  std::vector<double> coherence;             ///< empty when the file gave none
  std::size_t averages = 0;                  ///< segments or hits averaged (0: unknown)
  std::size_t rejected = 0;                  ///< impacts: double hits refused
  double exponential_tau_s = 0.0;            ///< impacts: the response window's tau, 0 = none
  std::string estimator;                     ///< "welch", "impacts", or the file's
  /// Per average, H1 of that segment or hit alone (impacts only): the scatter between hits.
  std::vector<std::vector<std::complex<double>>> per_average;
};

/// Estimates H1, H2 and coherence. `bad` samples (either channel) drop their segment or hit.
/// Throws DataError (lengths differ, too short for one segment, no valid hit, a force that is
/// identically zero) and ConfigError (a spec outside its range, naming the field).
FrequencyResponse estimate_frf(std::span<const double> force, std::span<const double> response,
                               double sample_rate_hz, const FrfSpec& spec);

/// Reads an FRF file: CSV with a header line naming `frequency_hz`, `re` and `im` (H1) and
/// optionally `coherence`; `#` lines are comments (a `# averages = N` line gives the count).
/// Throws DataError naming the file and line: a non-numeric field, a frequency that does not
/// increase, a coherence outside [0, 1], fewer than 2 rows; IoError when it cannot be read.
FrequencyResponse read_frf_csv(const std::filesystem::path& path);

/// Writes frequency_hz, re, im, magnitude, phase_deg, coherence (and H2) with a comment header
/// naming the estimator and the averages. Throws IoError.
void write_frf_csv(const std::filesystem::path& path, const FrequencyResponse& frf,
                   const std::string& provenance);

}  // namespace damprig::analysis
