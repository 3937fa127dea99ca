#pragma once
// Applying a SosCoefficients cascade: causal filtering with explicit state, scipy's
// steady-state initial conditions, and zero-phase forward-backward filtering with scipy's
// odd-extension padding. Every routine here matches scipy 1.10 (`sosfilt`, `sosfilt_zi`,
// `sosfiltfilt`) operation for operation in float64; none of them allocates per sample.
#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "damprig/analysis/butterworth.hpp"

namespace damprig::analysis {

/// Per-section state [z0, z1] of the transposed direct form II recurrence
///   y = b0 x + z0;  z0 = b1 x - a1 y + z1;  z1 = b2 x - a2 y.
using SectionState = std::array<double, 2>;

/// scipy `sosfilt_zi`: the state of each section for a unit step held forever, so that
/// filtering a constant c from state c * zi outputs c H(1) from the first sample.
/// Section s solves zi_s = A zi_s + B (its lfilter_zi) and is scaled by the DC gain of the
/// sections before it.
std::vector<SectionState> sosfilt_zi(const SosCoefficients& sos);

/// Mutable state of one channel running through a fixed cascade. Holds a reference to the
/// coefficients, which must outlive it.
class SosState {
 public:
  /// The section states, for kernels that run several channels in lockstep (sos_filter.cpp).
  std::vector<SectionState>* mutable_state() noexcept { return &z_; }
  explicit SosState(const SosCoefficients& sos);
  /// All section states to zero (scipy's default zi = 0).
  void reset() noexcept;
  /// State for a signal that has been at `x0` forever: x0 * sosfilt_zi(sos).
  void set_steady_state(double x0) noexcept;
  /// Filters `in` into `out` (same length; may alias exactly for in-place use). Never throws.
  void process(std::span<const double> in, std::span<double> out) noexcept;
  /// Filters `in` read backwards into `out` written backwards (out[n-1-i] = y[i]). In-place ok.
  void process_reversed(std::span<const double> in, std::span<double> out) noexcept;
  const std::vector<SectionState>& state() const noexcept { return z_; }

 private:
  const SosCoefficients* sos_;
  std::vector<SectionState> zi_;  // steady-state unit vector, computed once
  std::vector<SectionState> z_;
};

/// Causal filtering from zero state (scipy `sosfilt(sos, x)`). `out.size() == in.size()`.
void sosfilt(const SosCoefficients& sos, std::span<const double> in, std::span<double> out);

/// scipy's default sosfiltfilt pad length: 3 * (2 n_sections + 1 - min(#(b2 == 0), #(a2 == 0))).
std::size_t sosfiltfilt_default_padlen(const SosCoefficients& sos) noexcept;

/// Zero-phase filtering, scipy `sosfiltfilt(sos, x, padtype='odd', padlen=padlen)`, in place:
/// the signal is extended by `padlen` samples of odd reflection at each end
/// (2 x[0] - x[padlen..1] and 2 x[n-1] - x[n-2..n-1-padlen]), filtered forward from the
/// steady state of its first extended sample, filtered backward from the steady state of the
/// last forward output, and the extension dropped. Only the padding is held outside `x`
/// (2 small buffers of padlen). Effective magnitude response |H|^2, i.e. -6 dB at a
/// Butterworth corner. Throws DataError if x.size() <= padlen (scipy's ValueError).
void sosfiltfilt_inplace(const SosCoefficients& sos, std::span<double> x, std::size_t padlen);
/// As above with the default pad length.
void sosfiltfilt_inplace(const SosCoefficients& sos, std::span<double> x);

/// sosfiltfilt_inplace with the default pad length on several channels of equal length at
/// once. The channels run in lockstep, up to four per pass: each channel's cascade is one
/// chain of dependent multiply-adds, so four independent chains keep the core's FMA units
/// busy where one leaves them waiting on latency (about 3x the throughput of one channel at a
/// time). Every channel sees exactly the operations of the single-channel call, so the result
/// is bit-identical to it. Throws DataError as the single-channel call does.
void sosfiltfilt_inplace(const SosCoefficients& sos, std::span<const std::span<double>> channels);

}  // namespace damprig::analysis
