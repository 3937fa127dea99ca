#include "damprig/calibration/propose.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/random.hpp"

namespace damprig::calibration {

std::vector<Proposal> propose_conditions(const Simulator& sim, const CurrentFit& fit,
                                         const ProposalOptions& options,
                                         BatchEvaluator& evaluator) {
  const int d = static_cast<int>(fit.parameters.size());
  if (d < 1 || fit.estimate.size() != fit.parameters.size() ||
      fit.sd.size() != fit.parameters.size()) {
    throw ConfigError("propose: the fit needs an estimate and an sd for every parameter");
  }
  for (int k = 0; k < d; ++k) {
    if (!(fit.sd[static_cast<std::size_t>(k)] > 0))
      throw ConfigError(fmt::format("propose: the posterior sd of {} must be > 0",
                                    fit.parameters[static_cast<std::size_t>(k)].name));
  }
  if (!fit.correlation.empty()) {
    bool square = fit.correlation.size() == fit.parameters.size();
    for (const auto& row : fit.correlation) square = square && row.size() == fit.parameters.size();
    if (!square) {
      throw ConfigError(fmt::format("propose: the correlation matrix must be {0} x {0}, one row "
                                    "and column per parameter",
                                    fit.parameters.size()));
    }
  }
  if (options.trials < 1 || options.replicates < 2 || !(options.step > 0 && options.step <= 0.5))
    throw ConfigError("propose: trials >= 1, replicates >= 2 and step in (0, 0.5] are required");

  // Design: the estimate, then +-step along each parameter (kept inside the prior box), each
  // at the same `replicates` seeds.
  std::vector<std::vector<double>> points{fit.estimate};
  std::vector<double> h(static_cast<std::size_t>(d));
  for (int k = 0; k < d; ++k) {
    const auto& p = fit.parameters[static_cast<std::size_t>(k)];
    const double x = fit.estimate[static_cast<std::size_t>(k)];
    const double up = std::min(p.hi, x + options.step * p.width());
    const double dn = std::max(p.lo, x - options.step * p.width());
    h[static_cast<std::size_t>(k)] = up - dn;
    auto a = fit.estimate, b = fit.estimate;
    a[static_cast<std::size_t>(k)] = up;
    b[static_cast<std::size_t>(k)] = dn;
    points.push_back(std::move(a));
    points.push_back(std::move(b));
  }
  std::vector<EvaluationTask> tasks;
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (int r = 0; r < options.replicates; ++r) {
      tasks.push_back({static_cast<std::int64_t>(tasks.size()), points[i],
                       derive_seed(options.seed, static_cast<std::uint64_t>(r)), 0});
    }
  }
  std::map<std::int64_t, EvaluationRecord> records;
  evaluator.run(tasks, [&](EvaluationRecord r) { records[r.id] = std::move(r); });

  const auto keys = sim.features();
  std::vector<std::string> conditions;
  for (const auto& k : keys) {
    if (std::find(conditions.begin(), conditions.end(), k.condition) == conditions.end())
      conditions.push_back(k.condition);
  }
  // Current posterior covariance in physical units.
  Eigen::MatrixXd cov(d, d);
  for (int a = 0; a < d; ++a) {
    for (int b = 0; b < d; ++b) {
      const double rho = a == b ? 1.0
                         : fit.correlation.empty()
                             ? 0.0
                             : fit.correlation[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)];
      cov(a, b) = rho * fit.sd[static_cast<std::size_t>(a)] * fit.sd[static_cast<std::size_t>(b)];
    }
  }
  // A correlation of exactly +-1 (a ridge) is kept invertible.
  cov.diagonal() *= 1.0 + 1e-9;
  const Eigen::MatrixXd info_now = cov.inverse();
  const double delta = std::log1p(fit.discrepancy_fraction);

  std::vector<Proposal> out;
  for (const auto& cond : conditions) {
    Proposal p;
    p.condition = cond;
    Eigen::MatrixXd info = Eigen::MatrixXd::Zero(d, d);
    double best = -1;
    for (std::size_t j = 0; j < keys.size(); ++j) {
      if (keys[j].condition != cond) continue;
      // ln(feature) per point and seed; a failed or non-positive run drops its seed's
      // difference.
      auto value = [&](std::size_t point, int r, double& v) {
        const auto& rec = records.at(static_cast<std::int64_t>(point * options.replicates + r));
        if (!rec.ok || !(rec.features.at(j) > 0)) return false;
        v = std::log(rec.features[j]);
        return true;
      };
      std::vector<double> centre;
      for (int r = 0; r < options.replicates; ++r) {
        double v = 0;
        if (value(0, r, v)) centre.push_back(v);
      }
      if (centre.size() < 2) {
        ++p.failed_runs;
        continue;
      }
      double m = 0, ss = 0;
      for (double v : centre) m += v;
      m /= static_cast<double>(centre.size());
      for (double v : centre) ss += (v - m) * (v - m);
      const double run_var = ss / static_cast<double>(centre.size() - 1);
      // Per-seed differences: their mean is the gradient, their scatter how much of its square
      // is noise. A chaotic bed does not repeat under a changed parameter even with the same
      // seed, and a noisy gradient squared would promise information that is not there:
      // g_k^2 is estimated as mean^2 - var(mean), clamped at 0.
      Eigen::VectorXd g(d);
      bool ok = true;
      for (int k = 0; k < d && ok; ++k) {
        std::vector<double> diff;
        for (int r = 0; r < options.replicates; ++r) {
          double a = 0, b = 0;
          if (value(static_cast<std::size_t>(1 + 2 * k), r, a) &&
              value(static_cast<std::size_t>(2 + 2 * k), r, b)) {
            diff.push_back((a - b) / h[static_cast<std::size_t>(k)]);
          }
        }
        ok = diff.size() >= 2;
        if (!ok) break;
        double mean = 0, var = 0;
        for (double x : diff) mean += x;
        mean /= static_cast<double>(diff.size());
        for (double x : diff) var += (x - mean) * (x - mean);
        var /= static_cast<double>(diff.size() - 1);
        const double g2 = std::max(0.0, mean * mean - var / static_cast<double>(diff.size()));
        g(k) = std::copysign(std::sqrt(g2), mean);
      }
      if (!ok) {
        ++p.failed_runs;
        continue;
      }
      const double s2 = run_var / options.trials + delta * delta + 1e-24;
      const Eigen::MatrixXd fj = g * g.transpose() / s2;
      info += fj;
      const double gain = (fj.diagonal().array() * cov.diagonal().array()).sum();
      if (gain > best) best = gain, p.best_feature = keys[j].name;
    }
    const Eigen::MatrixXd cov_new = (info_now + info).inverse();
    for (int k = 0; k < d; ++k) {
      const double s = 1.0 - std::sqrt(std::max(0.0, cov_new(k, k)) / cov(k, k));
      p.shrinkage.push_back(std::clamp(s, 0.0, 1.0));
      p.mean_shrinkage += p.shrinkage.back() / d;
    }
    out.push_back(std::move(p));
  }
  int failed = 0;
  for (const auto& [id, r] : records) failed += r.ok ? 0 : 1;
  for (auto& p : out) p.failed_runs += failed;
  if (failed * 2 > static_cast<int>(records.size())) {
    throw DataError(fmt::format("propose: {} of {} model runs failed; the gradients cannot be "
                                "estimated",
                                failed, records.size()));
  }
  std::stable_sort(out.begin(), out.end(), [](const Proposal& a, const Proposal& b) {
    return a.mean_shrinkage > b.mean_shrinkage;
  });
  return out;
}

}  // namespace damprig::calibration
