#pragma once
// Small signal measures the model needs for its own convergence and speed-versus-error
// reports, kept here so the model does not depend on damprig::analysis.
#include <span>
#include <vector>

namespace damprig::gear {

/// RMS of the samples: sqrt(mean(x^2)). 0 for an empty span.
double rms(std::span<const double> x) noexcept;

/// One-sided amplitude of the component of x at frequency f_hz, by a single-bin DFT with a
/// periodic Hann window w_n = 0.5 (1 - cos(2 pi n / N)), corrected by the window's coherent
/// gain: A = 2 |sum w_n x_n exp(-i 2 pi f n / fs)| / sum w_n. A sine of amplitude A whose
/// frequency is an exact bin returns A; off-bin the Hann main lobe bounds the loss at 1.42 dB.
/// Precondition: fs_hz > 0.
double hann_amplitude(std::span<const double> x, double fs_hz, double f_hz) noexcept;

/// hann_amplitude at f_1, 2 f_1, ... for every harmonic below `max_hz`.
std::vector<double> harmonic_amplitudes(std::span<const double> x, double fs_hz, double f1_hz,
                                        double max_hz);

}  // namespace damprig::gear
