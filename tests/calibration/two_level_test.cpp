// The two-level (multi-fidelity) calibration on the analytic rig: the cheap level is the
// synthetic rig with no restitution effect (as the pendulum level models friction only), the
// expensive one the full rig.
#include <cmath>
#include <string>

#include <catch2/catch.hpp>

#include "damprig/calibration/calibrator.hpp"
#include "damprig/calibration/propose.hpp"
#include "damprig/calibration/synthetic_simulator.hpp"
#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::calibration;

namespace {

struct Levels {
  SyntheticSimulator cheap, full;
  explicit Levels(double noise = 0.01)
      : cheap([&] {
          SyntheticSpec s;
          s.noise_rel = noise;
          s.restitution_effect = 0.0;
          s.level = "synthetic_friction_only";
          return s;
        }()),
        full([&] {
          SyntheticSpec s;
          s.noise_rel = noise;
          return s;
        }()) {}
};

CalibrationOptions two_level_options() {
  CalibrationOptions o;
  o.parameters = {default_parameter("restitution_pw"), default_parameter("friction_pw")};
  o.likelihood.discrepancy_fraction = 0.01;
  o.max_evaluations = 60;
  o.high_evaluations = 20;
  o.seed = 11;
  return o;
}

CalibrationResult run_two(const Levels& l, const MeasuredData& m, const CalibrationOptions& o,
                          int threads = 2) {
  auto ev =
      make_thread_pool_evaluator({&l.cheap, &l.full}, {"restitution_pw", "friction_pw"}, threads);
  return calibrate({&l.cheap, &l.full}, m, o, *ev);
}

const ParameterResult& two_level_param(const CalibrationResult& r, const std::string& name) {
  for (const auto& p : r.parameters) {
    if (p.name == name) return p;
  }
  FAIL("no parameter " << name);
  return r.parameters.front();
}

}  // namespace

TEST_CASE("two levels recover (e, mu) from 20 expensive runs where the cheap level is blind to e",
          "[calibration][two_level]") {
  const Levels l;
  const double e = 0.62, mu = 0.34;
  const auto measured =
      synthetic_measurement(l.full, {{"restitution_pw", e}, {"friction_pw", mu}}, 5, 77);
  auto o = two_level_options();
  const auto r = run_two(l, measured, o);
  REQUIRE(r.complete);
  REQUIRE(r.levels.size() == 2);
  CHECK(r.levels[1].runs <= 20);
  CHECK(r.levels[0].runs <= 60);
  const auto& pe = two_level_param(r, "restitution_pw");
  const auto& pm = two_level_param(r, "friction_pw");
  INFO(pe.estimate << " [" << pe.ci_low << ", " << pe.ci_high << "] " << pe.verdict);
  INFO(pm.estimate << " [" << pm.ci_low << ", " << pm.ci_high << "] " << pm.verdict);
  CHECK(pe.identifiable);
  CHECK(pm.identifiable);
  CHECK(std::abs(pe.estimate - e) <= 0.05);
  CHECK(std::abs(pm.estimate - mu) <= 0.05);
  CHECK(pe.ci_low <= e);
  CHECK(e <= pe.ci_high);
  CHECK(pm.ci_low <= mu);
  CHECK(mu <= pm.ci_high);
  for (const auto& em : r.emulators) CHECK(em.two_level);
  CHECK_FALSE(r.model_form.discrepancy);
  // Every condition's features carry something; the ranking names at least one carrier.
  REQUIRE(r.information.size() == measured.features.size());
  CHECK(r.information.front().carried);
  CHECK(r.information.front().mean_share >= r.information.back().mean_share);
  double sum_e = 0;
  for (const auto& fi : r.information) sum_e += fi.share[0];
  CHECK(sum_e == Approx(1.0));

  // The cheap level alone cannot see e, and says so.
  auto single = o;
  single.high_evaluations = 0;
  auto ev = make_thread_pool_evaluator(l.cheap, {"restitution_pw", "friction_pw"}, 2);
  const auto cheap_only = calibrate(l.cheap, measured, single, *ev);
  CHECK_FALSE(two_level_param(cheap_only, "restitution_pw").identifiable);
}

