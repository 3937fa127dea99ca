#include "damprig/analysis/trial_stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>
#include "damprig/common/numbers.hpp"

namespace damprig::analysis {
namespace {

void mean_std(const std::vector<double>& v, std::size_t b, std::size_t e, double& m, double& s) {
  const double n = static_cast<double>(e - b);
  double sum = 0.0;
  for (std::size_t i = b; i < e; ++i) sum += v[i];
  m = e > b ? sum / n : kNaN;
  double ss = 0.0;
  for (std::size_t i = b; i < e; ++i) ss += (v[i] - m) * (v[i] - m);
  s = e - b >= 2 ? std::sqrt(ss / (n - 1)) : kNaN;
}
}  // namespace

TrialStats trial_stats(std::span<const double> values) {
  std::vector<double> v;
  for (double x : values) {
    if (std::isfinite(x)) v.push_back(x);
  }
  TrialStats t;
  t.n = v.size();
  if (v.empty()) {
    t.mean = t.std = t.median = t.min = t.max = t.trimmed_mean = t.trimmed_std = t.trimmed_sem =
        kNaN;
    return t;
  }
  std::sort(v.begin(), v.end());
  mean_std(v, 0, v.size(), t.mean, t.std);
  t.min = v.front();
  t.max = v.back();
  const std::size_t n = v.size();
  t.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  const std::size_t b = n >= 3 ? 1 : 0, e = n >= 3 ? n - 1 : n;
  t.trimmed = n >= 3;
  mean_std(v, b, e, t.trimmed_mean, t.trimmed_std);
  t.trimmed_sem = t.trimmed_std / std::sqrt(static_cast<double>(e - b));
  return t;
}

Reduction reduction_vs_baseline(const TrialStats& c, const TrialStats& b) noexcept {
  Reduction r;
  const double ratio = c.trimmed_mean / b.trimmed_mean;
  r.percent = 100.0 * (1.0 - ratio);
  const double rc = c.trimmed_sem / c.trimmed_mean, rb = b.trimmed_sem / b.trimmed_mean;
  r.uncertainty_percent = 100.0 * std::fabs(ratio) * std::sqrt(rc * rc + rb * rb);
  return r;
}

}  // namespace damprig::analysis
