#include <cmath>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>

#include "damprig/common/thread_pool.hpp"

#include "damprig/calibration/calibrator.hpp"
#include "damprig/calibration/synthetic_simulator.hpp"
#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::calibration;

namespace {

CalibrationOptions two_parameter_options() {
  CalibrationOptions o;
  o.parameters = {default_parameter("restitution_pw"), default_parameter("friction_pw")};
  o.max_evaluations = 200;
  o.seed = 2024;
  return o;
}

CalibrationResult run(const Simulator& sim, const MeasuredData& m, const CalibrationOptions& o,
                      int threads = 2) {
  auto ev = make_thread_pool_evaluator(sim, {}, threads);
  std::vector<std::string> names;
  for (const auto& p : o.parameters) names.push_back(p.name);
  ev = make_thread_pool_evaluator(sim, names, threads);
  return calibrate(sim, m, o, *ev);
}

const ParameterResult& param(const CalibrationResult& r, const std::string& name) {
  for (const auto& p : r.parameters) {
    if (p.name == name) return p;
  }
  FAIL("no parameter " << name);
  return r.parameters.front();
}

}  // namespace

TEST_CASE("recovers a known (e, mu) with the truth inside the credible region", "[calibration]") {
  // 1 % run-to-run and trial scatter, and 1 % model discrepancy (the twin's model is exact):
  // the features then pin e to a few hundredths. With the default 5 % discrepancy the honest
  // 90 % interval of e is about 0.36 wide and its median sits up to 0.06 off the truth.
  SyntheticSpec spec;
  spec.noise_rel = 0.01;
  const SyntheticSimulator sim(spec);
  const double e = 0.62, mu = 0.34;
  const auto measured =
      synthetic_measurement(sim, {{"restitution_pw", e}, {"friction_pw", mu}}, 5, 77);
  auto o = two_parameter_options();
  o.likelihood.discrepancy_fraction = 0.01;
  const auto r = run(sim, measured, o);
  REQUIRE(r.complete);
  CHECK(r.evaluations.size() <= 200);
  const auto& pe = param(r, "restitution_pw");
  const auto& pm = param(r, "friction_pw");
  INFO("e " << pe.estimate << " [" << pe.ci_low << ", " << pe.ci_high << "] mu " << pm.estimate
            << " [" << pm.ci_low << ", " << pm.ci_high << "] evals " << r.evaluations.size());
  // The brief's acceptance bound: within 0.05 of the truth for each identifiable parameter.
  CHECK(pe.identifiable);
  CHECK(pm.identifiable);
  CHECK(std::abs(pe.estimate - e) < 0.05);
  CHECK(std::abs(pm.estimate - mu) < 0.05);
  CHECK(pe.ci_low <= e);
  CHECK(e <= pe.ci_high);
  CHECK(pm.ci_low <= mu);
  CHECK(mu <= pm.ci_high);
  // The fit is good: every feature within 3 of its total sd.
  for (const auto& f : r.features) CHECK(std::abs(f.z) < 3.0);
  CHECK(r.correlation.size() == 2);
  CHECK(r.correlation[0][0] == 1.0);
  CHECK(r.landscape.value.size() == r.landscape.y.size());
  CHECK(r.landscape.value.front().size() == r.landscape.x.size());
}

TEST_CASE("reports restitution as not identified when no feature depends on it", "[calibration]") {
  SyntheticSpec spec;
  spec.restitution_effect = 0.0;
  const SyntheticSimulator sim(spec);
  const double mu = 0.55;
  const auto measured =
      synthetic_measurement(sim, {{"restitution_pw", 0.4}, {"friction_pw", mu}}, 5, 5);
  const auto r = run(sim, measured, two_parameter_options());
  REQUIRE(r.complete);
  const auto& pe = param(r, "restitution_pw");
  const auto& pm = param(r, "friction_pw");
  INFO(pe.verdict << " | " << pm.verdict);
  CHECK_FALSE(pe.identifiable);
  CHECK(pe.verdict.rfind("not identified", 0) == 0);
  // A flat posterior covers nearly the whole prior (90 % interval of a uniform is 0.9 wide).
  CHECK(pe.ci_high - pe.ci_low > 0.7 * (pe.hi - pe.lo));
  CHECK(pm.identifiable);
  CHECK(std::abs(pm.estimate - mu) < 0.05);
}

