#include "damprig/calibration/synthetic_simulator.hpp"

#include <chrono>
#include <cmath>
#include <thread>

#include <fmt/format.h>

#include "damprig/calibration/design.hpp"
#include "damprig/calibration/parameter.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::calibration {

SyntheticSpec read_synthetic_spec(ConfigReader r) {
  SyntheticSpec s;
  s.restitution_effect =
      r.number_or("restitution_effect", s.restitution_effect, Range::non_negative());
  s.noise_rel = r.number_or("noise_rel", s.noise_rel, Range::closed(0.0, 1.0));
  s.cost_s = r.number_or("cost_s", s.cost_s, Range::closed(0.0, 10.0));
  s.restitution_pw = r.number_or("restitution_pw", s.restitution_pw, Range::closed(0.01, 1.0));
  s.friction_pw = r.number_or("friction_pw", s.friction_pw, Range::closed(0.0, 10.0));
  s.restitution_pp = r.number_or("restitution_pp", s.restitution_pp, Range::closed(0.01, 1.0));
  s.friction_pp = r.number_or("friction_pp", s.friction_pp, Range::closed(0.0, 10.0));
  auto conds = r.tables("conditions");
  if (!conds.empty()) {
    s.conditions.clear();
    for (auto& c : conds) {
      SyntheticCondition sc;
      sc.rpm = c.number("rpm", Range::positive());
      sc.id = c.string_or("id", fmt::format("rpm{:g}", sc.rpm));
      sc.locked = c.boolean_or("locked", false);
      c.finish();
      s.conditions.push_back(sc);
    }
  }
  r.finish();
  return s;
}

SyntheticSimulator::SyntheticSimulator(SyntheticSpec spec) : spec_(std::move(spec)) {}

std::vector<FeatureKey> SyntheticSimulator::features() const {
  std::vector<FeatureKey> keys;
  for (const auto& c : spec_.conditions) {
    for (const char* n : {"radial_rms", "axial_rms", "gmf_h1"}) keys.push_back({c.id, n});
  }
  return keys;
}

std::string SyntheticSimulator::description() const {
  return fmt::format("synthetic rig, {} conditions, k_e = {:g}, noise {:g}",
                     spec_.conditions.size(), spec_.restitution_effect, spec_.noise_rel);
}

Evaluation SyntheticSimulator::evaluate(const ParameterValues& values, std::uint64_t seed) const {
  for (const auto& [name, v] : values) (void)default_parameter(name);  // unknown -> ConfigError
  const double e = value_or(values, "restitution_pw", spec_.restitution_pw);
  const double mu = value_or(values, "friction_pw", spec_.friction_pw);
  const double epp = value_or(values, "restitution_pp", spec_.restitution_pp);
  const double mupp = value_or(values, "friction_pp", spec_.friction_pp);
  const double ke = spec_.restitution_effect;
  if (spec_.cost_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(spec_.cost_s));
  Rng rng(seed);
  std::vector<double> out;
  for (const auto& c : spec_.conditions) {
    const double s = c.rpm / 600.0;
    // A locked bed: the features stay at the parameter-free equivalent-mass response.
    const double ee = c.locked ? 0.5 : e, mm = c.locked ? 0.3 : mu;
    const double epp_c = c.locked ? 0.5 : epp, mupp_c = c.locked ? 0.3 : mupp;
    const double kk = c.locked ? 0.0 : ke;
    const double radial =
        1.0 + 1.5 * std::exp(-2.5 * mm * s) + kk * 0.6 * ee * (1.2 - mm) + 0.3 * mupp_c * s;
    const double axial = 0.5 + 0.8 * mm * mm * s + kk * 0.5 * std::sin(2.5 * ee) * s + 0.2 * epp_c;
    const double gmf =
        2.0 / (1.0 + 3.0 * mm * s) + kk * 0.7 * (ee - 0.3) * (ee - 0.3) + 0.4 * mupp_c * mupp_c;
    for (double f : {radial, axial, gmf})
      out.push_back(f * std::exp(spec_.noise_rel * rng.normal()));
  }
  return {std::move(out), {}};
}

}  // namespace damprig::calibration
