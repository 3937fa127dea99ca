#pragma once
// The shaft speed a record really ran at, found from its own gear-mesh lines.
//
// A rig never runs at its nominal speed (a drive holding +-0.5 rpm moves the 310 Hz mesh line
// of a 31-tooth pinion at 600 rpm by 0.26 Hz, 2.6 bins of a 10 s spectrum), and a line read at
// the nominal bin then reads the skirt of the window's kernel instead of the peak. The search:
//  1. Ratios rho = f_true / f_nominal on a grid over [1 - w, 1 + w] (w = search fraction) with
//     a step of a quarter bin at the highest harmonic searched; each rho scores
//       sum over channels c and harmonics h of  P_c(h rho f_GMF) / noise_{c,h},
//     P = density summed over the 3 bins around h rho f_GMF / df, noise = median density over
//     the harmonic's search window. The harmonics must agree, so a sideband that enters one
//     harmonic's window cannot win against the mesh lines of all of them.
//  2. At the best rho each line (c, h) is refined: the local maximum k within +-1 bin, its
//     fractional offset d from the three amplitudes |A[k-1]|, |A[k]|, |A[k+1]| by inverting the
//     window kernel's ratio W(1 - d) / W(d) (for Hann this is the exact two-point formula,
//     Grandke 1983), f = (k + d) df. Lines below `min_snr_db` above their noise are dropped.
//  3. rho is the inverse-variance mean of f_{c,h} / (h f_GMF), with the per-line standard
//     deviation sigma_d = 1 / sqrt(SNR) bins (a conservative form of the interpolated-DFT
//     Cramer-Rao bound); its uncertainty is the larger of the combined bound and the weighted
//     standard error of the lines' scatter.
// Harmonics whose window reaches past the slice a channel kept are not searched.
#include <cstddef>
#include <string>
#include <vector>

#include "damprig/analysis/window.hpp"

namespace damprig::analysis {

/// A contiguous run of bins of one channel's whole-segment spectrum, kept so that lines can be
/// read after the speed is known without holding the whole spectrum (an hour is 9.2 M bins).
struct SpectrumSlice {
  std::size_t first_bin = 0;
  std::vector<double> amplitude;  ///< peak amplitude, unit (SegmentSpectrum::amplitude)
  std::vector<double> density;    ///< one-sided density, unit^2/Hz (SegmentSpectrum::density)

  std::size_t end_bin() const noexcept { return first_bin + amplitude.size(); }
  bool contains(std::size_t k) const noexcept { return k >= first_bin && k < end_bin(); }
};

/// The slices of one channel, one per line to read (harmonic and sideband), and lookups by
/// bin across them.
struct ChannelSlices {
  std::vector<SpectrumSlice> slices;
  int harmonics = 0;   ///< slices[h - 1] is the search window of harmonic h, h = 1..harmonics
  double df_hz = 0.0;  ///< bin width of the spectrum the slices come from

  /// The slice holding bin k, or nullptr.
  const SpectrumSlice* find(std::size_t k) const noexcept;
  /// Amplitude / density of bin k; NaN where no slice holds k.
  double amplitude(std::size_t k) const noexcept;
  double density(std::size_t k) const noexcept;
};

/// What to search.
struct MeshSpeedSearch {
  double nominal_gmf_hz = 0.0;    ///< teeth x nominal rpm / 60, > 0
  int harmonics = 4;              ///< orders 1..harmonics searched (those inside the slices)
  double search_fraction = 0.01;  ///< w: the speed is searched within nominal (1 +- w)
  double min_snr_db = 10.0;       ///< a line must stand this far above its window's median
  WindowKind window = WindowKind::kHann;
};

/// The estimate of one record's speed.
struct MeshSpeedEstimate {
  bool found = false;        ///< false: no line passed; ratio stays 1 (the nominal speed)
  double ratio = 1.0;        ///< estimated / nominal speed
  double ratio_sigma = 0.0;  ///< one standard deviation of ratio
  int lines = 0;             ///< (channel, harmonic) lines that entered the mean
  double best_snr_db = 0.0;  ///< the strongest line's height above its noise
  std::string reason;        ///< why nothing was found, when found is false
};

/// First and one-past-last bin of the search window of a line of nominal frequency f_hz,
/// widened by `margin_bins` on each side (clamped to [0, n_bins)).
std::pair<std::size_t, std::size_t> search_window_bins(double f_hz, double fraction, double df_hz,
                                                       std::size_t margin_bins,
                                                       std::size_t n_bins) noexcept;

/// Fractional offset d in [-0.5, 0.5] bins of a tone from bin k, from the amplitudes of bins
/// k - 1, k and k + 1 of a spectrum windowed by `window` (k must be a local maximum). Solves
/// W(1 - |d|) / W(|d|) = max(left, right) / centre by bisection; d > 0 towards the larger
/// neighbour. Never throws; returns 0 for non-finite or non-positive input.
double peak_offset_bins(WindowKind window, double left, double centre, double right) noexcept;

/// The search above over the channels' slices. Never throws.
MeshSpeedEstimate estimate_mesh_speed(const MeshSpeedSearch& search,
                                      const std::vector<ChannelSlices>& channels);

}  // namespace damprig::analysis
