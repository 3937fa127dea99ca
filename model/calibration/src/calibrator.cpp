#include "damprig/calibration/calibrator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <numeric>

#include <unsupported/Eigen/SpecialFunctions>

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
  need(o.high_initial_points >= 0, "high_initial_points: must be >= 0");
  need(o.high_replicates >= 1, "high_replicates: must be >= 1");
  need(o.high_batch_size >= 1, "high_batch_size: must be >= 1");
  need(o.model_form_p > 0 && o.model_form_p < 1, "model_form_p: must be in (0, 1)");
  need(o.verify_spread >= 0 && o.verify_spread <= 32, "verify_spread: must be in [0, 32]");
}

int high_initial_points(const CalibrationOptions& o) {
  return o.high_initial_points > 0 ? o.high_initial_points
                                   : 2 * static_cast<int>(o.parameters.size()) + 2;
}

// Squared distance between points i and j of `pts` (row-major, d columns).
double squared_distance(const std::vector<double>& pts, int d, std::size_t i, std::size_t j) {
  double r2 = 0;
  for (int k = 0; k < d; ++k) r2 += std::pow(pts[i * d + k] - pts[j * d + k], 2);
  return r2;
}

// Greedy maximin: appends to `out`, while it holds fewer than `want`, the point with the
// largest squared distance dmin[i] to those already taken, as long as that exceeds `floor`.
// dmin holds each point's distance to what is taken (< 0 marks a taken point) and is updated.
void extend_maximin(const std::vector<double>& pts, int d, int want, double floor,
                    std::vector<double>& dmin, std::vector<std::size_t>& out) {
  const std::size_t n = dmin.size();
  while (static_cast<int>(out.size()) < want) {
    std::size_t far = n;
    double best = floor;
    for (std::size_t i = 0; i < n; ++i) {
      if (dmin[i] > best) best = dmin[i], far = i;
    }
    if (far == n) break;
    out.push_back(far);
    dmin[far] = -1.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (dmin[i] >= 0) dmin[i] = std::min(dmin[i], squared_distance(pts, d, i, far));
    }
  }
}

// Greedy maximin subset of `want` of the n points (row-major, unit cube): the one nearest
// the centre first, then each time the one farthest from those taken. Deterministic.
std::vector<std::size_t> maximin_subset(const std::vector<double>& pts, int d, int want) {
  const std::size_t n = pts.size() / static_cast<std::size_t>(d);
  std::vector<std::size_t> out;
  if (n == 0 || want <= 0) return out;
  std::size_t first = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    double r2 = 0;
    for (int k = 0; k < d; ++k) r2 += std::pow(pts[i * d + k] - 0.5, 2);
    if (r2 < best) best = r2, first = i;
  }
  out.push_back(first);
  std::vector<double> dmin(n);
  for (std::size_t i = 0; i < n; ++i) {
    dmin[i] = i == first ? -1.0 : squared_distance(pts, d, i, first);
  }
  extend_maximin(pts, d, want, -1.0, dmin, out);
  return out;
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

// The joint MAP of a posterior sample, in unit coordinates.
std::vector<double> map_point(const detail::PosteriorSample& post, int d) {
  const auto i = detail::map_index(post);
  return {post.points.begin() + static_cast<std::ptrdiff_t>(i * static_cast<std::size_t>(d)),
          post.points.begin() + static_cast<std::ptrdiff_t>((i + 1) * static_cast<std::size_t>(d))};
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
  if (o.high_evaluations > 0) {
    j["high_initial_points"] = high_initial_points(o);
    j["high_replicates"] = o.high_replicates;
    j["high_batch_size"] = o.high_batch_size;
    // The check's runs take ids too; without a spread the key is left out, so that logs
    // written before it existed still resume.
    if (o.verify_spread > 0) j["verify_spread"] = o.verify_spread;
    // Two levels share one id counter, and which level's runs come next depends on which
    // budget ran out first: a changed budget renumbers the runs, so it is another calibration.
    j["max_evaluations"] = o.max_evaluations;
    j["high_evaluations"] = o.high_evaluations;
  }
  // With one level the budget, the likelihood and the posterior settings are left out on
  // purpose: a resumed run may extend the budget, and they change no evaluation already done
  // before the point where the runs diverge (which the id/theta check catches).
  return j.dump();
}

