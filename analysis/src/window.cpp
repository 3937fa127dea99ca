#include "damprig/analysis/window.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include "damprig/analysis/statistics.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::analysis {

WindowKind window_kind_from_string(const std::string& name) {
  if (name == "rectangular" || name == "boxcar") return WindowKind::kRectangular;
  if (name == "hann") return WindowKind::kHann;
  if (name == "hamming") return WindowKind::kHamming;
  if (name == "blackman") return WindowKind::kBlackman;
  if (name == "blackmanharris") return WindowKind::kBlackmanHarris;
  if (name == "flattop") return WindowKind::kFlatTop;
  throw ConfigError(
      fmt::format("window '{}': must be one of rectangular, boxcar, hann, hamming, blackman, "
                  "blackmanharris, flattop",
                  name));
}

const char* to_string(WindowKind kind) noexcept {
  switch (kind) {
    case WindowKind::kRectangular:
      return "boxcar";
    case WindowKind::kHann:
      return "hann";
    case WindowKind::kHamming:
      return "hamming";
    case WindowKind::kBlackman:
      return "blackman";
    case WindowKind::kBlackmanHarris:
      return "blackmanharris";
    case WindowKind::kFlatTop:
      return "flattop";
  }
  return "?";
}

std::vector<double> cosine_sum_coefficients(WindowKind kind) {
  switch (kind) {
    case WindowKind::kRectangular:
      return {1.0};
    case WindowKind::kHann:
      return {0.5, 0.5};
    case WindowKind::kHamming:
      return {0.54, 0.46};
    case WindowKind::kBlackman:
      return {0.42, 0.50, 0.08};
    case WindowKind::kBlackmanHarris:
      return {0.35875, 0.48829, 0.14128, 0.01168};
    case WindowKind::kFlatTop:
      return {0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368};
  }
  return {1.0};
}

double window_kernel(WindowKind kind, double x) noexcept {
  // W(x) = sum_m a_m (sinc(x - m) + sinc(x + m)) / 2 over m >= 1, plus a_0 sinc(x): the DTFT
  // of the cosine sum, each cosine a pair of shifted Dirichlet kernels (large-N limit).
  const auto sinc = [](double u) {
    return std::fabs(u) < 1e-12 ? 1.0 : std::sin(std::numbers::pi * u) / (std::numbers::pi * u);
  };
  const auto a = cosine_sum_coefficients(kind);
  double w = a[0] * sinc(x);
  for (std::size_t m = 1; m < a.size(); ++m) {
    const double dm = static_cast<double>(m);
    w += 0.5 * a[m] * (sinc(x - dm) + sinc(x + dm));
  }
  return std::fabs(w) / a[0];
}

std::vector<double> make_window(WindowKind kind, std::size_t n, bool periodic) {
  DAMPRIG_CHECK(n >= 1, "make_window: length must be >= 1");
  if (n == 1) return {1.0};
  if (kind == WindowKind::kRectangular) return std::vector<double>(n, 1.0);
  const std::vector<double> a = cosine_sum_coefficients(kind);
  // scipy extends the periodic window by one point and truncates it.
  const std::size_t m = periodic ? n + 1 : n;
  // numpy.linspace(-pi, pi, m): start + i * step, the last point set exactly to stop.
  const double step = 2.0 * std::numbers::pi / static_cast<double>(m - 1);
  std::vector<double> w(n);
  // The m-point window is symmetric: compute the first half and mirror it (half the cosines,
  // which dominate building an hour-long window).
  const std::size_t half = (m + 1) / 2;
  for (std::size_t i = 0; i < std::min(half, n); ++i) {
    const double phi =
        i == m - 1 ? std::numbers::pi : static_cast<double>(i) * step - std::numbers::pi;
    double v = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      v += a[k] * std::cos(static_cast<double>(k) * phi);
    }
    w[i] = v;
  }
  for (std::size_t i = half; i < n; ++i) w[i] = w[m - 1 - i];
  return w;
}

