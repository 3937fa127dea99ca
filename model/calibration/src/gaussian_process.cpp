#include "damprig/calibration/gaussian_process.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "damprig/common/errors.hpp"
#include "nelder_mead.hpp"

namespace damprig::calibration {
namespace {

constexpr double kSqrt5 = 2.23606797749978969640;
// Hyper-parameter box (in standardised y units and unit-cube x): length scales from 1/40 of
// the range (finer cannot be resolved by ~100 points in 2-4 dimensions) to 20 ranges (a flat
// direction); nugget from 1e-8 (deterministic simulator, kept for conditioning) to 4 (pure noise).
constexpr double kLogLenMin = -3.689, kLogLenMax = 2.996;
constexpr double kLogSfMin = -4.6, kLogSfMax = 4.6;
constexpr double kLogNoiseMin = -18.4, kLogNoiseMax = 1.386;

double matern52(double r) noexcept {
  const double s = kSqrt5 * r;
  return (1.0 + s + s * s / 3.0) * std::exp(-s);
}

}  // namespace

struct GaussianProcess::Impl {
  int d = 0;
  GpHyperParameters hyper;
  double y_mean = 0.0, y_scale = 1.0;  // standardisation of the pooled means
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> x;  // unique points, n x d
  Eigen::VectorXd alpha;  // K^-1 (ybar - 0), standardised
  Eigen::LLT<Eigen::MatrixXd> llt;
  std::vector<double> inv_len;  // 1 / l_k
  double sf2 = 1.0;             // standardised signal variance

