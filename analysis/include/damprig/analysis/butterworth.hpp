#pragma once
// Butterworth design straight into second-order sections, following scipy 1.10's
// `butter(N, Wn, btype, fs=fs, output='sos')` step by step: analog prototype poles
// p_m = -exp(j pi m / (2N)), m = -N+1, -N+3, ..., N-1, frequency transform in zpk form at the
// pre-warped corner w = 4 tan(pi f_c / f_s) (scipy's normalised fs = 2), bilinear transform
// z = (4 + s) / (4 - s), and zpk2sos with pairing 'nearest'. The transfer-function (b, a)
// form is never formed: it is numerically unstable at 2 Hz / 5120 Hz above order 4.
#include <array>
#include <complex>
#include <span>
#include <string>
#include <vector>

namespace damprig::analysis {

/// Pass band shape of a designed filter.
enum class FilterBand { kLowPass, kHighPass, kBandPass, kBandStop };

/// Parses "lowpass" | "highpass" | "bandpass" | "bandstop"; throws ConfigError otherwise.
FilterBand filter_band_from_string(const std::string& name);
const char* to_string(FilterBand band) noexcept;

/// Immutable cascade of biquads. Row s is [b0, b1, b2, a0, a1, a2] with a0 = 1, exactly the
/// layout of scipy's `sos` array; H(z) = prod_s (b0 + b1 z^-1 + b2 z^-2)/(1 + a1 z^-1 + a2 z^-2).
struct SosCoefficients {
  std::vector<std::array<double, 6>> sections;  ///< n_sections x 6
  std::size_t n_sections() const noexcept { return sections.size(); }
};

/// Zeros, poles and gain of a digital filter.
struct Zpk {
  std::vector<std::complex<double>> zeros;
  std::vector<std::complex<double>> poles;
  double gain = 1.0;
};

/// Digital Butterworth of order `order` (1..40) as zpk. `corners_hz` has one value for low/high
/// pass and two increasing values for band pass/stop, each in (0, f_s/2).
/// Throws ConfigError naming the offending value and the allowed range.
Zpk butterworth_zpk(int order, FilterBand band, std::span<const double> corners_hz,
                    double sample_rate_hz);

/// The same filter as second-order sections (scipy's `butter(..., output='sos')`).
/// Band-pass/stop of order N give N sections (2N poles). Throws ConfigError like butterworth_zpk.
SosCoefficients design_butterworth(int order, FilterBand band, std::span<const double> corners_hz,
                                   double sample_rate_hz);

/// scipy's `zpk2sos(z, p, k, pairing='nearest')` for a digital system: pads poles/zeros at
/// the origin to equal, even counts, then builds sections from the poles closest to the unit
/// circle, each paired with its nearest zeros; the worst section comes last; gain in section 0.
/// Throws ConfigError if a complex root has no conjugate.
SosCoefficients zpk_to_sos(const Zpk& zpk);

/// Per-pass corner that puts the -3 dB point of a zero-phase (forward-backward) Butterworth
/// at `corner_hz`. Forward-backward squares the magnitude, so with the per-pass corner c'
/// the gain at c is |H(c)|^2 and the design must satisfy |H(c)|^2 = 1/sqrt(2):
///   high pass: tan(pi c'/f_s) = tan(pi c/f_s) (sqrt(2) - 1)^(1/(2N)),
///   low pass:  tan(pi c'/f_s) = tan(pi c/f_s) (sqrt(2) - 1)^(-1/(2N)).
/// For band pass/stop the rule is applied to each edge as for its high/low-pass side.
/// E.g. N = 4, c = 2 Hz, f_s = 5120 Hz gives c' = 1.7914 Hz. Throws ConfigError if the result
/// leaves (0, f_s/2).
std::vector<double> zero_phase_minus3db_corners(int order, FilterBand band,
                                                std::span<const double> corners_hz,
                                                double sample_rate_hz);

/// Complex frequency response H(e^{j 2 pi f / f_s}) of the cascade at `f_hz`.
std::complex<double> frequency_response(const SosCoefficients& sos, double f_hz,
                                        double sample_rate_hz) noexcept;

/// Largest pole radius of the cascade (< 1 for a stable filter).
double max_pole_radius(const SosCoefficients& sos) noexcept;

/// Samples after which the slowest mode of the cascade has decayed by `decay` (e.g. 1e-6):
/// ceil(ln(decay) / ln(r_max)). Used to size the zone a bad sample contaminates.
std::size_t settling_samples(const SosCoefficients& sos, double decay) noexcept;

}  // namespace damprig::analysis
