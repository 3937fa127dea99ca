#pragma once
// Spectral windows with scipy 1.10's coefficients and its periodic/symmetric convention.
// Every window except the rectangle is a generalised cosine sum
//   w[n] = sum_k a_k cos(k phi_n),  phi_n = -pi + 2 pi n / (M - 1)  (n = 0..M-1),
// computed on M + 1 points and truncated to M for the periodic ("DFT-even", scipy's
// `get_window` default, `fftbins=True`) form. Coefficients (scipy.signal.windows):
//   hann            [0.5, 0.5]
//   hamming         [0.54, 0.46]
//   blackman        [0.42, 0.50, 0.08]
//   blackmanharris  [0.35875, 0.48829, 0.14128, 0.01168]          (4-term, -92 dB)
//   flattop         [0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368]
// "Flat top" names several windows; this one is scipy's (D'Antona & Ferrero), not ISO 18431-2's.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace damprig::analysis {

enum class WindowKind { kRectangular, kHann, kHamming, kBlackman, kBlackmanHarris, kFlatTop };

/// Parses "rectangular" (alias "boxcar"), "hann", "hamming", "blackman", "blackmanharris",
/// "flattop". Throws ConfigError listing the names.
WindowKind window_kind_from_string(const std::string& name);
/// scipy's name of the window ("boxcar" for the rectangle).
const char* to_string(WindowKind kind) noexcept;

/// Coefficients a_m of the window as a cosine sum w = sum_m (-1)^m a_m cos(2 pi m n / N)
/// (scipy's general_cosine; the rectangle is {1}).
std::vector<double> cosine_sum_coefficients(WindowKind kind);

/// Magnitude of the window's spectral kernel x bins from a tone, relative to x = 0, in the
/// large-N limit: W(x) = [a_0 sinc(x) + sum_{m>=1} a_m (sinc(x-m) + sinc(x+m)) / 2] / a_0 with
/// sinc(u) = sin(pi u) / (pi u). A tone of peak amplitude a, x bins from bin k, reads
/// a W(x) in bin k (Hann: W(0.5) = 0.8488, the -1.42 dB scalloping loss). The finite-N error
/// is O(1/N^2) for periodic windows.
double window_kernel(WindowKind kind, double x) noexcept;

/// Window values, length n >= 1. `periodic` = true matches scipy `get_window(name, n)`;
/// false matches `scipy.signal.windows.<name>(n)` (sym=True). n = 1 gives [1].
std::vector<double> make_window(WindowKind kind, std::size_t n, bool periodic = true);

/// Factors of a window w of length M, for spectra of a record sampled at f_s.
struct WindowFactors {
  double sum = 0.0;                   ///< S1 = sum w
  double sum_squares = 0.0;           ///< S2 = sum w^2
  double coherent_gain = 0.0;         ///< S1 / M (0.5 for Hann)
  double amplitude_correction = 0.0;  ///< M / S1: a tone's peak = 2 |X| / S1 (2.0 for Hann)
  double energy_correction = 0.0;     ///< sqrt(M / S2) (1.633 for Hann)
  double enbw_bins = 0.0;             ///< M S2 / S1^2 (1.5 for periodic Hann)
};

/// Factors of the given window, summed pairwise.
WindowFactors window_factors(const std::vector<double>& w);

/// The values of make_window(kind, n, periodic) produced in pieces, so that an hour-long
/// segment (18.4 M points, 147 MB) can be windowed without a stored window. A cosine-sum
/// window is w[i] = sum_k (-1)^k a_k cos(2 pi k i / D) with D = n (periodic) or n - 1
/// (symmetric); k i is reduced mod D in integers and cos(2 pi j / D) is read from two tables of
/// about sqrt(D) entries by angle addition, so each value is within a few ulp of make_window's
/// (which evaluates cos(k phi) with a rounded phi) and costs two multiplies per term.
class WindowGenerator {
 public:
  WindowGenerator(WindowKind kind, std::size_t n, bool periodic);
  std::size_t size() const noexcept { return n_; }
  /// out[j] = w[first + j] for j < out.size() (first + out.size() <= size()). Never throws.
  void fill(std::size_t first, std::span<double> out) const noexcept;
  /// Factors of the whole window, accumulated piecewise (pairwise within pieces of 8192,
  /// compensated across them).
  WindowFactors factors() const;

 private:
  std::size_t n_ = 0;
  std::size_t d_ = 1;      // period of the cosines, in samples
  unsigned shift_ = 0;     // j = (q << shift_) + r
  std::vector<double> a_;  // signed coefficients (-1)^k a_k
  std::vector<double> c_lo_, s_lo_, c_hi_, s_hi_;
};

}  // namespace damprig::analysis
