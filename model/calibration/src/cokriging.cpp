#include "damprig/calibration/cokriging.hpp"

#include <cmath>
#include <vector>

#include "damprig/common/errors.hpp"

namespace damprig::calibration {

TwoLevelGp TwoLevelGp::single(GaussianProcess gp) {
  TwoLevelGp t;
  t.low_ = std::move(gp);
  return t;
}

double TwoLevelGp::noise_variance() const noexcept {
  return delta_ ? delta_->hyper().noise_variance : low_.hyper().noise_variance;
}

TwoLevelGp TwoLevelGp::fit(std::span<const double> x_lo, std::span<const double> y_lo,
                           std::span<const double> x_hi, std::span<const double> y_hi, int d) {
  DAMPRIG_CHECK(d >= 1 && y_hi.size() >= 2 && x_hi.size() == y_hi.size() * static_cast<std::size_t>(d),
                "TwoLevelGp::fit: inconsistent sizes");
  TwoLevelGp t;
  t.low_ = GaussianProcess::fit(x_lo, d, y_lo);
  std::vector<double> m_lo(y_hi.size()), v_lo(y_hi.size());
  t.low_.predict(x_hi, m_lo, v_lo);

  std::vector<double> r(y_hi.size());
  auto residual = [&](double rho) {
    for (std::size_t i = 0; i < r.size(); ++i) r[i] = y_hi[i] - rho * m_lo[i];
  };
  auto loglik = [&](double rho) {
    residual(rho);
    return GaussianProcess::fit(x_hi, d, r).hyper().log_likelihood_y;
  };
  // Coarse scan, then golden section around the best node: the likelihood in rho can have a
  // second mode (rho near 0: "the cheap level says nothing"), which a local search alone
  // could settle on.
  constexpr double kLo = -4.0, kHi = 4.0, kStep = 0.5;
  double best_rho = 1.0, best = loglik(1.0);
  for (double rho = kLo; rho <= kHi + 1e-12; rho += kStep) {
    const double v = loglik(rho);
    if (v > best) best = v, best_rho = rho;
  }
  double a = std::max(kLo, best_rho - kStep), b = std::min(kHi, best_rho + kStep);
  constexpr double kGolden = 0.6180339887498949;
  double c = b - kGolden * (b - a), e = a + kGolden * (b - a);
  double fc = loglik(c), fe = loglik(e);
  for (int it = 0; it < 24; ++it) {
    if (fc > fe) {
      b = e, e = c, fe = fc;
      c = b - kGolden * (b - a), fc = loglik(c);
    } else {
      a = c, c = e, fc = fe;
      e = a + kGolden * (b - a), fe = loglik(e);
    }
  }
  const double rho = fc > fe ? c : e;
  if (std::max(fc, fe) > best) best_rho = rho;
  t.rho_ = best_rho;
  residual(best_rho);
  t.delta_ = GaussianProcess::fit(x_hi, d, r);
  return t;
}

void TwoLevelGp::predict(std::span<const double> points, std::span<double> mean,
                         std::span<double> variance) const {
  low_.predict(points, mean, variance);
  if (!delta_) return;
  std::vector<double> md(mean.size()), vd(mean.size());
  delta_->predict(points, md, vd);
  for (std::size_t i = 0; i < mean.size(); ++i) {
    mean[i] = rho_ * mean[i] + md[i];
    variance[i] = rho_ * rho_ * variance[i] + vd[i];
  }
}

}  // namespace damprig::calibration