TEST_CASE("a locked-bed condition is reported as carrying no information", "[calibration]") {
  SyntheticSpec spec;
  spec.conditions = {{"rpm400", 400, false}, {"rpm1000", 1000, true}};
  const SyntheticSimulator sim(spec);
  const auto measured =
      synthetic_measurement(sim, {{"restitution_pw", 0.5}, {"friction_pw", 0.3}}, 5, 9);
  auto o = two_parameter_options();
  o.max_evaluations = 100;
  const auto r = run(sim, measured, o);
  REQUIRE(r.conditions.size() == 2);
  CHECK(r.conditions[0].condition == "rpm400");
  CHECK(r.conditions[0].informative);
  CHECK(r.conditions[1].condition == "rpm1000");
  CHECK_FALSE(r.conditions[1].informative);
}

TEST_CASE("results do not depend on the thread count", "[calibration]") {
  // The shared pool with three threads, whatever DAMPRIG_THREADS the test run sets.
  struct Threads {
    Threads() { damprig::ThreadPool::set_threads(3); }
    ~Threads() { damprig::ThreadPool::set_threads(0); }
  } threads_for_this_test;
  const SyntheticSimulator sim(SyntheticSpec{});
  const auto measured =
      synthetic_measurement(sim, {{"restitution_pw", 0.3}, {"friction_pw", 0.6}}, 5, 1);
  auto o = two_parameter_options();
  o.max_evaluations = 70;
  const auto a = run(sim, measured, o, 1);
  const auto b = run(sim, measured, o, 3);
  REQUIRE(a.evaluations.size() == b.evaluations.size());
  for (std::size_t i = 0; i < a.evaluations.size(); ++i) {
    CHECK(a.evaluations[i].theta == b.evaluations[i].theta);
    CHECK(a.evaluations[i].features == b.evaluations[i].features);
  }
  for (std::size_t k = 0; k < 2; ++k) {
    CHECK(a.parameters[k].estimate == b.parameters[k].estimate);
    CHECK(a.parameters[k].ci_low == b.parameters[k].ci_low);
    CHECK(a.parameters[k].ci_high == b.parameters[k].ci_high);
  }
}

TEST_CASE("a stopped calibration resumes from its log and equals an uninterrupted run",
          "[calibration][io]") {
  const SyntheticSimulator sim(SyntheticSpec{});
  const auto measured =
      synthetic_measurement(sim, {{"restitution_pw", 0.7}, {"friction_pw", 0.25}}, 5, 3);
  test::TempDir dir;
  auto o = two_parameter_options();
  o.max_evaluations = 90;
  const auto whole = run(sim, measured, o);

  o.log_path = dir / "evals.jsonl";
  o.stop_after_new = 37;  // inside the initial design's replicates
  const auto part = run(sim, measured, o);
  CHECK_FALSE(part.complete);
  CHECK(part.evaluations_new == 37);

  o.stop_after_new = 20;  // second stop inside a refinement stage
  o.resume = true;
  const auto part2 = run(sim, measured, o);
  CHECK_FALSE(part2.complete);
  CHECK(part2.evaluations_reused == 37);

  o.stop_after_new = -1;
  const auto resumed = run(sim, measured, o);
  REQUIRE(resumed.complete);
  CHECK(resumed.evaluations_reused == 57);
  CHECK(resumed.evaluations_new == static_cast<int>(whole.evaluations.size()) - 57);
  REQUIRE(resumed.evaluations.size() == whole.evaluations.size());
  for (std::size_t i = 0; i < whole.evaluations.size(); ++i) {
    CHECK(resumed.evaluations[i].features == whole.evaluations[i].features);
  }
  for (std::size_t k = 0; k < 2; ++k) {
    CHECK(resumed.parameters[k].estimate == whole.parameters[k].estimate);
    CHECK(resumed.parameters[k].ci_low == whole.parameters[k].ci_low);
    CHECK(resumed.parameters[k].ci_high == whole.parameters[k].ci_high);
  }
  // A complete log is reused whole: nothing is run again.
  const auto again = run(sim, measured, o);
  CHECK(again.evaluations_new == 0);

  // Another problem cannot resume this log.
  auto other = o;
  other.parameters[1].hi = 0.9;
  CHECK_THROWS_AS(run(sim, measured, other), ConfigError);
}