  double kernel(const double* a, const double* b) const noexcept {
    double r2 = 0.0;
    for (int k = 0; k < d; ++k) {
      const double t = (a[k] - b[k]) * inv_len[static_cast<std::size_t>(k)];
      r2 += t * t;
    }
    return sf2 * matern52(std::sqrt(r2));
  }
};

GaussianProcess::GaussianProcess() : impl_(std::make_unique<Impl>()) {}
GaussianProcess::~GaussianProcess() = default;
GaussianProcess::GaussianProcess(GaussianProcess&&) noexcept = default;
GaussianProcess& GaussianProcess::operator=(GaussianProcess&&) noexcept = default;

int GaussianProcess::dimension() const noexcept { return impl_->d; }
const GpHyperParameters& GaussianProcess::hyper() const noexcept { return impl_->hyper; }

GaussianProcess GaussianProcess::fit(std::span<const double> x, int d, std::span<const double> y) {
  const std::size_t n_obs = y.size();
  DAMPRIG_CHECK(d >= 1 && n_obs >= 2 && x.size() == n_obs * static_cast<std::size_t>(d),
                "GaussianProcess::fit: inconsistent sizes");

  // Pool replicates: identical inputs become one point with a count, mean and scatter.
  std::map<std::vector<double>, std::vector<double>> groups;
  for (std::size_t i = 0; i < n_obs; ++i) {
    std::vector<double> key(x.begin() + static_cast<std::ptrdiff_t>(i * d),
                            x.begin() + static_cast<std::ptrdiff_t>((i + 1) * d));
    groups[key].push_back(y[i]);
  }
  const auto n = static_cast<Eigen::Index>(groups.size());
  Eigen::MatrixXd ux(n, d);
  Eigen::VectorXd ybar(n), count(n);
  double within_ss = 0.0, within_dof = 0.0;
  {
    Eigen::Index i = 0;
    for (const auto& [key, vals] : groups) {
      for (int k = 0; k < d; ++k) ux(i, k) = key[static_cast<std::size_t>(k)];
      double s = 0.0;
      for (double v : vals) s += v;
      ybar(i) = s / static_cast<double>(vals.size());
      count(i) = static_cast<double>(vals.size());
      for (double v : vals) within_ss += (v - ybar(i)) * (v - ybar(i));
      within_dof += static_cast<double>(vals.size()) - 1.0;
      ++i;
    }
  }
  // Standardise on the pooled means (the scale of the response surface).
  const double mean = ybar.mean();
  double scale = std::sqrt((ybar.array() - mean).square().sum() / std::max<double>(1.0, n - 1.0));
  if (!(scale > 1e-300)) {
    scale = std::sqrt(within_ss / std::max(1.0, within_dof));
    if (!(scale > 1e-300)) scale = std::max(std::abs(mean), 1.0) * 1e-12;
  }
  const Eigen::VectorXd z = (ybar.array() - mean) / scale;
  const double within_z = within_ss / (scale * scale);

  // Pairwise scaled squared distances per dimension, reused by every objective call.
  std::vector<Eigen::MatrixXd> sq(static_cast<std::size_t>(d), Eigen::MatrixXd(n, n));
  for (int k = 0; k < d; ++k) {
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) {
        const double t = ux(i, k) - ux(j, k);
        sq[static_cast<std::size_t>(k)](i, j) = t * t;
      }
    }
  }
  Eigen::MatrixXd kmat(n, n);
  Eigen::LLT<Eigen::MatrixXd> llt;
  // Negative log marginal likelihood of the pooled means plus the within-replicate scatter,
  // plus log-normal priors on the length scales (median 0.3, sd 1.5 in ln) that keep a
  // direction the data do not resolve from collapsing to a tiny length scale.
  auto objective = [&](const std::vector<double>& h) {
    double penalty = 0.0;
    auto clamp = [&](double v, double lo, double hi) {
      if (v < lo) penalty += (lo - v) * (lo - v) * 100.0;
      if (v > hi) penalty += (v - hi) * (v - hi) * 100.0;
      return std::clamp(v, lo, hi);
    };
    std::vector<double> inv_l2(static_cast<std::size_t>(d));
    double prior = 0.0;
    for (int k = 0; k < d; ++k) {
      const double ll = clamp(h[static_cast<std::size_t>(k)], kLogLenMin, kLogLenMax);
      inv_l2[static_cast<std::size_t>(k)] = std::exp(-2.0 * ll);
      const double t = (ll - std::log(0.3)) / 1.5;
      prior += 0.5 * t * t;
    }
    const double sf2 = std::exp(clamp(h[static_cast<std::size_t>(d)], kLogSfMin, kLogSfMax));
    const double sn2 =
        std::exp(clamp(h[static_cast<std::size_t>(d) + 1], kLogNoiseMin, kLogNoiseMax));
    kmat.setZero();
    for (int k = 0; k < d; ++k)
      kmat.noalias() += inv_l2[static_cast<std::size_t>(k)] * sq[static_cast<std::size_t>(k)];
    kmat = kmat.array().sqrt().unaryExpr([](double r) { return matern52(r); }).matrix() * sf2;
    kmat.diagonal().array() += sn2 / count.array() + 1e-10 * sf2;
    llt.compute(kmat);
    if (llt.info() != Eigen::Success) return 1e30;
    const Eigen::VectorXd a = llt.solve(z);
    const double logdet = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
    const double nll_means = 0.5 * z.dot(a) + 0.5 * logdet;
    const double nll_within = 0.5 * (within_dof * std::log(sn2) + within_z / sn2);
    return nll_means + nll_within + prior + penalty;
  };

  // Several starts: smooth and long, short and wiggly, noisy.
  std::vector<std::vector<double>> starts;
  for (double l : {0.3, 1.0, 0.1}) {
    for (double noise : {1e-3, 0.1}) {
      std::vector<double> h(static_cast<std::size_t>(d), std::log(l));
      h.push_back(0.0);
      h.push_back(std::log(noise));
      starts.push_back(std::move(h));
    }
  }
  detail::NelderMeadResult best{{}, std::numeric_limits<double>::infinity()};
  for (const auto& s : starts) {
    auto r = detail::nelder_mead(objective, s, 0.7, 150 * (d + 2));
    r = detail::nelder_mead(objective, r.x, 0.2, 60 * (d + 2));  // restart: escapes collapse
    if (r.value < best.value) best = std::move(r);
  }

  GaussianProcess gp;
  auto& im = *gp.impl_;
  im.d = d;
  im.y_mean = mean;
  im.y_scale = scale;
  im.inv_len.resize(static_cast<std::size_t>(d));
  im.hyper.length_scales.resize(static_cast<std::size_t>(d));
  for (int k = 0; k < d; ++k) {
    const double l =
        std::exp(std::clamp(best.x[static_cast<std::size_t>(k)], kLogLenMin, kLogLenMax));
    im.hyper.length_scales[static_cast<std::size_t>(k)] = l;
    im.inv_len[static_cast<std::size_t>(k)] = 1.0 / l;
  }
  im.sf2 = std::exp(std::clamp(best.x[static_cast<std::size_t>(d)], kLogSfMin, kLogSfMax));
  const double sn2 =
      std::exp(std::clamp(best.x[static_cast<std::size_t>(d) + 1], kLogNoiseMin, kLogNoiseMax));
  im.hyper.signal_variance = im.sf2 * scale * scale;
  im.hyper.noise_variance = sn2 * scale * scale;
  im.hyper.mean = mean;
  im.hyper.log_marginal_likelihood = -best.value;
  // z = (y - mean) / scale: every observation (pooled mean or within-point deviation)
  // contributes one factor 1 / scale to the density of y.
  im.hyper.log_likelihood_y = -best.value - static_cast<double>(n_obs) * std::log(scale);

  // Row-major copy so kernel() reads each point's coordinates contiguously.
  im.x = ux;
  Eigen::MatrixXd kf(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j)
      kf(i, j) = im.kernel(im.x.row(i).data(), im.x.row(j).data());
  }
  kf.diagonal().array() += sn2 / count.array() + 1e-10 * im.sf2;
  im.llt.compute(kf);
  DAMPRIG_CHECK(im.llt.info() == Eigen::Success, "GP covariance is not positive definite");
  im.alpha = im.llt.solve(z);
  return gp;
}

void GaussianProcess::predict(std::span<const double> points, std::span<double> mean,
                              std::span<double> variance) const {
  const auto& im = *impl_;
  const auto m = static_cast<Eigen::Index>(mean.size());
  DAMPRIG_CHECK(
      points.size() == static_cast<std::size_t>(m * im.d) && variance.size() == mean.size(),
      "GaussianProcess::predict: inconsistent sizes");
  const Eigen::Index n = im.x.rows();
  Eigen::MatrixXd ks(n, m);
  for (Eigen::Index j = 0; j < m; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) {
      ks(i, j) = im.kernel(im.x.row(i).data(), points.data() + j * im.d);
    }
  }
  const Eigen::VectorXd mu = ks.transpose() * im.alpha;
  im.llt.matrixL().solveInPlace(ks);
  const double s2 = im.y_scale * im.y_scale;
  for (Eigen::Index j = 0; j < m; ++j) {
    mean[static_cast<std::size_t>(j)] = im.y_mean + im.y_scale * mu(j);
    variance[static_cast<std::size_t>(j)] = std::max(0.0, im.sf2 - ks.col(j).squaredNorm()) * s2;
  }
}

}  // namespace damprig::calibration