CalibrationResult calibrate(const Simulator& sim, const MeasuredData& measured,
                            const CalibrationOptions& options, BatchEvaluator& evaluator) {
  CalibrationOptions single = options;
  single.high_evaluations = 0;
  return calibrate(std::vector<const Simulator*>{&sim}, measured, single, evaluator);
}

CalibrationResult calibrate(const std::vector<const Simulator*>& levels,
                            const MeasuredData& measured, const CalibrationOptions& options,
                            BatchEvaluator& evaluator) {
  validate(options);
  DAMPRIG_CHECK(levels.size() == 1 || levels.size() == 2, "calibrate: one or two levels");
  const bool two = levels.size() == 2;
  if (two && options.high_replicates > options.high_evaluations) {
    throw ConfigError(fmt::format(
        "calibration option high_replicates: {} seeds per expensive point exceed the {} "
        "expensive runs of the budget",
        options.high_replicates, options.high_evaluations));
  }
  if (two && options.high_evaluations < 2) {
    throw ConfigError(fmt::format(
        "calibration option high_evaluations: a two-level calibration needs >= 2 runs of the "
        "expensive level ({}), got {}",
        levels[1]->level(), options.high_evaluations));
  }
  const int top = two ? 1 : 0;
  const Simulator& sim = *levels[static_cast<std::size_t>(top)];
  const auto t_start = Clock::now();
  const auto& params = options.parameters;
  const int d = static_cast<int>(params.size());
  std::vector<std::string> names;
  for (const auto& p : params) names.push_back(p.name);

  // Match measured features to the simulator's by key.
  const auto sim_keys = sim.features();
  if (two && levels[0]->features() != sim_keys) {
    throw ConfigError(
        fmt::format("two-level calibration: the levels {} and {} produce different "
                    "features; both must run the same conditions and metrics",
                    levels[0]->level(), levels[1]->level()));
  }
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

  CalibrationOptions fp_options = options;
  if (!two) fp_options.high_evaluations = 0;
  std::unique_ptr<EvaluationLog> log;
  if (options.log_path) {
    std::string fp = calibration_fingerprint(fp_options, sim_keys);
    auto j = nlohmann::json::parse(fp);
    if (two) j["levels"] = {levels[0]->level(), levels[1]->level()};
    // An edited scene or damper file must not resume runs of the old one.
    std::vector<std::string> models;
    for (const auto* l : levels) models.push_back(l->model_fingerprint());
    if (std::any_of(models.begin(), models.end(), [](const auto& m) { return !m.empty(); })) {
      j["model"] = models;
      // The level too: the same files at another --level are another model.
      if (!two) j["levels"] = {levels[0]->level()};
    }
    fp = j.dump();
    log = std::make_unique<EvaluationLog>(*options.log_path, fp, options.resume);
  }

  CalibrationResult result;
  result.evaluator = evaluator.describe();
  std::map<std::int64_t, EvaluationRecord> records;
  std::int64_t next_id = 0;
  int new_runs = 0;
  bool stopped = false;
  CalibrationProgress progress;
  const int high_budget = two ? options.high_evaluations : 0;
  progress.planned = options.max_evaluations + high_budget;
  progress.best_log_likelihood = -std::numeric_limits<double>::infinity();
  double run_time_sum = 0.0;
  std::vector<double> work;
  int done_at[2] = {0, 0};  // records per level

  auto note_done = [&](const EvaluationRecord& r) {
    ++progress.done;
    ++done_at[r.level == 1 ? 1 : 0];
    // The best direct likelihood is the top level's: the cheap level's is biased.
    if (r.level == top && working_values(r, matched, work)) {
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
      progress.remaining_s = per_run * std::max(0, progress.planned - progress.done);
    }
    if (options.progress) options.progress(progress);
  };

  struct Plan {
    std::vector<double> theta;
    int level = 0;
    int replicates = 1;
  };
  // Runs every task of the plans not already in the log, expensive ones first in the batch
  // (so a long run does not start last). Returns false if stopped early.
  auto evaluate = [&](const std::vector<Plan>& plans) {
    std::vector<EvaluationTask> pending;
    for (const auto& plan : plans) {
      for (int r = 0; r < plan.replicates; ++r) {
        EvaluationTask t{next_id, plan.theta,
                         derive_seed(options.seed, static_cast<std::uint64_t>(next_id)),
                         plan.level};
        ++next_id;
        const EvaluationRecord* old = log ? log->find(t.id) : nullptr;
        if (old) {
          if (old->theta != t.theta || old->seed != t.seed || old->level != t.level) {
            throw ConfigError(fmt::format(
                "{}: evaluation {} in the log has other parameters, seed or level than this "
                "run asks for; the log belongs to a different calibration",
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
    std::stable_sort(pending.begin(), pending.end(),
                     [](const auto& a, const auto& b) { return a.level > b.level; });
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
  auto theta_of = [&](const double* u) {
    std::vector<double> th(static_cast<std::size_t>(d));
    for (int k = 0; k < d; ++k)
      th[static_cast<std::size_t>(k)] = params[static_cast<std::size_t>(k)].from_unit(u[k]);
    return th;
  };

  // Stage 0: the space-filling design, and its nested expensive subset.
  const int n0 = initial_points(options);
  const auto lhs = latin_hypercube(n0, d, derive_seed(options.seed, 0x1a7c0ffeeULL));
  {
    std::vector<Plan> plans;
    const int room = std::max(1, options.max_evaluations / options.initial_replicates);
    for (int i = 0; i < std::min(n0, room); ++i) {
      plans.push_back(
          {theta_of(&lhs[static_cast<std::size_t>(i * d)]), 0, options.initial_replicates});
    }
    if (two) {
      const int hi_room = std::max(1, high_budget / options.high_replicates);
      const std::vector<double> used(lhs.begin(),
                                     lhs.begin() + static_cast<std::ptrdiff_t>(plans.size() * d));
      for (std::size_t i : maximin_subset(used, d, std::min(high_initial_points(options), hi_room)))
        plans.push_back(
            {theta_of(&used[i * static_cast<std::size_t>(d)]), 1, options.high_replicates});
    }
    evaluate(plans);
  }

  std::vector<std::shared_ptr<const TwoLevelGp>> emulators;
  detail::Surrogate sur;
  detail::PosteriorSample post;
  std::vector<detail::Marginal> prev;
  int stage = 0;
  int stable_stages = 0;
  auto fit = [&] {
    std::vector<double> x[2], wv;
    std::vector<std::vector<double>> y[2];
    y[0].resize(matched.size());
    y[1].resize(matched.size());
    std::size_t total[2] = {0, 0};
    for (const auto& [id, r] : records) {
      const int lv = r.level == 1 ? 1 : 0;
      ++total[lv];
      if (!working_values(r, matched, wv)) continue;
      const auto u = unit_of(r.theta, params);
      x[lv].insert(x[lv].end(), u.begin(), u.end());
      for (std::size_t j = 0; j < matched.size(); ++j) y[lv][j].push_back(wv[j]);
    }
    const std::size_t n_lo = x[0].size() / static_cast<std::size_t>(d);
    const std::size_t n_hi = x[1].size() / static_cast<std::size_t>(d);
    if (n_lo < static_cast<std::size_t>(d + 2)) {
      throw DataError(
          fmt::format("calibration: only {} of {} model runs{} succeeded; at least {} "
                      "are needed to fit the emulator",
                      n_lo, total[0], two ? " at level " + levels[0]->level() : "", d + 2));
    }
    if (two && n_hi < 2) {
      throw DataError(fmt::format(
          "calibration: only {} of {} runs at level {} succeeded; at least 2 are needed to "
          "fit the discrepancy between the levels",
          n_hi, total[1], levels[1]->level()));
    }
    sur = detail::Surrogate{};
    sur.d = d;
    sur.nu = options.likelihood.student_dof;
    emulators.clear();
    for (std::size_t j = 0; j < matched.size(); ++j) {
      sur.targets.push_back(matched[j].target);
      emulators.push_back(std::make_shared<const TwoLevelGp>(
          two ? TwoLevelGp::fit(x[0], y[0][j], x[1], y[1][j], d)
              : TwoLevelGp::single(GaussianProcess::fit(x[0], d, y[0][j]))));
      sur.gps.push_back(emulators.back());
    }
  };
  auto best_start = [&](const detail::Surrogate& s) {
    std::vector<double> pts;
    for (const auto& [id, r] : records) {
      const auto u = unit_of(r.theta, params);
      pts.insert(pts.end(), u.begin(), u.end());
    }
    std::vector<double> ll;
    s.log_likelihood(pts, ll);
    const auto i = static_cast<std::size_t>(std::max_element(ll.begin(), ll.end()) - ll.begin());
    return std::vector<double>(pts.begin() + static_cast<std::ptrdiff_t>(i * d),
                               pts.begin() + static_cast<std::ptrdiff_t>((i + 1) * d));
  };
  auto posterior_of = [&](const detail::Surrogate& s, int samples, std::uint64_t salt) {
    if (d <= 2) return detail::grid_posterior(s, options.grid_points);
    return detail::mcmc_posterior(s, samples, best_start(s),
                                  derive_seed(options.seed, 0x3c3cULL + salt));
  };
  auto posterior = [&] {
    return posterior_of(sur, options.mcmc_samples, static_cast<std::uint64_t>(stage));
  };

  // Picks up to `want` candidates in score order, each at least a distance from `taken` (which
  // grows by what is picked), relaxing the distance when too few qualify.
  auto pick = [&](const std::vector<double>& cand, const std::vector<std::size_t>& order,
                  std::vector<std::vector<double>>& taken, int want) {
    std::vector<std::vector<double>> out;
    const std::size_t n_cand = order.size();
    for (double min_dist : {0.03, 0.01, 0.003}) {
      for (std::size_t oi = 0; oi < n_cand && static_cast<int>(out.size()) < want; ++oi) {
        const double* c = &cand[order[oi] * static_cast<std::size_t>(d)];
        bool far = true;
        for (const auto& q : taken) {
          double d2 = 0.0;
          for (int k = 0; k < d; ++k)
            d2 += (c[k] - q[static_cast<std::size_t>(k)]) * (c[k] - q[static_cast<std::size_t>(k)]);
          if (d2 < min_dist * min_dist) {
            far = false;
            break;
          }
        }
        if (!far) continue;
        taken.emplace_back(c, c + d);
        out.emplace_back(c, c + d);
      }
      if (static_cast<int>(out.size()) >= want) break;
    }
    return out;
  };

  const int verify_reps = options.verify_replicates >= 0 ? options.verify_replicates
                          : two                          ? options.high_replicates
                                                         : 0;
  // The check's runs are kept out of the refinement budget, so that a search that spends its
  // budget can still be checked once.
  const int top_total = two ? high_budget : options.max_evaluations;
  const int spread = verify_reps > 0 ? options.verify_spread : 0;
  const int top_budget = top_total - verify_reps - spread;
  auto& check = result.verification;
  // Where the search would stop: the emulator against the model at the joint MAP, before the
  // runs join the fit. True when it disagreed and the search must refine again with them.
  auto check_fails = [&] {
    if (stopped || verify_reps <= 0 || check.rounds >= options.verify_rounds) return false;
    if (top_total - done_at[top] < verify_reps) return false;
    const std::vector<double> u = map_point(post, d);
    // The spread points: the posterior's highest-density set of the credible mass (90 %),
    // greedily the point farthest from the MAP and from those already taken.
    std::vector<std::vector<double>> spread_at;
    const int n_spread = std::min(spread, top_total - done_at[top] - verify_reps);
    if (n_spread > 0) {
      std::vector<std::size_t> idx(post.weights.size());
      std::iota(idx.begin(), idx.end(), 0);
      std::stable_sort(idx.begin(), idx.end(),
                       [&](auto a, auto b) { return post.log_post[a] > post.log_post[b]; });
      // The set's points, then the MAP as the last row: the first pick is the point farthest
      // from it.
      std::vector<double> hpd;
      double mass = 0.0;
      for (const auto i : idx) {
        if (mass >= options.credible_mass) break;
        mass += post.weights[i];
        hpd.insert(hpd.end(), post.points.begin() + static_cast<std::ptrdiff_t>(i * d),
                   post.points.begin() + static_cast<std::ptrdiff_t>((i + 1) * d));
      }
      const std::size_t n_hpd = hpd.size() / static_cast<std::size_t>(d);
      hpd.insert(hpd.end(), u.begin(), u.end());
      std::vector<double> dmin(n_hpd);
      for (std::size_t i = 0; i < n_hpd; ++i) dmin[i] = squared_distance(hpd, d, i, n_hpd);
      std::vector<std::size_t> picked;
      // A pick within 1e-4 of the MAP or of another pick would repeat a run: the region is
      // resolved to a point there.
      extend_maximin(hpd, d, n_spread, 1e-8, dmin, picked);
      for (const auto i : picked) {
        spread_at.emplace_back(hpd.begin() + static_cast<std::ptrdiff_t>(i * d),
                               hpd.begin() + static_cast<std::ptrdiff_t>((i + 1) * d));
      }
    }
    const std::size_t nf = matched.size();
    // Emulator mean and variance (m_em[j][p], point 0 the MAP, then the spread points) and
    // run noise, per feature.
    std::vector<double> at = u;
    for (const auto& q : spread_at) at.insert(at.end(), q.begin(), q.end());
    const std::size_t np = 1 + spread_at.size();
    std::vector<std::vector<double>> m_em(nf, std::vector<double>(np)), v_em = m_em;
    std::vector<double> n_em(nf);
    for (std::size_t j = 0; j < nf; ++j) {
      emulators[j]->predict(at, m_em[j], v_em[j]);
      n_em[j] = emulators[j]->noise_variance();
    }
    const std::int64_t first = next_id;
    std::vector<Plan> plans = {{theta_of(u.data()), top, verify_reps}};
    for (const auto& at : spread_at) plans.push_back({theta_of(at.data()), top, 1});
    if (!evaluate(plans)) return false;
    std::vector<double> sum(nf, 0.0), wv;
    int ok = 0, spread_ok = 0;
    ++check.rounds;
    check.statistic = 0;
    double worst_z = 0;
    auto add = [&](std::size_t j, double y, double em, double z, const std::string& where) {
      check.statistic += z * z;
      if (std::abs(z) >= std::abs(worst_z)) {
        worst_z = z;
        check.worst = fmt::format("{}{}: model {:.5g}, emulator {:.5g} (z {:+.1f})",
                                  matched[j].measured->key.label(), where, y, em, z);
      }
    };
    for (std::int64_t id = first; id < first + verify_reps; ++id) {
      const auto it = records.find(id);
      if (it == records.end() || !working_values(it->second, matched, wv)) continue;
      for (std::size_t j = 0; j < nf; ++j) sum[j] += wv[j];
      ++ok;
    }
    for (std::size_t j = 0; j < nf && ok > 0; ++j) {
      const double ybar = sum[j] / ok;
      add(j, ybar, m_em[j][0], (ybar - m_em[j][0]) / std::sqrt(v_em[j][0] + n_em[j] / ok), "");
    }
    for (std::size_t p = 0; p < spread_at.size(); ++p) {
      const auto it = records.find(first + verify_reps + static_cast<std::int64_t>(p));
      if (it == records.end() || !working_values(it->second, matched, wv)) continue;
      ++spread_ok;
      const std::string where = fmt::format(" at ({:.3g})", fmt::join(it->second.theta, ", "));
      for (std::size_t j = 0; j < nf; ++j) {
        const double z = (wv[j] - m_em[j][p + 1]) / std::sqrt(v_em[j][p + 1] + n_em[j]);
        add(j, wv[j], m_em[j][p + 1], z, where);
      }
    }
    check.checked = ok > 0;
    check.theta = theta_of(u.data());
    check.runs = ok;
    check.spread_runs = spread_ok;
    check.dof = static_cast<int>(nf) * ((ok > 0 ? 1 : 0) + spread_ok);
    check.p_value = ok > 0 ? Eigen::numext::igammac(0.5 * check.dof, 0.5 * check.statistic) : 0.0;
    check.passed = ok > 0 && check.p_value >= options.verify_p;
    if (check.passed) return false;
    // Wrong where it matters: the next stage starts afresh, its intervals not yet settled.
    stable_stages = 0;
    prev.clear();
    return true;
  };

  while (!stopped) {
    fit();
    post = posterior();
    std::vector<detail::Marginal> cur;
    for (int k = 0; k < d; ++k) cur.push_back(detail::marginal(post, k, options.credible_mass));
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
    const int lo_left = (two ? options.max_evaluations : top_budget) - done_at[0];
    const int hi_left = two ? top_budget - done_at[1] : 0;
    if (settled || (lo_left <= 0 && hi_left <= 0)) {
      if (check_fails()) continue;
      break;
    }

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
    std::vector<std::vector<double>> taken[2];
    for (const auto& [id, r] : records)
      taken[r.level == 1 ? 1 : 0].push_back(unit_of(r.theta, params));
    std::vector<Plan> plans;
    // Expensive points first; each is also run at the cheap level (nested designs), while the
    // cheap budget lasts.
    const auto hi_new =
        two ? pick(cand, order, taken[1], std::min(options.high_batch_size, hi_left))
            : std::vector<std::vector<double>>{};
    int lo_want = std::max(0, std::min(options.batch_size, lo_left));
    for (const auto& u : hi_new) {
      plans.push_back({theta_of(u.data()), 1, 1});
      if (lo_want > 0) {
        plans.push_back({theta_of(u.data()), 0, 1});
        taken[0].push_back(u);
        --lo_want;
      }
    }
    for (const auto& u : pick(cand, order, taken[0], lo_want))
      plans.push_back({theta_of(u.data()), 0, 1});
    if (plans.empty()) {  // the posterior is resolved to the design's spacing
      if (check_fails()) continue;
      break;
    }
    evaluate(plans);
  }
  result.stages = stage;
  result.levels.resize(levels.size());
  for (std::size_t l = 0; l < levels.size(); ++l) result.levels[l].level = levels[l]->level();
  for (const auto& [id, r] : records) {
    result.evaluations.push_back(r);
    auto& ls = result.levels[static_cast<std::size_t>(r.level == 1 && two ? 1 : 0)];
    ++ls.runs;
    ls.run_time_s += r.wall_time_s;
    if (!r.ok) {
      ++result.evaluations_failed;
      ++ls.failed;
    }
  }
  result.evaluations_new = new_runs;
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  if (stopped) return result;
  result.complete = true;
  result.posterior_method = post.method;

  // Parameters.
  const std::vector<double> map_u = map_point(post, d);
  auto verdict_of = [&](double c, const std::string& name) {
    if (c < options.identifiable_contraction) {
      return fmt::format(
          "not identified: the posterior is nearly as wide as the prior (contraction {:.2f} < "
          "{:.2f}); the measured features do not constrain {}",
          c, options.identifiable_contraction, name);
    }
    if (c < 2.0 * options.identifiable_contraction)
      return fmt::format("weakly identified (contraction {:.2f})", c);
    return fmt::format("identified (contraction {:.2f})", c);
  };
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
    const auto m99 = detail::marginal(post, k, 0.99);
    r.ci99_low = p.from_unit(m99.lo);
    r.ci99_high = p.from_unit(m99.hi);
    r.estimate = r.median;
    r.prior_sd = p.width() / std::sqrt(12.0);
    r.contraction = 1.0 - r.sd / r.prior_sd;
    r.identifiable = r.contraction >= options.identifiable_contraction;
    r.verdict = verdict_of(r.contraction, p.name);
    if (!r.identifiable) {
      const double w = p.width(), tenth = 0.1 * w;
      const bool low_cut = r.ci99_low - p.lo >= tenth, high_cut = p.hi - r.ci99_high >= tenth;
      if (low_cut != high_cut) {
        r.bound = low_cut ? "below" : "above";
        r.bound_value = low_cut ? r.ci99_low : r.ci99_high;
        r.verdict += fmt::format("; the data bound it {}: {} {} {:.3g} (99 %)", r.bound, p.name,
                                 low_cut ? ">" : "<", r.bound_value);
      }
    }
    result.parameters.push_back(std::move(r));
  }
  result.correlation = detail::correlation(post);
  if (check.checked) {
    std::string at = fmt::format("at the estimate ({:.3g})", fmt::join(check.theta, ", "));
    if (check.spread_runs > 0) {
      at += fmt::format(" and at {} points across its {:g} % region", check.spread_runs,
                        100 * options.credible_mass);
    }
    if (check.passed) {
      check.message = fmt::format(
          "the emulator agrees with level {} {}: {} runs, chi^2 {:.1f} on {} "
          "dof, p = {:.2g}{}",
          levels[static_cast<std::size_t>(top)]->level(), at, check.runs + check.spread_runs,
          check.statistic, check.dof, check.p_value,
          check.rounds > 1 ? fmt::format(", after {} checks", check.rounds) : std::string());
    } else {
      check.message = fmt::format(
          "the emulator disagrees with level {} {}: chi^2 {:.1f} on {} dof, "
          "p = {:.2g}; worst {}. The fit refined again with those runs until the budget ran "
          "out; raise {} for a fit whose estimate is checked",
          levels[static_cast<std::size_t>(top)]->level(), at, check.statistic, check.dof,
          check.p_value, check.worst, two ? "--high-evaluations" : "--evaluations");
      for (auto& p : result.parameters) {
        if (!p.identifiable) continue;
        p.identifiable = false;
        p.verdict = fmt::format(
            "not verified: {} by the emulator, which disagrees with the model at the estimate "
            "(p = {:.2g}); not written to the calibrated scene",
            p.verdict, check.p_value);
      }
    }
  }

  // Residuals at the joint MAP.
  std::vector<double> mean(1), var(1);
  std::vector<double> total_var(matched.size());
  for (std::size_t j = 0; j < matched.size(); ++j) {
    const auto& m = *matched[j].measured;
    const auto& em = *emulators[j];
    em.predict(map_u, mean, var);
    const double noise = em.noise_variance();
    total_var[j] = matched[j].target.fixed_var + var[0];
    FeatureResidual f;
    f.key = m.key;
    f.unit = m.unit;
    f.log_space = m.log_space;
    f.residual = m.mean - mean[0];
    f.z = f.residual / std::sqrt(total_var[j]);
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
    const GaussianProcess& topgp = em.two_level() ? em.delta() : em.low();
    e.length_scales = topgp.hyper().length_scales;
    e.signal_sd = std::sqrt(topgp.hyper().signal_variance);
    e.noise_sd = std::sqrt(noise);
    e.two_level = em.two_level();
    e.rho = em.rho();
    if (em.two_level()) e.low_length_scales = em.low().hyper().length_scales;
    result.emulators.push_back(std::move(e));
  }

  // Does each condition respond to the parameters? Range of the emulator mean over the
  // initial design (which fills the prior box) against the feature's total sd.
  std::vector<std::string> condition_order;
  {
    std::vector<double> vm(static_cast<std::size_t>(n0)), vv(static_cast<std::size_t>(n0));
    std::map<std::string, double> sens;
    for (std::size_t j = 0; j < matched.size(); ++j) {
      emulators[j]->predict(lhs, vm, vv);
      const auto [lo, hi] = std::minmax_element(vm.begin(), vm.end());
      const double s = (*hi - *lo) / std::sqrt(total_var[j]);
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
      condition_order.push_back(m.key.condition);
    }
  }

  // Where each parameter is seen: the posterior from one condition's features at a time.
  if (condition_order.size() > 1) {
    for (std::size_t ci = 0; ci < condition_order.size(); ++ci) {
      detail::Surrogate sub;
      sub.d = d;
      sub.nu = sur.nu;
      for (std::size_t j = 0; j < matched.size(); ++j) {
        if (matched[j].measured->key.condition != condition_order[ci]) continue;
        sub.targets.push_back(sur.targets[j]);
        sub.gps.push_back(sur.gps[j]);
      }
      const auto sp = posterior_of(sub, std::max(2000, options.mcmc_samples / 4), 0x7e57 + ci);
      for (int k = 0; k < d; ++k) {
        const auto m = detail::marginal(sp, k, options.credible_mass);
        result.parameters[static_cast<std::size_t>(k)].contraction_by_condition.emplace_back(
            condition_order[ci], 1.0 - m.sd * std::sqrt(12.0));
      }
    }
    for (auto& p : result.parameters) {
      std::string seen, unseen;
      for (const auto& [c, v] : p.contraction_by_condition) {
        auto& s = v >= options.identifiable_contraction ? seen : unseen;
        s += fmt::format("{}{} ({:.2f})", s.empty() ? "" : ", ", c, v);
      }
      if (seen.empty()) {
        p.regimes = "no condition identifies it alone: " + unseen;
      } else {
        p.regimes = "identified from " + seen + (unseen.empty() ? "" : "; not at " + unseen);
      }
    }
  }

  // Which features carried the fit: Fisher information at the MAP.
  {
    const double h = 0.01;
    std::vector<std::vector<double>> info(matched.size(), std::vector<double>(d, 0.0));
    std::vector<double> total(static_cast<std::size_t>(d), 0.0);
    for (std::size_t j = 0; j < matched.size(); ++j) {
      for (int k = 0; k < d; ++k) {
        std::vector<double> up = map_u, dn = map_u;
        up[static_cast<std::size_t>(k)] = std::min(1.0, map_u[static_cast<std::size_t>(k)] + h);
        dn[static_cast<std::size_t>(k)] = std::max(0.0, map_u[static_cast<std::size_t>(k)] - h);
        double mu = 0, md = 0, v = 0;
        emulators[j]->predict(up, std::span<double>(&mu, 1), std::span<double>(&v, 1));
        emulators[j]->predict(dn, std::span<double>(&md, 1), std::span<double>(&v, 1));
        const double g =
            (mu - md) / (up[static_cast<std::size_t>(k)] - dn[static_cast<std::size_t>(k)]);
        info[j][static_cast<std::size_t>(k)] = g * g / total_var[j];
        total[static_cast<std::size_t>(k)] += info[j][static_cast<std::size_t>(k)];
      }
    }
    for (std::size_t j = 0; j < matched.size(); ++j) {
      FeatureInformation fi;
      fi.key = matched[j].measured->key;
      for (int k = 0; k < d; ++k) {
        const double t = total[static_cast<std::size_t>(k)];
        fi.share.push_back(t > 0 ? info[j][static_cast<std::size_t>(k)] / t : 0.0);
        fi.mean_share += fi.share.back() / d;
      }
      result.information.push_back(std::move(fi));
    }
    std::stable_sort(result.information.begin(), result.information.end(),
                     [](const auto& a, const auto& b) { return a.mean_share > b.mean_share; });
    double cum = 0;
    for (auto& fi : result.information) {
      fi.carried = cum < 0.8 && fi.mean_share > 0;
      cum += fi.mean_share;
    }
  }

  // Can the model fit the measurement at all?
  {
    auto& mf = result.model_form;
    for (const auto& f : result.features) mf.statistic += f.z * f.z;
    mf.dof = static_cast<int>(result.features.size()) - d;
    mf.checked = mf.dof >= 1;
    mf.p_value = mf.checked ? Eigen::numext::igammac(0.5 * mf.dof, 0.5 * mf.statistic) : 1.0;
    mf.discrepancy = mf.checked && mf.p_value < options.model_form_p;
    std::vector<const FeatureResidual*> worst;
    for (const auto& f : result.features) worst.push_back(&f);
    std::stable_sort(worst.begin(), worst.end(),
                     [](auto a, auto b) { return std::abs(a->z) > std::abs(b->z); });
    std::string list;
    for (std::size_t i = 0; i < std::min<std::size_t>(3, worst.size()); ++i) {
      list +=
          fmt::format("{}{} measured {:.5g}, model {:.5g} (z {:+.1f})", i ? "; " : "",
                      worst[i]->key.label(), worst[i]->measured, worst[i]->simulated, worst[i]->z);
    }
    if (mf.discrepancy) {
      mf.message = fmt::format(
          "model-form discrepancy: no parameter value of level {} fits the measurement "
          "(chi^2 {:.1f} on {} dof, p = {:.2g} < {:g}); worst residuals: {}",
          sim.level(), mf.statistic, mf.dof, mf.p_value, options.model_form_p, list);
      for (auto& p : result.parameters) {
        if (!options.model_form_overrides_verdicts) break;
        p.identifiable = false;
        p.verdict = fmt::format(
            "model-form discrepancy: the interval is of a model that does not fit the "
            "measurement (p = {:.2g}); fit at a level that models what the recordings hold",
            mf.p_value);
      }
    } else if (!mf.checked) {
      mf.message = fmt::format(
          "model form not checked: {} features for {} parameters leave no degree of freedom",
          result.features.size(), d);
    } else {
      mf.message =
          fmt::format("the model fits the measurement (chi^2 {:.1f} on {} dof, p = {:.2g})",
                      mf.statistic, mf.dof, mf.p_value);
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
    const double ll_top = *std::max_element(ll.begin(), ll.end());
    L.value.assign(static_cast<std::size_t>(gy), std::vector<double>(static_cast<std::size_t>(g)));
    for (int iy = 0; iy < gy; ++iy) {
      for (int ix = 0; ix < g; ++ix) {
        L.value[static_cast<std::size_t>(iy)][static_cast<std::size_t>(ix)] =
            ll[static_cast<std::size_t>(iy * g + ix)] - ll_top;
      }
    }
  }
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  return result;
}

}  // namespace damprig::calibration
