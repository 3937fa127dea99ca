// Calibration benchmark on the analytic rig: the GP-emulator calibration against a peer in
// the same run — a brute-force grid over (e, mu) evaluated directly on the simulator with the
// same likelihood (the GranuDrum "match one of N simulations" approach). For several truths:
// model runs, wall time, |estimate - truth|, whether the truth lies in the 90 % interval.
// Usage: calib_bench [grid_per_axis=15] [threads=2]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <vector>

#include "damprig/calibration/calibrator.hpp"
#include "damprig/calibration/design.hpp"
#include "damprig/calibration/synthetic_simulator.hpp"

using namespace damprig::calibration;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Direct likelihood (no emulator) of one run's features against the measurement.
double direct_log_likelihood(const MeasuredData& m, const std::vector<double>& f, double disc) {
  double ll = 0;
  for (std::size_t j = 0; j < m.features.size(); ++j) {
    const double d = std::log1p(disc);
    const double s2 = m.features[j].se * m.features[j].se + d * d;
    const double r = m.features[j].mean - std::log(f[j]);
    ll += -0.5 * r * r / s2 - 0.5 * std::log(s2);
  }
  return ll;
}

}  // namespace

int main(int argc, char** argv) {
  const int g = argc > 1 ? std::atoi(argv[1]) : 15;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  SyntheticSpec spec;
  spec.cost_s = 0.0;
  const SyntheticSimulator sim(spec);
  const std::vector<std::pair<double, double>> truths = {{0.2, 0.2}, {0.4, 0.6}, {0.6, 0.35},
                                                         {0.8, 0.8}, {0.3, 0.9}, {0.7, 0.15}};
  std::vector<double> gp_err, grid_err, gp_runs, gp_wall, grid_wall;
  int gp_cover = 0, n_param = 0;
  std::printf(
      "truth_e truth_mu | gp_runs gp_wall_s gp_err_e gp_err_mu gp_cover | grid_runs grid_wall_s "
      "grid_err_e grid_err_mu\n");
  for (std::size_t t = 0; t < truths.size(); ++t) {
    const auto [e, mu] = truths[t];
    const auto m =
        synthetic_measurement(sim, {{"restitution_pw", e}, {"friction_pw", mu}}, 5, 100 + t);
    CalibrationOptions o;
    o.parameters = {default_parameter("restitution_pw"), default_parameter("friction_pw")};
    o.max_evaluations = 200;
    o.seed = 7 + t;
    auto ev = make_thread_pool_evaluator(sim, {"restitution_pw", "friction_pw"}, threads);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = calibrate(sim, m, o, *ev);
    const double w_gp =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double ee = std::abs(r.parameters[0].estimate - e),
                 em = std::abs(r.parameters[1].estimate - mu);
    for (int k = 0; k < 2; ++k) {
      const double truth = k == 0 ? e : mu;
      gp_cover += r.parameters[k].ci_low <= truth && truth <= r.parameters[k].ci_high;
      ++n_param;
    }
    // Peer: g x g grid on the simulator itself, one seed per node, best node = estimate.
    const auto t1 = std::chrono::steady_clock::now();
    double best = -1e300, be = 0, bm = 0;
    for (int i = 0; i < g; ++i) {
      for (int j = 0; j < g; ++j) {
        const double pe = o.parameters[0].from_unit((i + 0.5) / g);
        const double pm = o.parameters[1].from_unit((j + 0.5) / g);
        const auto f =
            sim.evaluate({{"restitution_pw", pe}, {"friction_pw", pm}}, derive_seed(9, i * g + j))
                .features;
        const double ll = direct_log_likelihood(m, f, 0.05);
        if (ll > best) best = ll, be = pe, bm = pm;
      }
    }
    const double w_grid =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    const double ge = std::abs(be - e), gm = std::abs(bm - mu);
    std::printf("%.2f %.2f | %zu %.3f %.4f %.4f %d | %d %.4f %.4f %.4f\n", e, mu,
                r.evaluations.size(), w_gp, ee, em,
                (r.parameters[0].ci_low <= e && e <= r.parameters[0].ci_high) +
                    (r.parameters[1].ci_low <= mu && mu <= r.parameters[1].ci_high),
                g * g, w_grid, ge, gm);
    gp_err.push_back(std::max(ee, em));
    grid_err.push_back(std::max(ge, gm));
    gp_runs.push_back(static_cast<double>(r.evaluations.size()));
    gp_wall.push_back(w_gp);
    grid_wall.push_back(w_grid);
  }
  std::printf("median max-parameter error: gp %.4f, grid %.4f (ratio grid/gp %.2f)\n",
              median(gp_err), median(grid_err), median(grid_err) / median(gp_err));
  std::printf("median runs: gp %.0f, grid %d (ratio %.2f); 90%% interval coverage gp %d/%d\n",
              median(gp_runs), g * g, g * g / median(gp_runs), gp_cover, n_param);
  std::printf(
      "median wall (synthetic runs cost ~1 us, so this is the search overhead): gp %.3f s, grid "
      "%.4f s\n",
      median(gp_wall), median(grid_wall));
  return 0;
}