WindowGenerator::WindowGenerator(WindowKind kind, std::size_t n, bool periodic) : n_(n) {
  DAMPRIG_CHECK(n >= 1, "WindowGenerator: length must be >= 1");
  const auto a = cosine_sum_coefficients(kind);
  for (std::size_t k = 0; k < a.size(); ++k) a_.push_back(k % 2 ? -a[k] : a[k]);
  d_ = periodic ? n : std::max<std::size_t>(n - 1, 1);
  while ((std::size_t{1} << (2 * shift_)) < d_) ++shift_;
  const std::size_t lo = std::size_t{1} << shift_;
  const std::size_t hi = d_ / lo + 1;
  const double w = 2.0 * std::numbers::pi / static_cast<double>(d_);
  c_lo_.resize(lo);
  s_lo_.resize(lo);
  for (std::size_t r = 0; r < lo; ++r) {
    c_lo_[r] = std::cos(w * static_cast<double>(r));
    s_lo_[r] = std::sin(w * static_cast<double>(r));
  }
  c_hi_.resize(hi);
  s_hi_.resize(hi);
  for (std::size_t q = 0; q < hi; ++q) {
    // (q lo) mod d_ keeps the angle in [0, 2 pi) where cos and sin are most accurate.
    const double j = static_cast<double>((q * lo) % d_);
    c_hi_[q] = std::cos(w * j);
    s_hi_[q] = std::sin(w * j);
  }
}

void WindowGenerator::fill(std::size_t first, std::span<double> out) const noexcept {
  if (n_ == 1 || a_.size() == 1) {
    std::fill(out.begin(), out.end(), n_ == 1 ? 1.0 : a_[0]);
    return;
  }
  const std::size_t mask = (std::size_t{1} << shift_) - 1;
  std::array<std::size_t, 8> j{}, step{};
  const std::size_t nk = a_.size();
  for (std::size_t k = 1; k < nk; ++k) {
    j[k] = (k * (first % d_)) % d_;
    step[k] = k % d_;  // k may exceed a tiny period (n = 2 symmetric: d = 1)
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    double v = a_[0];
    for (std::size_t k = 1; k < nk; ++k) {
      const std::size_t q = j[k] >> shift_, r = j[k] & mask;
      v += a_[k] * (c_hi_[q] * c_lo_[r] - s_hi_[q] * s_lo_[r]);
      j[k] += step[k];
      if (j[k] >= d_) j[k] -= d_;
    }
    out[i] = v;
  }
}

WindowFactors WindowGenerator::factors() const {
  std::vector<double> piece(std::min<std::size_t>(n_, 8192));
  // Neumaier summation of the pieces' pairwise sums.
  double s1 = 0, c1 = 0, s2 = 0, c2 = 0;
  auto add = [](double& s, double& c, double v) {
    const double t = s + v;
    c += std::fabs(s) >= std::fabs(v) ? (s - t) + v : (v - t) + s;
    s = t;
  };
  for (std::size_t i = 0; i < n_; i += piece.size()) {
    const std::size_t k = std::min(piece.size(), n_ - i);
    std::span<double> p(piece.data(), k);
    fill(i, p);
    add(s1, c1, pairwise_sum(p));
    add(s2, c2, sum_of_squares(p));
  }
  WindowFactors f;
  const double m = static_cast<double>(n_);
  f.sum = s1 + c1;
  f.sum_squares = s2 + c2;
  f.coherent_gain = f.sum / m;
  f.amplitude_correction = m / f.sum;
  f.energy_correction = std::sqrt(m / f.sum_squares);
  f.enbw_bins = m * f.sum_squares / (f.sum * f.sum);
  return f;
}

WindowFactors window_factors(const std::vector<double>& w) {
  WindowFactors f;
  const double m = static_cast<double>(w.size());
  f.sum = pairwise_sum(w);
  f.sum_squares = sum_of_squares(w);
  f.coherent_gain = f.sum / m;
  f.amplitude_correction = m / f.sum;
  f.energy_correction = std::sqrt(m / f.sum_squares);
  f.enbw_bins = m * f.sum_squares / (f.sum * f.sum);
  return f;
}

}  // namespace damprig::analysis
