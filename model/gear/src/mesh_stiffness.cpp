#include "damprig/gear/mesh_stiffness.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::gear {

MeshStiffness MeshStiffness::from_pair(double eps, const std::function<double(double)>& k_pair,
                                       int points) {
  DAMPRIG_CHECK(eps > 1.0 && eps < 3.0 && points >= 2, "contact ratio in (1,3), >= 2 points");
  MeshStiffness s;
  const double exit = eps - std::floor(eps);
  s.breaks_ = {0.0};
  if (exit > 1e-9 && exit < 1.0 - 1e-9) s.breaks_.push_back(exit);
  // Sum of the pairs whose local coordinate s = u + j lies inside [0, eps).
  auto total = [&](double u) {
    double k = 0;
    for (int j = 0; j < 3; ++j) {
      const double sp = u + j;
      if (sp >= 0.0 && sp < eps) k += k_pair(sp);
    }
    return k;
  };
  for (int seg = 0; seg < s.n_segments(); ++seg) {
    const double lo = s.breaks_[static_cast<std::size_t>(seg)];
    const double hi = s.segment_end(seg);
    // Sample one-sided limits at the ends so each segment is smooth on its closure.
    const double inset = 1e-9 * (hi - lo);
    std::vector<double> tab(static_cast<std::size_t>(points));
    for (int i = 0; i < points; ++i) {
      double u = lo + (hi - lo) * i / (points - 1);
      u = std::clamp(u, lo + inset, hi - inset);
      tab[static_cast<std::size_t>(i)] = total(u);
    }
    s.tables_.push_back(std::move(tab));
  }
  s.finalize();
  return s;
}

MeshStiffness MeshStiffness::rectangular(double k_single, double k_double, double d) {
  MeshStiffness s;
  if (d <= 0.0 || d >= 1.0) {
    s.breaks_ = {0.0};
    s.tables_ = {{k_single, k_single}};
  } else {
    s.breaks_ = {0.0, d};
    s.tables_ = {{k_double, k_double}, {k_single, k_single}};
  }
  s.finalize();
  return s;
}

MeshStiffness MeshStiffness::sinusoidal(double k_mean, double eps) {
  MeshStiffness s;
  s.kind_ = Kind::kSinusoid;
  s.k_mean_ = k_mean;
  s.eps_ = eps;
  s.breaks_ = {0.0};
  s.tables_ = {{k_mean, k_mean}};
  s.finalize();
  return s;
}

MeshStiffness MeshStiffness::constant(double k) { return rectangular(k, k, 0.0); }

double MeshStiffness::segment_end(int seg) const noexcept {
  return seg + 1 < n_segments() ? breaks_[static_cast<std::size_t>(seg + 1)] : 1.0;
}

int MeshStiffness::segment_of(double u) const noexcept {
  int seg = 0;
  for (int j = 1; j < n_segments(); ++j) {
    if (u >= breaks_[static_cast<std::size_t>(j)]) seg = j;
  }
  return seg;
}

StiffnessSample MeshStiffness::eval(int seg, double u) const noexcept {
  if (kind_ == Kind::kSinusoid) {
    return {k_mean_ * (1.0 + eps_ * std::cos(kTwoPi * u)),
            -k_mean_ * eps_ * kTwoPi * std::sin(kTwoPi * u)};
  }
  const auto& tab = tables_[static_cast<std::size_t>(seg)];
  const double lo = breaks_[static_cast<std::size_t>(seg)];
  const double hi = segment_end(seg);
  const int n = static_cast<int>(tab.size());
  const double pos = (u - lo) / (hi - lo) * (n - 1);
  if (pos <= 0.0) return {tab.front(), 0.0};
  if (pos >= n - 1) return {tab.back(), 0.0};
  const int i = std::min(static_cast<int>(pos), n - 2);
  const double w = pos - i;
  const double k0 = tab[static_cast<std::size_t>(i)], k1 = tab[static_cast<std::size_t>(i + 1)];
  return {k0 + w * (k1 - k0), (k1 - k0) * (n - 1) / (hi - lo)};
}

double MeshStiffness::harmonic(int n) const {
  constexpr int kN = 20000;
  std::complex<double> acc{0.0, 0.0};
  for (int i = 0; i < kN; ++i) {
    const double u = (i + 0.5) / kN;
    const double k = eval(segment_of(u), u).k;
    acc += k * std::polar(1.0, -kTwoPi * n * u);
  }
  return 2.0 * std::abs(acc) / kN;
}

void MeshStiffness::finalize() {
  constexpr int kN = 20000;
  double sum = 0;
  max_ = -1e300;
  min_ = 1e300;
  for (int i = 0; i < kN; ++i) {
    const double u = (i + 0.5) / kN;
    const double k = eval(segment_of(u), u).k;
    sum += k;
    max_ = std::max(max_, k);
    min_ = std::min(min_, k);
  }
  mean_ = sum / kN;
}

}  // namespace damprig::gear
