#include "damprig/calibration/calibrator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/calibration/design.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "posterior.hpp"

namespace damprig::calibration {
namespace {

using Clock = std::chrono::steady_clock;

void validate(const CalibrationOptions& o) {
  if (o.parameters.empty() || o.parameters.size() > 6) {
    throw ConfigError("calibration: 1 to 6 parameters must be fitted");
  }
  for (const auto& p : o.parameters) {
    if (!(p.lo < p.hi))
      throw ConfigError(fmt::format("calibration: bounds of {}: must be lo < hi", p.name));
  }
  auto need = [](bool ok, const char* what) {
    if (!ok) throw ConfigError(fmt::format("calibration option {}", what));
  };
  need(o.initial_points >= 0, "initial_points: must be >= 0");
  need(o.initial_replicates >= 1, "initial_replicates: must be >= 1");
  need(o.batch_size >= 1, "batch_size: must be >= 1");
  need(o.grid_points >= 11, "grid_points: must be >= 11");
  need(o.mcmc_samples >= 1000, "mcmc_samples: must be >= 1000");
  need(o.credible_mass > 0 && o.credible_mass < 1, "credible_mass: must be in (0, 1)");
  need(o.likelihood.discrepancy_fraction >= 0, "discrepancy_fraction: must be >= 0");
  need(o.likelihood.student_dof >= 0, "student_dof: must be >= 0");
  need(o.stop_change > 0, "stop_change: must be > 0");
}

int initial_points(const CalibrationOptions& o) {
  return o.initial_points > 0 ? o.initial_points : 15 * static_cast<int>(o.parameters.size());
}

// A matched measured feature: where it sits in the simulator output and its target.
struct Matched {
  std::size_t sim_index = 0;
  const MeasuredFeature* measured = nullptr;
  detail::Target target;
};

// Simulator output of one record in working space, or false if a log feature is not > 0.
bool working_values(const EvaluationRecord& r, const std::vector<Matched>& matched,
                    std::vector<double>& out) {
  out.resize(matched.size());
  if (!r.ok) return false;
  for (std::size_t j = 0; j < matched.size(); ++j) {
    const double v = r.features.at(matched[j].sim_index);
    if (matched[j].measured->log_space) {
      if (!(v > 0.0)) return false;
      out[j] = std::log(v);
    } else {
      out[j] = v;
    }
  }
  return true;
}

std::vector<double> unit_of(const std::vector<double>& theta,
                            const std::vector<ParameterSpec>& ps) {
  std::vector<double> u(theta.size());
  for (std::size_t k = 0; k < theta.size(); ++k) u[k] = ps[k].to_unit(theta[k]);
  return u;
}

}  // namespace

std::string calibration_fingerprint(const CalibrationOptions& o,
                                    const std::vector<FeatureKey>& features) {
  nlohmann::json j;
  for (const auto& p : o.parameters) j["parameters"].push_back({p.name, p.lo, p.hi});
  for (const auto& f : features) j["features"].push_back(f.label());
  j["initial_points"] = initial_points(o);
  j["initial_replicates"] = o.initial_replicates;
  j["batch_size"] = o.batch_size;
  j["seed"] = o.seed;
  // The budget, the likelihood and the posterior settings are left out on purpose: a
  // resumed run may extend the budget, and they change no evaluation already done before
  // the point where the runs diverge (which the id/theta check catches).
  return j.dump();
}

CalibrationResult calibrate(const Simulator& sim, const MeasuredData& measured,
                            const CalibrationOptions& options, BatchEvaluator& evaluator) {
  validate(options);
  const auto t_start = Clock::now();
  const auto& params = options.parameters;
  const int d = static_cast<int>(params.size());
  std::vector<std::string> names;
  for (const auto& p : params) names.push_back(p.name);

  // Match measured features to the simulator's by key.
  const auto sim_keys = sim.features();
  std::vector<Matched> matched;
  for (const auto& m : measured.features) {
    const auto it = std::find(sim_keys.begin(), sim_keys.end(), m.key);
    if (it == sim_keys.end()) {
      log_warning(fmt::format("measured feature {} is not produced by the model ({}): ignored",
                              m.key.label(), sim.description()));
      continue;
    }
    Matched x;
    x.sim_index = static_cast<std::size_t>(it - sim_keys.begin());
    x.measured = &m;
    const double delta = m.log_space ? std::log1p(options.likelihood.discrepancy_fraction)
                                     : options.likelihood.discrepancy_fraction * std::abs(m.mean);
    x.target = {m.mean, m.se * m.se + delta * delta};
    // A feature with no scatter and no discrepancy would make the likelihood a delta function.
    x.target.fixed_var = std::max(x.target.fixed_var, 1e-12 * (1.0 + m.mean * m.mean));
    matched.push_back(x);
  }
  if (matched.empty()) {
    throw ConfigError(
        fmt::format("no measured feature is produced by the model ({})", sim.description()));
  }

  std::unique_ptr<EvaluationLog> log;
  if (options.log_path) {
    log = std::make_unique<EvaluationLog>(
        *options.log_path, calibration_fingerprint(options, sim_keys), options.resume);
  }

  CalibrationResult result;
  result.evaluator = evaluator.describe();
  std::map<std::int64_t, EvaluationRecord> records;
  std::int64_t next_id = 0;
  int new_runs = 0;
  bool stopped = false;
  CalibrationProgress progress;
  progress.planned = options.max_evaluations;
  progress.best_log_likelihood = -std::numeric_limits<double>::infinity();
  double run_time_sum = 0.0;
  std::vector<double> work;

  auto note_done = [&](const EvaluationRecord& r) {
    ++progress.done;
    if (working_values(r, matched, work)) {
      double ll = 0.0;
      for (std::size_t j = 0; j < matched.size(); ++j) {
        ll += detail::log_residual_density(matched[j].target.ybar - work[j],
                                           matched[j].target.fixed_var,
                                           options.likelihood.student_dof);
      }
      if (ll > progress.best_log_likelihood) {
        progress.best_log_likelihood = ll;
        progress.best_theta = r.theta;
      }
    }
    progress.elapsed_s = std::chrono::duration<double>(Clock::now() - t_start).count();
    if (new_runs > 0) {
      const double per_run = run_time_sum / new_runs / std::max(1, evaluator.concurrency());
      progress.remaining_s = per_run * std::max(0, options.max_evaluations - progress.done);
    }
    if (options.progress) options.progress(progress);
  };

  // Runs every task of the batch not already in the log. Returns false if stopped early.
  auto evaluate = [&](const std::vector<std::vector<double>>& thetas, int replicates) {
    std::vector<EvaluationTask> pending;
    for (const auto& theta : thetas) {
      for (int r = 0; r < replicates; ++r) {
        EvaluationTask t{next_id, theta,
                         derive_seed(options.seed, static_cast<std::uint64_t>(next_id))};
        ++next_id;
        const EvaluationRecord* old = log ? log->find(t.id) : nullptr;
        if (old) {
          if (old->theta != t.theta || old->seed != t.seed) {
            throw ConfigError(fmt::format(
                "{}: evaluation {} in the log has other parameters or seed than this run asks "
                "for; the log belongs to a different calibration",
                log->path().string(), t.id));
          }
          records[t.id] = *old;
          ++result.evaluations_reused;
          note_done(*old);
          continue;
        }
        pending.push_back(std::move(t));
      }
    }
    if (options.stop_after_new >= 0 &&
        new_runs + static_cast<int>(pending.size()) > options.stop_after_new) {
      pending.resize(static_cast<std::size_t>(std::max(0, options.stop_after_new - new_runs)));
      stopped = true;
    }
    evaluator.run(pending, [&](EvaluationRecord r) {
      if (log) log->append(r);
      ++new_runs;
      run_time_sum += r.wall_time_s;
      const std::int64_t id = r.id;
      records[id] = std::move(r);
      note_done(records[id]);
    });
    return !stopped;
  };

  // Stage 0: the space-filling design.
  const int n0 = initial_points(options);
  const auto lhs = latin_hypercube(n0, d, derive_seed(options.seed, 0x1a7c0ffeeULL));
  {
    std::vector<std::vector<double>> thetas;
    for (int i = 0; i < n0; ++i) {
      std::vector<double> th(static_cast<std::size_t>(d));
      for (int k = 0; k < d; ++k)
        th[static_cast<std::size_t>(k)] =
            params[static_cast<std::size_t>(k)].from_unit(lhs[static_cast<std::size_t>(i * d + k)]);
      thetas.push_back(std::move(th));
    }
    const int room = std::max(1, options.max_evaluations / options.initial_replicates);
    if (static_cast<int>(thetas.size()) > room) thetas.resize(static_cast<std::size_t>(room));
    evaluate(thetas, options.initial_replicates);
  }

  detail::Surrogate sur;
  detail::PosteriorSample post;
  std::vector<detail::Marginal> prev;
  int stage = 0;
  int stable_stages = 0;
  auto fit = [&] {
    std::vector<double> x, wv;
    std::vector<std::vector<double>> y(matched.size());
    for (const auto& [id, r] : records) {
      if (!working_values(r, matched, wv)) continue;
      const auto u = unit_of(r.theta, params);
      x.insert(x.end(), u.begin(), u.end());
      for (std::size_t j = 0; j < matched.size(); ++j) y[j].push_back(wv[j]);
    }
    const std::size_t n_ok = x.size() / static_cast<std::size_t>(d);
    if (n_ok < static_cast<std::size_t>(d + 2)) {
      throw DataError(
          fmt::format("calibration: only {} of {} model runs succeeded; at least {} "
                      "are needed to fit the emulator",
                      n_ok, records.size(), d + 2));
    }
    sur = detail::Surrogate{};
    sur.d = d;
    sur.nu = options.likelihood.student_dof;
    for (std::size_t j = 0; j < matched.size(); ++j) {
      sur.targets.push_back(matched[j].target);
      sur.gps.push_back(GaussianProcess::fit(x, d, y[j]));
    }
  };
  auto best_start = [&] {
    std::vector<double> pts;
    for (const auto& [id, r] : records) {
      const auto u = unit_of(r.theta, params);
      pts.insert(pts.end(), u.begin(), u.end());
    }
    std::vector<double> ll;
    sur.log_likelihood(pts, ll);
    const auto i = static_cast<std::size_t>(std::max_element(ll.begin(), ll.end()) - ll.begin());
    return std::vector<double>(pts.begin() + static_cast<std::ptrdiff_t>(i * d),
                               pts.begin() + static_cast<std::ptrdiff_t>((i + 1) * d));
  };
  auto posterior = [&] {
    if (d <= 2) return detail::grid_posterior(sur, options.grid_points);
    return detail::mcmc_posterior(
        sur, options.mcmc_samples, best_start(),
        derive_seed(options.seed, 0x3c3cULL + static_cast<std::uint64_t>(stage)));
  };

  while (!stopped) {
    fit();
    post = posterior();
    std::vector<detail::Marginal> cur;
    for (int k = 0; k < d; ++k) cur.push_back(detail::marginal(post, k, options.credible_mass));
    const int done = static_cast<int>(records.size());
    bool moved = prev.empty();
    for (int k = 0; k < d && !moved; ++k) {
      const auto& a = prev[static_cast<std::size_t>(k)];
      const auto& b = cur[static_cast<std::size_t>(k)];
      const double w = std::max(b.hi - b.lo, 1e-3);
      moved = std::abs(a.lo - b.lo) >= options.stop_change * w ||
              std::abs(a.hi - b.hi) >= options.stop_change * w;
    }
    // Settled only after two refinement stages in a row left every interval in place: one
    // quiet stage can be luck of where its points fell.
    stable_stages = moved ? 0 : stable_stages + 1;
    const bool settled = stable_stages >= 2;
    prev = cur;
    if (settled || done >= options.max_evaluations) break;

    // Next stage: posterior draws, greedily the most uncertain ones, kept apart.
    ++stage;
    progress.stage = stage;
    Rng rng(derive_seed(options.seed, 0x5eedULL + static_cast<std::uint64_t>(stage)));
    const std::size_t n_cand = 2000;
    std::vector<double> cand;
    std::vector<double> cdf(post.weights.size());
    std::partial_sum(post.weights.begin(), post.weights.end(), cdf.begin());
    const double cell = post.grid ? 1.0 / post.grid_points : 0.0;
    for (std::size_t c = 0; c < n_cand; ++c) {
      const double u = rng.uniform() * cdf.back();
      const auto i = std::min(
          static_cast<std::size_t>(std::lower_bound(cdf.begin(), cdf.end(), u) - cdf.begin()),
          cdf.size() - 1);
      for (int k = 0; k < d; ++k) {
        const double v =
            post.points[i * static_cast<std::size_t>(d) + static_cast<std::size_t>(k)] +
            (rng.uniform() - 0.5) * cell;
        cand.push_back(std::clamp(v, 0.0, 1.0));
      }
    }
    std::vector<double> ll, score;
    sur.log_likelihood(cand, ll, &score);
    std::vector<std::size_t> order(n_cand);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](auto a, auto b) { return score[a] > score[b]; });
    std::vector<std::vector<double>> chosen_u;
    for (const auto& [id, r] : records) chosen_u.push_back(unit_of(r.theta, params));
    const std::size_t existing = chosen_u.size();
    const int want = std::min(options.batch_size, options.max_evaluations - done);
    std::vector<std::vector<double>> thetas;
    for (double min_dist : {0.03, 0.01, 0.003}) {
      for (std::size_t oi = 0; oi < n_cand && static_cast<int>(thetas.size()) < want; ++oi) {
        const double* c = &cand[order[oi] * static_cast<std::size_t>(d)];
        bool far = true;
        for (const auto& q : chosen_u) {
          double d2 = 0.0;
          for (int k = 0; k < d; ++k)
            d2 += (c[k] - q[static_cast<std::size_t>(k)]) * (c[k] - q[static_cast<std::size_t>(k)]);
          if (d2 < min_dist * min_dist) {
            far = false;
            break;
          }
        }
        if (!far) continue;
        chosen_u.emplace_back(c, c + d);
        std::vector<double> th(static_cast<std::size_t>(d));
        for (int k = 0; k < d; ++k)
          th[static_cast<std::size_t>(k)] = params[static_cast<std::size_t>(k)].from_unit(c[k]);
        thetas.push_back(std::move(th));
      }
      if (static_cast<int>(thetas.size()) >= want) break;
    }
    (void)existing;
    if (thetas.empty()) break;  // the posterior is resolved to the design's spacing
    evaluate(thetas, 1);
  }
  result.stages = stage;
  for (const auto& [id, r] : records) {
    result.evaluations.push_back(r);
    if (!r.ok) ++result.evaluations_failed;
  }
  result.evaluations_new = new_runs;
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  if (stopped) return result;
  result.complete = true;
  result.posterior_method = post.method;

  // Parameters.
  const auto imap = detail::map_index(post);
  std::vector<double> map_u(post.points.begin() + static_cast<std::ptrdiff_t>(imap * d),
                            post.points.begin() + static_cast<std::ptrdiff_t>((imap + 1) * d));
  for (int k = 0; k < d; ++k) {
    const auto& p = params[static_cast<std::size_t>(k)];
    const auto m = detail::marginal(post, k, options.credible_mass);
    ParameterResult r;
    r.name = p.name;
    r.lo = p.lo;
    r.hi = p.hi;
    r.map = p.from_unit(map_u[static_cast<std::size_t>(k)]);
    r.mean = p.from_unit(m.mean);
    r.median = p.from_unit(m.median);
    r.sd = m.sd * p.width();
    r.ci_low = p.from_unit(m.lo);
    r.ci_high = p.from_unit(m.hi);
    r.estimate = r.median;
    r.prior_sd = p.width() / std::sqrt(12.0);
    r.contraction = 1.0 - r.sd / r.prior_sd;
    r.identifiable = r.contraction >= options.identifiable_contraction;
    if (!r.identifiable) {
      r.verdict = fmt::format(
          "not identified: the posterior is nearly as wide as the prior (contraction {:.2f} < "
          "{:.2f}); the measured features do not constrain {}",
          r.contraction, options.identifiable_contraction, p.name);
    } else if (r.contraction < 2.0 * options.identifiable_contraction) {
      r.verdict = fmt::format("weakly identified (contraction {:.2f})", r.contraction);
    } else {
      r.verdict = fmt::format("identified (contraction {:.2f})", r.contraction);
    }
    result.parameters.push_back(std::move(r));
  }
  result.correlation = detail::correlation(post);

  // Residuals at the joint MAP.
  std::vector<double> mean(1), var(1);
  for (std::size_t j = 0; j < matched.size(); ++j) {
    const auto& m = *matched[j].measured;
    sur.gps[j].predict(map_u, mean, var);
    const double noise = sur.gps[j].hyper().noise_variance;
    FeatureResidual f;
    f.key = m.key;
    f.unit = m.unit;
    f.log_space = m.log_space;
    f.residual = m.mean - mean[0];
    f.z = f.residual / std::sqrt(matched[j].target.fixed_var + var[0]);
    if (m.log_space) {
      f.measured = std::exp(m.mean);
      f.measured_sd = f.measured * m.sd;
      f.simulated = std::exp(mean[0]);
      f.simulated_sd = f.simulated * std::sqrt(var[0] + noise);
    } else {
      f.measured = m.mean;
      f.measured_sd = m.sd;
      f.simulated = mean[0];
      f.simulated_sd = std::sqrt(var[0] + noise);
    }
    result.features.push_back(f);
    EmulatorSummary e;
    e.key = m.key;
    e.length_scales = sur.gps[j].hyper().length_scales;
    e.signal_sd = std::sqrt(sur.gps[j].hyper().signal_variance);
    e.noise_sd = std::sqrt(noise);
    result.emulators.push_back(std::move(e));
  }

  // Does each condition respond to the parameters? Range of the emulator mean over the
  // initial design (which fills the prior box) against the feature's total sd.
  {
    std::vector<double> vm(static_cast<std::size_t>(n0)), vv(static_cast<std::size_t>(n0));
    std::map<std::string, double> sens;
    for (std::size_t j = 0; j < matched.size(); ++j) {
      sur.gps[j].predict(lhs, vm, vv);
      const auto [lo, hi] = std::minmax_element(vm.begin(), vm.end());
      sur.gps[j].predict(map_u, mean, var);
      const double s = (*hi - *lo) / std::sqrt(matched[j].target.fixed_var + var[0]);
      auto& v = sens[matched[j].measured->key.condition];
      v = std::max(v, s);
    }
    for (const auto& m : measured.features) {
      if (sens.count(m.key.condition) == 0) continue;
      const bool seen = std::any_of(result.conditions.begin(), result.conditions.end(),
                                    [&](const auto& c) { return c.condition == m.key.condition; });
      if (seen) continue;
      const double s = sens[m.key.condition];
      result.conditions.push_back({m.key.condition, s, s >= 1.0});
    }
  }

  // Landscape over the first two parameters (or the one), the others at the joint MAP.
  {
    auto& L = result.landscape;
    const int g = std::min(options.grid_points, 61);
    L.x_name = params[0].name;
    L.y_name = d >= 2 ? params[1].name : "";
    for (int i = 0; i < g; ++i) L.x.push_back(params[0].from_unit((i + 0.5) / g));
    const int gy = d >= 2 ? g : 1;
    if (d >= 2) {
      for (int i = 0; i < g; ++i) L.y.push_back(params[1].from_unit((i + 0.5) / g));
    }
    std::vector<double> pts;
    for (int iy = 0; iy < gy; ++iy) {
      for (int ix = 0; ix < g; ++ix) {
        std::vector<double> u = map_u;
        u[0] = (ix + 0.5) / g;
        if (d >= 2) u[1] = (iy + 0.5) / g;
        pts.insert(pts.end(), u.begin(), u.end());
      }
    }
    std::vector<double> ll;
    sur.log_likelihood(pts, ll);
    const double top = *std::max_element(ll.begin(), ll.end());
    L.value.assign(static_cast<std::size_t>(gy), std::vector<double>(static_cast<std::size_t>(g)));
    for (int iy = 0; iy < gy; ++iy) {
      for (int ix = 0; ix < g; ++ix) {
        L.value[static_cast<std::size_t>(iy)][static_cast<std::size_t>(ix)] =
            ll[static_cast<std::size_t>(iy * g + ix)] - top;
      }
    }
  }
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  return result;
}

}  // namespace damprig::calibration
