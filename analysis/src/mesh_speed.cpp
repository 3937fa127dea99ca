#include "damprig/analysis/mesh_speed.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include "damprig/common/numbers.hpp"

namespace damprig::analysis {
namespace {

double median_of(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

const SpectrumSlice* ChannelSlices::find(std::size_t k) const noexcept {
  for (const auto& s : slices) {
    if (s.contains(k)) return &s;
  }
  return nullptr;
}

double ChannelSlices::amplitude(std::size_t k) const noexcept {
  const auto* s = find(k);
  return s ? s->amplitude[k - s->first_bin] : kNaN;
}

double ChannelSlices::density(std::size_t k) const noexcept {
  const auto* s = find(k);
  return s ? s->density[k - s->first_bin] : kNaN;
}

std::pair<std::size_t, std::size_t> search_window_bins(double f_hz, double fraction, double df_hz,
                                                       std::size_t margin_bins,
                                                       std::size_t n_bins) noexcept {
  const double lo = std::floor(f_hz * (1.0 - fraction) / df_hz) - static_cast<double>(margin_bins);
  const double hi = std::ceil(f_hz * (1.0 + fraction) / df_hz) + static_cast<double>(margin_bins);
  const auto b = static_cast<std::size_t>(std::max(0.0, lo));
  const auto e = static_cast<std::size_t>(std::clamp(hi + 1.0, 0.0, static_cast<double>(n_bins)));
  return {std::min(b, e), e};
}

double peak_offset_bins(WindowKind window, double left, double centre, double right) noexcept {
  if (!(centre > 0) || !std::isfinite(left) || !std::isfinite(right) || !std::isfinite(centre))
    return 0.0;
  const double side = std::max(left, right);
  const double sign = right >= left ? 1.0 : -1.0;
  // W(1 - d) / W(d) grows monotonically from W(1)/W(0) at d = 0 to 1 at d = 0.5.
  const double target = std::clamp(side / centre, 0.0, 1.0);
  auto ratio = [window](double d) {
    return window_kernel(window, 1.0 - d) / window_kernel(window, d);
  };
  double lo = 0.0, hi = 0.5;
  if (target <= ratio(0.0)) return 0.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ratio(mid) < target ? lo : hi) = mid;
  }
  return sign * 0.5 * (lo + hi);
}

MeshSpeedEstimate estimate_mesh_speed(const MeshSpeedSearch& s,
                                      const std::vector<ChannelSlices>& channels) {
  MeshSpeedEstimate est;
  const double f0 = s.nominal_gmf_hz;
  double df_min = std::numeric_limits<double>::infinity();
  for (const auto& c : channels) df_min = std::min(df_min, c.df_hz);
  if (!(f0 > 0) || !(df_min > 0) || !std::isfinite(df_min)) {
    est.reason = "no gear-mesh frequency or spectrum to search";
    return est;
  }
  // Harmonics whose whole search window every channel holds.
  int h_max = 0;
  for (int h = 1; h <= s.harmonics; ++h) {
    bool all = true;
    for (const auto& c : channels) {
      const auto [b, e] = search_window_bins(h * f0, s.search_fraction, c.df_hz, 1,
                                             std::numeric_limits<std::size_t>::max());
      const SpectrumSlice* sl =
          h <= c.harmonics ? &c.slices[static_cast<std::size_t>(h - 1)] : nullptr;
      all = all && sl && sl->first_bin <= b && sl->end_bin() >= e;
    }
    if (!all) break;
    h_max = h;
  }
  if (h_max == 0) {
    est.reason = "the mesh frequency's search window lies outside the spectrum";
    return est;
  }

  // Noise of each (channel, harmonic): median density over its search window.
  const std::size_t nc = channels.size();
  std::vector<double> noise(nc * static_cast<std::size_t>(h_max));
  for (std::size_t c = 0; c < nc; ++c) {
    for (int h = 1; h <= h_max; ++h) {
      const auto& sl = channels[c].slices[static_cast<std::size_t>(h - 1)];
      const double m = median_of(sl.density);
      noise[c * static_cast<std::size_t>(h_max) + static_cast<std::size_t>(h - 1)] =
          m > 0 ? m : std::numeric_limits<double>::min();
    }
  }

  // 1. Grid search of the ratio.
  const double step = 0.25 * df_min / (h_max * f0);
  const auto n_grid = static_cast<std::size_t>(std::ceil(2.0 * s.search_fraction / step)) + 1;
  double best_score = -1.0, best_rho = 1.0;
  for (std::size_t g = 0; g < n_grid; ++g) {
    const double rho = 1.0 - s.search_fraction + static_cast<double>(g) * step;
    double score = 0.0;
    for (std::size_t c = 0; c < nc; ++c) {
      for (int h = 1; h <= h_max; ++h) {
        const double x = h * f0 * rho / channels[c].df_hz;
        const auto k = static_cast<std::size_t>(std::llround(x));
        double p = 0.0;
        for (std::size_t j = k - 1; j <= k + 1; ++j) {
          const double d = channels[c].density(j);
          if (std::isfinite(d)) p += d;
        }
        score += p / noise[c * static_cast<std::size_t>(h_max) + static_cast<std::size_t>(h - 1)];
      }
    }
    if (score > best_score) {
      best_score = score;
      best_rho = rho;
    }
  }

  // 2. Refine each line at the best ratio.
  const double min_snr = std::pow(10.0, s.min_snr_db / 10.0);
  double sw = 0.0, swx = 0.0;
  std::vector<std::pair<double, double>> lines;  // (ratio, weight)
  for (std::size_t c = 0; c < nc; ++c) {
    const auto& ch = channels[c];
    for (int h = 1; h <= h_max; ++h) {
      const double x = h * f0 * best_rho / ch.df_hz;
      auto k = static_cast<std::size_t>(std::llround(x));
      // The local maximum within +-1 bin of the grid's position.
      std::size_t kb = k;
      for (std::size_t j = k - 1; j <= k + 1; ++j) {
        if (ch.amplitude(j) > ch.amplitude(kb)) kb = j;
      }
      k = kb;
      const double a_l = ch.amplitude(k - 1), a_c = ch.amplitude(k), a_r = ch.amplitude(k + 1);
      if (!(a_c >= a_l && a_c >= a_r)) continue;  // the maximum sits on the slice edge
      const double snr =
          ch.density(k) /
          noise[c * static_cast<std::size_t>(h_max) + static_cast<std::size_t>(h - 1)];
      if (!(snr >= min_snr)) continue;
      const double d = peak_offset_bins(s.window, a_l, a_c, a_r);
      const double rho = (static_cast<double>(k) + d) * ch.df_hz / (h * f0);
      if (std::fabs(rho - 1.0) > s.search_fraction) continue;
      // sigma_rho = sigma_d df / (h f0), sigma_d = 1 / sqrt(snr).
      const double sigma = ch.df_hz / (h * f0 * std::sqrt(snr));
      const double w = 1.0 / (sigma * sigma);
      lines.emplace_back(rho, w);
      sw += w;
      swx += w * rho;
      est.best_snr_db = std::max(est.best_snr_db, 10.0 * std::log10(snr));
    }
  }
  if (lines.empty()) {
    est.reason = fmt::format(
        "no gear-mesh line stands {:g} dB above the noise within +-{:g} % of the nominal speed",
        s.min_snr_db, 100.0 * s.search_fraction);
    return est;
  }
  // 3. Inverse-variance mean, and the larger of the bound and the scatter.
  est.found = true;
  est.lines = static_cast<int>(lines.size());
  est.ratio = swx / sw;
  double sigma = 1.0 / std::sqrt(sw);
  if (lines.size() >= 2) {
    double ss = 0.0;
    for (const auto& [r, w] : lines) ss += w * (r - est.ratio) * (r - est.ratio);
    const double scatter = std::sqrt(ss / sw / static_cast<double>(lines.size() - 1));
    sigma = std::max(sigma, scatter);
  }
  est.ratio_sigma = sigma;
  return est;
}

}  // namespace damprig::analysis
