#include "damprig/analysis/spectral_metrics.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

namespace damprig::analysis {
namespace {
// Bins whose frequency is within 1e-9 bin of an edge count as on it, so that edges given in
// Hz on exact bin frequencies (e.g. 10 Hz with df = 0.625 Hz) are included despite rounding.
constexpr double kSlack = 1e-9;

std::size_t first_bin_at_or_above(double f, double df) {
  const double k = std::ceil(f / df - kSlack);
  return k < 0 ? 0 : static_cast<std::size_t>(k);
}
}  // namespace

double band_mean_square(std::span<const double> psd, double df_hz, double f1_hz,
                        double f2_hz) noexcept {
  double s = 0.0;
  for (std::size_t k = first_bin_at_or_above(f1_hz, df_hz);
       k < psd.size() && static_cast<double>(k) * df_hz <= f2_hz + kSlack * df_hz; ++k) {
    s += psd[k];
  }
  return s * df_hz;
}

double velocity_rms_mm_s(std::span<const double> psd, double df_hz, double f1_hz,
                         double f2_hz) noexcept {
  double s = 0.0;
  std::size_t k = first_bin_at_or_above(f1_hz, df_hz);
  if (k == 0) k = 1;
  for (; k < psd.size() && static_cast<double>(k) * df_hz <= f2_hz + kSlack * df_hz; ++k) {
    const double w = 2.0 * std::numbers::pi * static_cast<double>(k) * df_hz;
    s += psd[k] / (w * w);
  }
  return std::sqrt(s * df_hz) * 1e3;
}

std::string nominal_label(const OctaveBand& band) {
  static constexpr double kPreferred[10] = {1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0};
  const int x = band.index;
  const int decade = x >= 0 ? x / 10 : -((-x + 9) / 10);
  const int step = x - 10 * decade;
  return fmt::format("{:g}", kPreferred[step] * std::pow(10.0, 3 + decade));
}

std::vector<OctaveBand> third_octave_bands(std::span<const double> psd, double df_hz,
                                           double f_lo_hz, double f_hi_hz, double reference) {
  std::vector<OctaveBand> out;
  const double g = std::pow(10.0, 0.3);
  const double f_last = static_cast<double>(psd.size() - 1) * df_hz;
  const int x_lo = static_cast<int>(std::floor(3.0 * std::log(f_lo_hz / 1000.0) / std::log(g))) - 1;
  const int x_hi = static_cast<int>(std::ceil(3.0 * std::log(f_hi_hz / 1000.0) / std::log(g))) + 1;
  for (int x = x_lo; x <= x_hi; ++x) {
    OctaveBand b;
    b.index = x;
    b.center_hz = 1000.0 * std::pow(g, x / 3.0);
    if (b.center_hz < f_lo_hz * (1 - 1e-12) || b.center_hz > f_hi_hz * (1 + 1e-12)) continue;
    b.lower_hz = b.center_hz * std::pow(g, -1.0 / 6.0);
    b.upper_hz = b.center_hz * std::pow(g, 1.0 / 6.0);
    if (b.upper_hz > f_last) continue;
    double s = 0.0;
    for (std::size_t k = first_bin_at_or_above(b.lower_hz, df_hz);
         k < psd.size() && static_cast<double>(k) * df_hz < b.upper_hz; ++k) {
      s += psd[k];
      ++b.n_bins;
    }
    b.mean_square = s * df_hz;
    b.rms = std::sqrt(b.mean_square);
    b.level_db = 10.0 * std::log10(b.mean_square / (reference * reference));
    b.resolved = (b.upper_hz - b.lower_hz) >= 2.0 * df_hz;
    out.push_back(b);
  }
  return out;
}

std::vector<HarmonicLine> harmonic_table(const HarmonicSpec& spec, std::size_t n_bins, double df_hz,
                                         const std::function<double(std::size_t)>& amplitude,
                                         const std::function<double(std::size_t)>& density) {
  std::vector<HarmonicLine> out;
  if (!(spec.gmf_hz > 0) || n_bins == 0) return out;
  const int m_max = spec.shaft_hz > 0 ? spec.sidebands : 0;
  for (int h = 1; h <= spec.harmonics; ++h) {
    for (int m = -m_max; m <= m_max; ++m) {
      HarmonicLine line;
      line.order = h;
      line.sideband = m;
      line.freq_hz = h * spec.gmf_hz + m * spec.shaft_hz;
      if (line.freq_hz <= 0) continue;
      const double k_real = std::round(line.freq_hz / df_hz);
      if (line.freq_hz > spec.band_hi_hz ||
          k_real + static_cast<double>(spec.band_bins) >= static_cast<double>(n_bins)) {
        const double nan = std::numeric_limits<double>::quiet_NaN();
        line.outside_band = true;
        line.bin_freq_hz = line.bin_amplitude = line.amplitude = nan;
        line.band_mean_square = line.band_rms = nan;
        line.nominal_freq_hz = line.freq_hz;
        line.nominal_amplitude = line.nominal_band_rms = nan;
        out.push_back(line);
        continue;
      }
      const auto k0 = static_cast<std::size_t>(k_real);
      if (m != 0) {
        const double k_h = std::round(h * spec.gmf_hz / df_hz);
        if (std::fabs(k_real - k_h) <= 2.0 * static_cast<double>(spec.band_bins)) {
          const double nan = std::numeric_limits<double>::quiet_NaN();
          line.unresolved = true;
          line.bin_freq_hz = static_cast<double>(k0) * df_hz;
          line.bin_amplitude = line.amplitude = nan;
          line.band_mean_square = line.band_rms = nan;
          line.nominal_freq_hz = line.freq_hz;
          line.nominal_amplitude = line.nominal_band_rms = nan;
          out.push_back(line);
          continue;
        }
      }
      line.bin_freq_hz = static_cast<double>(k0) * df_hz;
      line.bin_amplitude = amplitude(k0);
      line.amplitude =
          spec.correct_scalloping
              ? line.bin_amplitude /
                    window_kernel(spec.window, line.freq_hz / df_hz - static_cast<double>(k0))
              : line.bin_amplitude;
      const std::size_t b = static_cast<std::size_t>(spec.band_bins);
      const std::size_t lo = k0 >= b ? k0 - b : 0;
      const std::size_t hi = std::min(n_bins - 1, k0 + b);
      double s = 0.0;
      for (std::size_t k = lo; k <= hi; ++k) s += density(k);
      line.band_mean_square = s * df_hz;
      line.band_rms = std::sqrt(line.band_mean_square);
      line.nominal_freq_hz = line.freq_hz;
      line.nominal_amplitude = line.bin_amplitude;
      line.nominal_band_rms = line.band_rms;
      out.push_back(line);
    }
  }
  return out;
}

double radial(double a, double b) noexcept { return std::hypot(a, b); }

}  // namespace damprig::analysis
