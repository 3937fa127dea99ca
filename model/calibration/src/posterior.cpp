#include "posterior.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <numeric>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <fmt/format.h>

#include "damprig/calibration/design.hpp"

namespace damprig::calibration::detail {

double log_residual_density(double r, double s2, double nu) noexcept {
  if (nu <= 0.0) return -0.5 * std::log(2.0 * std::numbers::pi * s2) - 0.5 * r * r / s2;
  return std::lgamma(0.5 * (nu + 1.0)) - std::lgamma(0.5 * nu) -
         0.5 * std::log(nu * std::numbers::pi * s2) -
         0.5 * (nu + 1.0) * std::log1p(r * r / (nu * s2));
}

void Surrogate::log_likelihood(const std::vector<double>& points, std::vector<double>& out,
                               std::vector<double>* score) const {
  const std::size_t m = points.size() / static_cast<std::size_t>(d);
  out.assign(m, 0.0);
  if (score) score->assign(m, 0.0);
  std::vector<double> mean(m), var(m);
  for (std::size_t j = 0; j < targets.size(); ++j) {
    gps[j]->predict(points, mean, var);
    for (std::size_t i = 0; i < m; ++i) {
      const double s2 = targets[j].fixed_var + var[i];
      out[i] += log_residual_density(targets[j].ybar - mean[i], s2, nu);
      if (score) (*score)[i] += var[i] / s2;
    }
  }
}

namespace {

void normalise(PosteriorSample& p) {
  const double top = *std::max_element(p.log_post.begin(), p.log_post.end());
  p.weights.resize(p.log_post.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < p.log_post.size(); ++i) {
    p.weights[i] = std::exp(p.log_post[i] - top);
    sum += p.weights[i];
  }
  for (double& w : p.weights) w /= sum;
}

}  // namespace

PosteriorSample grid_posterior(const Surrogate& s, int g) {
  PosteriorSample p;
  p.d = s.d;
  p.grid = true;
  p.grid_points = g;
  std::size_t total = 1;
  for (int k = 0; k < s.d; ++k) total *= static_cast<std::size_t>(g);
  p.points.resize(total * static_cast<std::size_t>(s.d));
  // Cell centres: each node stands for an equal share of the box, so weights are masses.
  for (std::size_t i = 0; i < total; ++i) {
    std::size_t rest = i;
    for (int k = 0; k < s.d; ++k) {
      p.points[i * static_cast<std::size_t>(s.d) + static_cast<std::size_t>(k)] =
          (static_cast<double>(rest % static_cast<std::size_t>(g)) + 0.5) / g;
      rest /= static_cast<std::size_t>(g);
    }
  }
  s.log_likelihood(p.points, p.log_post);
  normalise(p);
  p.method = s.d == 1 ? fmt::format("grid {}", g) : fmt::format("grid {}x{}", g, g);
  return p;
}

PosteriorSample mcmc_posterior(const Surrogate& s, int samples, std::vector<double> start,
                               std::uint64_t seed) {
  // Adaptive Metropolis (Haario et al. 2001): the proposal covariance is (2.38^2 / d) times
  // the chain's covariance, re-estimated during burn-in, then frozen so the kept chain is a
  // proper Markov chain. Uniform prior: proposals outside the unit box are rejected.
  const int d = s.d;
  const int burn = std::max(2000, samples / 2);
  Rng rng(seed);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Identity(d, d) * (0.05 * 0.05);
  Eigen::LLT<Eigen::MatrixXd> chol(cov);
  Eigen::MatrixXd lmat = chol.matrixL();
  std::vector<double> x = std::move(start), y(static_cast<std::size_t>(d)), lp(1), lpy(1);
  s.log_likelihood(x, lp);
  double cur = lp[0];
  PosteriorSample p;
  p.d = d;
  p.method = fmt::format("mcmc {}", samples);
  Eigen::VectorXd mean_acc = Eigen::VectorXd::Zero(d);
  Eigen::MatrixXd sq_acc = Eigen::MatrixXd::Zero(d, d);
  int n_acc = 0;
  Eigen::VectorXd z(d);
  for (int it = 0; it < burn + samples; ++it) {
    for (int k = 0; k < d; ++k) z(k) = rng.normal();
    const Eigen::VectorXd step = lmat * z;
    bool inside = true;
    for (int k = 0; k < d; ++k) {
      y[static_cast<std::size_t>(k)] = x[static_cast<std::size_t>(k)] + step(k);
      inside =
          inside && y[static_cast<std::size_t>(k)] >= 0.0 && y[static_cast<std::size_t>(k)] <= 1.0;
    }
    if (inside) {
      s.log_likelihood(y, lpy);
      if (std::log(1.0 - rng.uniform()) < lpy[0] - cur) {
        x = y;
        cur = lpy[0];
      }
    }
    if (it < burn) {
      Eigen::Map<const Eigen::VectorXd> xv(x.data(), d);
      mean_acc += xv;
      sq_acc += xv * xv.transpose();
      ++n_acc;
      if (n_acc >= 200 && it % 200 == 199) {
        const Eigen::VectorXd mu = mean_acc / n_acc;
        Eigen::MatrixXd c = sq_acc / n_acc - mu * mu.transpose();
        c = c * (2.38 * 2.38 / d) + Eigen::MatrixXd::Identity(d, d) * 1e-8;
        Eigen::LLT<Eigen::MatrixXd> cl(c);
        if (cl.info() == Eigen::Success) lmat = cl.matrixL();
      }
    } else {
      p.points.insert(p.points.end(), x.begin(), x.end());
      p.log_post.push_back(cur);
    }
  }
  p.weights.assign(p.log_post.size(), 1.0 / static_cast<double>(p.log_post.size()));
  return p;
}

Marginal marginal(const PosteriorSample& p, int k, double mass) {
  const std::size_t n = p.weights.size();
  const auto d = static_cast<std::size_t>(p.d);
  Marginal m;
  for (std::size_t i = 0; i < n; ++i)
    m.mean += p.weights[i] * p.points[i * d + static_cast<std::size_t>(k)];
  double var = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = p.points[i * d + static_cast<std::size_t>(k)] - m.mean;
    var += p.weights[i] * t * t;
  }
  std::function<double(double)> quantile;
  std::vector<double> cdf_x, cdf_y;
  if (p.grid) {
    // Piecewise-constant density on the cells: the CDF is linear inside each cell.
    const int g = p.grid_points;
    std::vector<double> cell(static_cast<std::size_t>(g), 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const auto c =
          static_cast<std::size_t>(std::floor(p.points[i * d + static_cast<std::size_t>(k)] * g));
      cell[std::min(c, static_cast<std::size_t>(g - 1))] += p.weights[i];
    }
    cdf_x.push_back(0.0);
    cdf_y.push_back(0.0);
    for (int c = 0; c < g; ++c) {
      cdf_x.push_back(static_cast<double>(c + 1) / g);
      cdf_y.push_back(cdf_y.back() + cell[static_cast<std::size_t>(c)]);
    }
    // A grid cell's own spread adds (1/g)^2/12 to the variance of the cell-centre sum.
    var += 1.0 / (12.0 * g * g);
  } else {
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = p.points[i * d + static_cast<std::size_t>(k)];
    std::sort(v.begin(), v.end());
    for (std::size_t i = 0; i < n; ++i) {
      cdf_x.push_back(v[i]);
      cdf_y.push_back((static_cast<double>(i) + 0.5) / static_cast<double>(n));
    }
  }
  quantile = [&](double q) {
    const auto it = std::lower_bound(cdf_y.begin(), cdf_y.end(), q);
    if (it == cdf_y.begin()) return cdf_x.front();
    if (it == cdf_y.end()) return cdf_x.back();
    const std::size_t i = static_cast<std::size_t>(it - cdf_y.begin());
    const double y0 = cdf_y[i - 1], y1 = cdf_y[i];
    const double t = y1 > y0 ? (q - y0) / (y1 - y0) : 0.0;
    return cdf_x[i - 1] + t * (cdf_x[i] - cdf_x[i - 1]);
  };
  m.sd = std::sqrt(std::max(0.0, var));
  m.median = quantile(0.5);
  m.lo = quantile(0.5 * (1.0 - mass));
  m.hi = quantile(0.5 * (1.0 + mass));
  return m;
}

