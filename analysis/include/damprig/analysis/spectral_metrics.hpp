#pragma once
// Scalar metrics read from one-sided spectra on bins f_k = k df:
//  * band mean square  ms(f1, f2) = df * sum_{f1 <= f_k <= f2} S[k]   (both edges included)
//  * ISO 10816/20816-style velocity RMS
//      v_rms^2 = df * sum_{f1 <= f_k <= f2} S[k] / (2 pi f_k)^2, in (m/s)^2, reported in mm/s;
//    frequency-domain integration, edges included, no window or bin weighting beyond S.
//  * 1/3-octave band levels on IEC 61260-1 base-10 mid-band frequencies
//      f_m = 1000 * 10^(3x/10 / 3) Hz,  edges f_m * 10^(+-3/60)  (G = 10^(3/10)),
//    each band's mean square is df * sum S[k] over f1 <= f_k < f2 (half-open, so a bin is
//    counted in exactly one band); bands narrower than 2 bins are flagged as unresolved.
//  * GMF harmonics: at f_h = h * f_GMF, the peak amplitude of the nearest bin k_h of a peak
//    amplitude spectrum, optionally divided by the window kernel W(f_h / df - k_h) to undo the
//    scalloping loss of a tone that sits at f_h (window_kernel), and the tone mean square
//    df * sum_{|k - k_h| <= B} S[k] (+-B bins, default 2, which collects > 99.9 % of a
//    Hann-windowed tone's energy wherever it falls in its bin); sidebands at f_h +- m f_shaft
//    likewise. f_GMF is the frequency the caller found (procedure.hpp: from the record's own
//    mesh lines) or the nominal one.
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "damprig/analysis/window.hpp"

namespace damprig::analysis {

/// df * sum of S[k] over f1 <= k df <= f2 (edges included, with a 1e-9 bin slack for rounding).
double band_mean_square(std::span<const double> psd, double df_hz, double f1_hz,
                        double f2_hz) noexcept;

/// Velocity RMS in mm/s from an acceleration PSD in (m/s^2)^2/Hz over [f1, f2] (edges
/// included). f1 must be > 0 (the DC bin is never integrated).
double velocity_rms_mm_s(std::span<const double> psd, double df_hz, double f1_hz,
                         double f2_hz) noexcept;

/// One 1/3-octave band.
struct OctaveBand {
  int index = 0;           ///< x in f_m = 1000 * G^(x/3); 0 is the 1 kHz band
  double center_hz = 0.0;  ///< exact base-10 mid-band frequency (not the nominal label)
  double lower_hz = 0.0;
  double upper_hz = 0.0;
  double mean_square = 0.0;  ///< unit^2
  double rms = 0.0;          ///< sqrt(mean_square), unit
  double level_db = 0.0;     ///< 10 log10(ms / ref^2)
  std::size_t n_bins = 0;    ///< spectrum bins inside the band
  bool resolved = false;     ///< upper - lower >= 2 df
};

/// The band's nominal mid-band frequency as IEC 61260-1 labels it ("315", "31.5", "1250"):
/// the preferred number 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8 times a power of ten.
std::string nominal_label(const OctaveBand& band);

/// Every 1/3-octave band whose mid-band frequency lies in [f_lo, f_hi] and whose upper edge
/// is below the last bin. `reference` is the dB reference in the signal unit
/// (1e-6 m/s^2 for acceleration, ISO 1683).
std::vector<OctaveBand> third_octave_bands(std::span<const double> psd, double df_hz,
                                           double f_lo_hz, double f_hi_hz, double reference = 1e-6);

/// One line of the gear-mesh table.
struct HarmonicLine {
  int order = 0;                  ///< GMF harmonic h (1 = fundamental)
  int sideband = 0;               ///< m in f_h + m f_shaft (0 = the harmonic itself)
  double freq_hz = 0.0;           ///< frequency read: h f_GMF + m f_shaft of the spec
  double bin_freq_hz = 0.0;       ///< frequency of the nearest bin
  double bin_amplitude = 0.0;     ///< peak amplitude of the nearest bin, unit
  double amplitude = 0.0;         ///< bin_amplitude / W(offset) if correcting, else bin_amplitude
  double band_mean_square = 0.0;  ///< df * sum S over +-band_bins around the nearest bin, unit^2
  double band_rms = 0.0;          ///< sqrt(band_mean_square); equals a/sqrt(2) for a tone of peak a
  // The published procedures' reading, at the bin of the nominal speed (procedure.hpp fills
  // these; equal to the fields above when the speed source is the nominal one).
  double nominal_freq_hz = 0.0;    ///< h f_GMF,nominal + m f_shaft,nominal
  double nominal_amplitude = 0.0;  ///< nearest-bin peak amplitude there, uncorrected
  double nominal_band_rms = 0.0;   ///< +-band_bins band RMS there
  /// The line lies above the analysis band (HarmonicSpec::band_hi_hz) or the last bin: it is
  /// listed so that a reader sees it was asked for, and its values are NaN.
  bool outside_band = false;
  /// A sideband whose +-band_bins band shares bins with its harmonic's (the shaft frequency
  /// is under 2 band_bins + 1 bins): at this resolution it would read the harmonic's own energy
  /// and the window's main lobe, so its values are NaN. A longer segment resolves it.
  bool unresolved = false;
};

/// Inputs of the gear-mesh table.
struct HarmonicSpec {
  double gmf_hz = 0.0;    ///< gear-mesh frequency, > 0
  int harmonics = 4;      ///< orders 1..harmonics
  int band_bins = 2;      ///< +- bins summed for the band energy
  double shaft_hz = 0.0;  ///< shaft rotation frequency for sidebands; 0 = none
  int sidebands = 0;      ///< m = -sidebands..sidebands, m != 0
  bool correct_scalloping = false;        ///< divide the bin amplitude by W(offset)
  double band_hi_hz = 1e300;              ///< lines above it are outside the band
  WindowKind window = WindowKind::kHann;  ///< window of the amplitude spectrum, for W
};

/// The table read from an amplitude accessor and a density accessor on the same bins
/// (n_bins bins of width df). Lines above band_hi_hz or beyond the last bin are listed with
/// outside_band set and NaN values; sidebands too close to their harmonic to be read apart,
/// with unresolved set and NaN values.
std::vector<HarmonicLine> harmonic_table(const HarmonicSpec& spec, std::size_t n_bins, double df_hz,
                                         const std::function<double(std::size_t)>& amplitude,
                                         const std::function<double(std::size_t)>& density);

/// Radial combination sqrt(a^2 + b^2) of two orthogonal RMS values (exactly the RMS of the
/// vector magnitude of the two signals).
double radial(double a, double b) noexcept;

}  // namespace damprig::analysis