namespace {
// Diverges in one corner of the box, like a DEM run that blows up at low damping.
class FlakySimulator final : public Simulator {
 public:
  std::vector<FeatureKey> features() const override { return inner_.features(); }
  Evaluation evaluate(const ParameterValues& v, std::uint64_t seed) const override {
    if (value_or(v, "restitution_pw", 0) > 0.85 && value_or(v, "friction_pw", 1) < 0.2) {
      return {
          {},
          Status::anomaly("energy_growth", 0.1, "energy growth beyond the policy at t = 0.1 s")};
    }
    return inner_.evaluate(v, seed);
  }
  std::string level() const override { return "synthetic"; }
  std::string description() const override { return "flaky"; }

 private:
  SyntheticSimulator inner_{SyntheticSpec{}};
};
}  // namespace

TEST_CASE("failed runs are recorded and the fit carries on", "[calibration]") {
  const FlakySimulator sim;
  const auto measured =
      synthetic_measurement(sim, {{"restitution_pw", 0.5}, {"friction_pw", 0.5}}, 5, 8);
  auto o = two_parameter_options();
  o.max_evaluations = 80;
  const auto r = run(sim, measured, o);
  REQUIRE(r.complete);
  CHECK(r.evaluations_failed > 0);
  CHECK(std::abs(param(r, "friction_pw").estimate - 0.5) < 0.05);
}

TEST_CASE("three parameters: MCMC on the emulator recovers the identifiable ones",
          "[calibration]") {
  const SyntheticSimulator sim(SyntheticSpec{});
  const ParameterValues truth{{"restitution_pw", 0.45}, {"friction_pw", 0.4}, {"friction_pp", 0.6}};
  const auto measured = synthetic_measurement(sim, truth, 5, 21);
  CalibrationOptions o;
  o.parameters = {default_parameter("restitution_pw"), default_parameter("friction_pw"),
                  default_parameter("friction_pp")};
  o.max_evaluations = 200;
  o.mcmc_samples = 8000;
  o.seed = 5;
  const auto r = run(sim, measured, o);
  REQUIRE(r.complete);
  CHECK(r.posterior_method == "mcmc 8000");
  for (const auto& [name, value] : truth) {
    const auto& p = param(r, name);
    INFO(name << " " << p.estimate << " [" << p.ci_low << ", " << p.ci_high << "] " << p.verdict);
    CHECK(p.ci_low <= value);
    CHECK(value <= p.ci_high);
    // An identified parameter's posterior is narrow enough to pin the median near the truth.
    // A weakly identified one (contraction 0.3-0.5) only promises a credible interval that
    // holds the truth, checked above: its median may sit a quarter of the box away.
    if (p.verdict.starts_with("identified")) CHECK(std::abs(p.median - value) < 0.08);
  }
}

namespace {
// Friction acts only below 0.3, as a bed that sticks to the wall above some friction: the
// features cannot tell 0.4 from 0.9, but they do exclude the low end.
class StickingSimulator final : public Simulator {
 public:
  std::vector<FeatureKey> features() const override { return inner_.features(); }
  Evaluation evaluate(const ParameterValues& v, std::uint64_t seed) const override {
    ParameterValues c = v;
    for (auto& [n, x] : c) {
      if (n == "friction_pw") x = std::min(x, 0.3);
    }
    return inner_.evaluate(c, seed);
  }
  std::string level() const override { return "synthetic"; }
  std::string description() const override { return "sticking above friction 0.3"; }

 private:
  SyntheticSimulator inner_{SyntheticSpec{}};
};
}  // namespace

TEST_CASE("a parameter that is not identified but bounded on one side says so",
          "[calibration]") {
  const StickingSimulator sim;
  const auto measured =
      synthetic_measurement(sim, {{"restitution_pw", 0.5}, {"friction_pw", 0.7}}, 5, 8);
  auto o = two_parameter_options();
  o.max_evaluations = 80;
  const auto r = run(sim, measured, o);
  REQUIRE(r.complete);
  const auto& mu = param(r, "friction_pw");
  INFO(mu.verdict << " [" << mu.ci99_low << ", " << mu.ci99_high << "]");
  CHECK_FALSE(mu.identifiable);
  CHECK(mu.bound == "below");
  CHECK(mu.bound_value == mu.ci99_low);
  CHECK(mu.bound_value > 0.15);
  CHECK(mu.bound_value < 0.7);
  CHECK(mu.verdict.find("the data bound it below: friction_pw >") != std::string::npos);
  // Restitution is identified: no bound is claimed for it.
  const auto& e = param(r, "restitution_pw");
  CHECK(e.identifiable);
  CHECK(e.bound.empty());
}
