// Calibration benchmark on the analytic rig: the GP-emulator calibration against a peer in
// the same run — a brute-force grid over (e, mu) evaluated directly on the simulator with the
// same likelihood (the GranuDrum "match one of N simulations" approach). For several truths:
// model runs, wall time, |estimate - truth|, whether the truth lies in the 90 % interval.
// Usage: calib_bench [grid_per_axis=15] [threads=2]
//        calib_bench two-level [threads=2]
// The second form: the two-level search (cheap level: the rig without its restitution effect,
// as the pendulum level lacks impacts) against the single-level search at the expensive level,
// same truths and measurements: expensive runs, errors, 90 % and 99 % coverage, and the cost
// ratio for a given expensive/cheap run-time ratio.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <string>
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

int two_level(int threads) {
  SyntheticSpec full_spec, cheap_spec;
  full_spec.noise_rel = cheap_spec.noise_rel = 0.01;
  cheap_spec.restitution_effect = 0.0;
  cheap_spec.level = "synthetic_friction_only";
  const SyntheticSimulator full(full_spec), cheap(cheap_spec);
  const std::vector<std::pair<double, double>> truths = {
      {0.62, 0.34}, {0.3, 0.7}, {0.8, 0.2}, {0.45, 0.5}};
  const std::vector<std::string> names{"restitution_pw", "friction_pw"};
  std::printf("truth_e truth_mu | mode hi_runs lo_runs err_e err_mu in90 in99 verdict_e verdict_mu\n");
  std::vector<double> hi_two, hi_one, lo_two, err_two, err_one;
  int cover90[2] = {0, 0}, cover99[2] = {0, 0}, n = 0;
  for (std::size_t t = 0; t < truths.size(); ++t) {
    const auto [e, mu] = truths[t];
    const auto m = synthetic_measurement(full, {{names[0], e}, {names[1], mu}}, 5, 300 + t);
    for (int mode = 0; mode < 2; ++mode) {
      CalibrationOptions o;
      o.parameters = {default_parameter(names[0]), default_parameter(names[1])};
      o.likelihood.discrepancy_fraction = 0.01;
      o.seed = 40 + t;
      o.max_evaluations = mode == 0 ? 60 : 200;
      o.high_evaluations = mode == 0 ? 16 : 0;
      std::vector<double> lo90, hi90, lo99, hi99;
      CalibrationResult r;
      for (double mass : {0.9, 0.99}) {
        o.credible_mass = mass;
        if (mode == 0) {
          auto ev = make_thread_pool_evaluator({&cheap, &full}, names, threads);
          r = calibrate({&cheap, &full}, m, o, *ev);
        } else {
          auto ev = make_thread_pool_evaluator(full, names, threads);
          r = calibrate(full, m, o, *ev);
        }
        for (const auto& p : r.parameters) {
          (mass < 0.95 ? lo90 : lo99).push_back(p.ci_low);
          (mass < 0.95 ? hi90 : hi99).push_back(p.ci_high);
        }
      }
      const double ee = std::abs(r.parameters[0].estimate - e);
      const double em = std::abs(r.parameters[1].estimate - mu);
      const int in90 = (lo90[0] <= e && e <= hi90[0]) + (lo90[1] <= mu && mu <= hi90[1]);
      const int in99 = (lo99[0] <= e && e <= hi99[0]) + (lo99[1] <= mu && mu <= hi99[1]);
      cover90[mode] += in90;
      cover99[mode] += in99;
      const int hi = mode == 0 ? r.levels[1].runs : r.levels[0].runs;
      const int lo = mode == 0 ? r.levels[0].runs : 0;
      std::printf("%.2f %.2f | %s %d %d %.4f %.4f %d/2 %d/2 %s | %s\n", e, mu,
                  mode == 0 ? "two-level" : "single-level", hi, lo, ee, em, in90, in99,
                  r.parameters[0].verdict.substr(0, r.parameters[0].verdict.find(" (")).c_str(),
                  r.parameters[1].verdict.substr(0, r.parameters[1].verdict.find(" (")).c_str());
      (mode == 0 ? hi_two : hi_one).push_back(hi);
      if (mode == 0) lo_two.push_back(lo);
      (mode == 0 ? err_two : err_one).push_back(std::max(ee, em));
    }
    n += 2;
  }
  std::printf("median expensive runs: two-level %.0f (+ %.0f cheap), single-level %.0f\n",
              median(hi_two), median(lo_two), median(hi_one));
  std::printf("median max-parameter error: two-level %.4f, single-level %.4f\n", median(err_two),
              median(err_one));
  std::printf("coverage 90 %%: two-level %d/%d, single %d/%d; 99 %%: two-level %d/%d, single %d/%d\n",
              cover90[0], n, cover90[1], n, cover99[0], n, cover99[1], n);
  for (double ratio : {7.0, 100.0}) {
    std::printf("expensive/cheap run time %.0f: single-level costs %.1fx the two-level fit\n",
                ratio, median(hi_one) * ratio / (median(hi_two) * ratio + median(lo_two)));
  }
  return 0;
}

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "two-level")
    return two_level(argc > 2 ? std::atoi(argv[2]) : 2);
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