TEST_CASE("two-level fit: a condition where the beds are locked shows no information on e",
          "[calibration][two_level]") {
  SyntheticSpec cs, fs;
  cs.noise_rel = fs.noise_rel = 0.01;
  cs.restitution_effect = 0;
  cs.conditions = fs.conditions = {{"rpm200", 200, false}, {"rpm600", 600, true}};
  const SyntheticSimulator cheap(cs), full(fs);
  const auto measured =
      synthetic_measurement(full, {{"restitution_pw", 0.4}, {"friction_pw", 0.3}}, 5, 5);
  auto ev = make_thread_pool_evaluator({&cheap, &full}, {"restitution_pw", "friction_pw"}, 2);
  const auto r = calibrate({&cheap, &full}, measured, two_level_options(), *ev);
  REQUIRE(r.complete);
  const auto& pe = two_level_param(r, "restitution_pw");
  REQUIRE(pe.contraction_by_condition.size() == 2);
  CHECK(pe.contraction_by_condition[0].first == "rpm200");
  CHECK(pe.contraction_by_condition[0].second >= 0.3);
  CHECK(pe.contraction_by_condition[1].second < 0.3);
  CHECK(pe.regimes.find("identified from rpm200") == 0);
  CHECK(pe.regimes.find("not at rpm600") != std::string::npos);
  for (const auto& fi : r.information) {
    if (fi.key.condition == "rpm600") {
      CHECK(fi.mean_share < 0.05);  // emulator noise, not signal
      CHECK_FALSE(fi.carried);
    }
  }
}

TEST_CASE("a measurement from a richer model than the fit's is a model-form discrepancy",
          "[calibration][two_level]") {
  // Recorded with restitution acting, fitted at the level without it: no (e, mu) reproduces
  // all nine features, and the result says so instead of a confident interval.
  const Levels l(0.005);
  const auto measured =
      synthetic_measurement(l.full, {{"restitution_pw", 0.9}, {"friction_pw", 0.2}}, 5, 9);
  auto o = two_level_options();
  o.high_evaluations = 0;
  o.likelihood.discrepancy_fraction = 0.005;
  auto ev = make_thread_pool_evaluator(l.cheap, {"restitution_pw", "friction_pw"}, 2);
  const auto r = calibrate(l.cheap, measured, o, *ev);
  REQUIRE(r.complete);
  INFO(r.model_form.message);
  CHECK(r.model_form.checked);
  CHECK(r.model_form.dof == 7);
  CHECK(r.model_form.discrepancy);
  CHECK(r.model_form.message.find("model-form discrepancy") == 0);
  for (const auto& p : r.parameters) {
    CHECK_FALSE(p.identifiable);
    CHECK(p.verdict.find("model-form discrepancy") == 0);
  }
  // The same measurement at the levels that model it fits.
  auto o2 = two_level_options();
  o2.likelihood.discrepancy_fraction = 0.005;
  const auto r2 = run_two(l, measured, o2);
  INFO(r2.model_form.message);
  CHECK_FALSE(r2.model_form.discrepancy);
}

TEST_CASE("a stopped two-level calibration resumes and equals an uninterrupted run",
          "[calibration][two_level][io]") {
  const Levels l;
  const auto measured =
      synthetic_measurement(l.full, {{"restitution_pw", 0.5}, {"friction_pw", 0.4}}, 5, 3);
  auto o = two_level_options();
  const auto whole = run_two(l, measured, o, 1);
  test::TempDir dir;
  o.log_path = dir / "evals.jsonl";
  o.stop_after_new = 40;  // inside the design: cheap and expensive runs in flight
  const auto part = run_two(l, measured, o);
  CHECK_FALSE(part.complete);
  o.stop_after_new = -1;
  o.resume = true;
  const auto resumed = run_two(l, measured, o);
  REQUIRE(resumed.complete);
  CHECK(resumed.evaluations_reused == 40);
  REQUIRE(resumed.evaluations.size() == whole.evaluations.size());
  for (std::size_t i = 0; i < whole.evaluations.size(); ++i) {
    CHECK(resumed.evaluations[i].level == whole.evaluations[i].level);
    CHECK(resumed.evaluations[i].features == whole.evaluations[i].features);
  }
  for (std::size_t k = 0; k < 2; ++k) {
    CHECK(resumed.parameters[k].estimate == whole.parameters[k].estimate);
    CHECK(resumed.parameters[k].ci_high == whole.parameters[k].ci_high);
  }
  // A single-level run cannot take over the two-level log.
  auto single = o;
  single.high_evaluations = 0;
  auto ev = make_thread_pool_evaluator(l.full, {"restitution_pw", "friction_pw"}, 2);
  CHECK_THROWS_AS(calibrate(l.full, measured, single, *ev), ConfigError);
}