std::vector<std::vector<double>> correlation(const PosteriorSample& p) {
  const auto d = static_cast<std::size_t>(p.d);
  std::vector<double> mu(d, 0.0);
  for (std::size_t i = 0; i < p.weights.size(); ++i) {
    for (std::size_t k = 0; k < d; ++k) mu[k] += p.weights[i] * p.points[i * d + k];
  }
  std::vector<std::vector<double>> c(d, std::vector<double>(d, 0.0));
  for (std::size_t i = 0; i < p.weights.size(); ++i) {
    for (std::size_t a = 0; a < d; ++a) {
      for (std::size_t b = 0; b < d; ++b) {
        c[a][b] += p.weights[i] * (p.points[i * d + a] - mu[a]) * (p.points[i * d + b] - mu[b]);
      }
    }
  }
  std::vector<std::vector<double>> r(d, std::vector<double>(d, 0.0));
  for (std::size_t a = 0; a < d; ++a) {
    for (std::size_t b = 0; b < d; ++b) {
      const double den = std::sqrt(c[a][a] * c[b][b]);
      r[a][b] = a == b ? 1.0 : (den > 0 ? c[a][b] / den : 0.0);
    }
  }
  return r;
}

std::size_t map_index(const PosteriorSample& p) {
  return static_cast<std::size_t>(std::max_element(p.log_post.begin(), p.log_post.end()) -
                                  p.log_post.begin());
}

}  // namespace damprig::calibration::detail
