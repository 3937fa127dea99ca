#pragma once
// Nelder-Mead simplex minimiser (Lagarias et al. 1998 coefficients) for the few smooth,
// unconstrained objectives of the calibration (GP hyper-parameters in log space).
#include <algorithm>
#include <functional>
#include <numeric>
#include <vector>

namespace damprig::calibration::detail {

struct NelderMeadResult {
  std::vector<double> x;
  double value = 0.0;
};

inline NelderMeadResult nelder_mead(const std::function<double(const std::vector<double>&)>& f,
                                    std::vector<double> x0, double step, int max_evaluations,
                                    double tolerance = 1e-7) {
  const std::size_t n = x0.size();
  std::vector<std::vector<double>> simplex(n + 1, x0);
  std::vector<double> values(n + 1);
  for (std::size_t i = 0; i < n; ++i) simplex[i + 1][i] += step;
  int evals = 0;
  for (std::size_t i = 0; i <= n; ++i) values[i] = f(simplex[i]), ++evals;
  std::vector<std::size_t> order(n + 1);
  std::vector<double> centroid(n), trial(n), trial2(n);
  auto point = [&](double t, std::vector<double>& out, std::size_t worst) {
    for (std::size_t k = 0; k < n; ++k)
      out[k] = centroid[k] + t * (simplex[worst][k] - centroid[k]);
  };
  while (evals < max_evaluations) {
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](auto a, auto b) { return values[a] < values[b]; });
    const std::size_t best = order.front(), worst = order.back(), second = order[n - 1];
    if (std::abs(values[worst] - values[best]) < tolerance * (1.0 + std::abs(values[best]))) break;
    std::fill(centroid.begin(), centroid.end(), 0.0);
    for (std::size_t i = 0; i <= n; ++i) {
      if (i == worst) continue;
      for (std::size_t k = 0; k < n; ++k) centroid[k] += simplex[i][k] / static_cast<double>(n);
    }
    point(-1.0, trial, worst);
    const double fr = f(trial);
    ++evals;
    if (fr < values[best]) {
      point(-2.0, trial2, worst);
      const double fe = f(trial2);
      ++evals;
      if (fe < fr) {
        simplex[worst] = trial2, values[worst] = fe;
      } else {
        simplex[worst] = trial, values[worst] = fr;
      }
    } else if (fr < values[second]) {
      simplex[worst] = trial, values[worst] = fr;
    } else {
      const bool outside = fr < values[worst];
      point(outside ? -0.5 : 0.5, trial2, worst);
      const double fc = f(trial2);
      ++evals;
      if (fc < std::min(fr, values[worst])) {
        simplex[worst] = trial2, values[worst] = fc;
      } else {
        // Shrink towards the best vertex.
        for (std::size_t i = 0; i <= n; ++i) {
          if (i == best) continue;
          for (std::size_t k = 0; k < n; ++k) {
            simplex[i][k] = simplex[best][k] + 0.5 * (simplex[i][k] - simplex[best][k]);
          }
          values[i] = f(simplex[i]);
          ++evals;
        }
      }
    }
  }
  const auto it = std::min_element(values.begin(), values.end());
  return {simplex[static_cast<std::size_t>(it - values.begin())], *it};
}

}  // namespace damprig::calibration::detail