TEST_CASE("two levels with fewer than 2 expensive runs are refused", "[calibration][two_level]") {
  const Levels l;
  const auto measured =
      synthetic_measurement(l.full, {{"restitution_pw", 0.5}, {"friction_pw", 0.4}}, 5, 3);
  auto o = two_level_options();
  o.high_evaluations = 1;
  CHECK_THROWS_AS(run_two(l, measured, o), ConfigError);
  o.high_evaluations = 2;
  o.high_replicates = 3;  // more seeds per point than the budget has runs
  CHECK_THROWS_AS(run_two(l, measured, o), ConfigError);
}

TEST_CASE("propose ranks a condition that sees the parameters above a locked one",
          "[calibration][propose]") {
  SyntheticSpec s;
  s.noise_rel = 0.01;
  s.conditions = {{"rpm600", 600, true}, {"rpm400", 400, false}, {"rpm800", 800, false}};
  const SyntheticSimulator sim(s);
  CurrentFit fit;
  fit.parameters = {default_parameter("restitution_pw"), default_parameter("friction_pw")};
  fit.estimate = {0.5, 0.3};
  fit.sd = {0.2, 0.2};  // a wide posterior: any informative condition shrinks it
  fit.discrepancy_fraction = 0.01;
  auto ev = make_thread_pool_evaluator(sim, {"restitution_pw", "friction_pw"}, 2);
  const auto p = propose_conditions(sim, fit, ProposalOptions{}, *ev);
  REQUIRE(p.size() == 3);
  CHECK(p.back().condition == "rpm600");
  CHECK(p.back().mean_shrinkage < 0.01);
  CHECK(p.front().mean_shrinkage > 0.3);
  CHECK_FALSE(p.front().best_feature.empty());
  // A tighter posterior has less to gain from the same recording.
  auto tight = fit;
  tight.sd = {0.02, 0.02};
  const auto q = propose_conditions(sim, tight, ProposalOptions{}, *ev);
  CHECK(q.front().mean_shrinkage < p.front().mean_shrinkage);
  // A bad fit is refused: a zero sd, a correlation matrix of the wrong shape.
  auto bad = tight;
  bad.sd = {0.0, 0.02};
  CHECK_THROWS_AS(propose_conditions(sim, bad, ProposalOptions{}, *ev), ConfigError);
  bad = tight;
  bad.correlation = {{1.0, 0.2}};
  CHECK_THROWS_AS(propose_conditions(sim, bad, ProposalOptions{}, *ev), ConfigError);
}

TEST_CASE("the spread check runs its points inside the posterior's region, out of the budget",
          "[calibration][two_level]") {
  const Levels l;
  const auto measured =
      synthetic_measurement(l.full, {{"restitution_pw", 0.5}, {"friction_pw", 0.4}}, 5, 3);
  auto o = two_level_options();
  o.verify_spread = 4;
  const auto r = run_two(l, measured, o);
  REQUIRE(r.complete);
  INFO(r.verification.message);
  REQUIRE(r.verification.checked);
  CHECK(r.verification.spread_runs == 4);
  CHECK(r.verification.dof == 9 * 5);
  CHECK(r.levels[1].runs <= o.high_evaluations);
  CHECK(r.verification.message.find("and at 4 points across its 90 % region") != std::string::npos);
  // The last check's runs are the last expensive records: the MAP's replicates, then the
  // spread points, each one seed, apart from the MAP and from one another.
  std::vector<const EvaluationRecord*> hi;
  for (const auto& e : r.evaluations) {
    if (e.level == 1) hi.push_back(&e);
  }
  REQUIRE(hi.size() >= 6);
  const auto& map_theta = r.verification.theta;
  for (std::size_t i = hi.size() - 4; i < hi.size(); ++i) {
    CHECK(hi[i]->theta != map_theta);
    for (std::size_t k = 0; k < 2; ++k) {
      CHECK(hi[i]->theta[k] >= r.parameters[k].ci99_low);
      CHECK(hi[i]->theta[k] <= r.parameters[k].ci99_high);
    }
    for (std::size_t j = hi.size() - 4; j < i; ++j) CHECK(hi[i]->theta != hi[j]->theta);
  }
  CHECK(hi[hi.size() - 5]->theta == map_theta);
  // Invalid counts are refused.
  o.verify_spread = 33;
  CHECK_THROWS_AS(run_two(l, measured, o), ConfigError);
}
