#include "damprig/calibration/result_json.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

namespace damprig::calibration {
namespace {

// JSON has no NaN or infinity: such values are written as null.
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

std::string result_to_json(const CalibrationResult& r, const CalibrationOptions& o,
                           const MeasuredData& measured, const ResultContext& c, int indent) {
  using nlohmann::json;
  json j;
  j["format"] = "damprig-calibration";
  j["version"] = 1;
  j["complete"] = r.complete;
  j["model_level"] = c.model_level;
  j["model_level_reasons"] = c.level_reasons;
  j["parameters"] = json::array();
  for (const auto& p : r.parameters) {
    j["parameters"].push_back({{"name", p.name},
                               {"estimate", num(p.estimate)},
                               {"ci_low", num(p.ci_low)},
                               {"ci_high", num(p.ci_high)},
                               {"ci99_low", num(p.ci99_low)},
                               {"ci99_high", num(p.ci99_high)},
                               {"identifiable", p.identifiable},
                               {"verdict", p.verdict},
                               {"map", num(p.map)},
                               {"mean", num(p.mean)},
                               {"median", num(p.median)},
                               {"sd", num(p.sd)},
                               {"prior_low", p.lo},
                               {"prior_high", p.hi},
                               {"prior_sd", num(p.prior_sd)},
                               {"contraction", num(p.contraction)}});
    if (!p.bound.empty()) {
      j["parameters"].back()["bound"] = {
          {"side", p.bound}, {"value", num(p.bound_value)}, {"level", 0.99}};
    }
    if (!p.contraction_by_condition.empty()) {
      auto& q = j["parameters"].back();
      for (const auto& [cond, v] : p.contraction_by_condition)
        q["contraction_by_condition"][cond] = num(v);
      q["regimes"] = p.regimes;
    }
  }
  j["ci_level"] = o.credible_mass;
  j["correlation"] = {{"names", json::array()}, {"matrix", r.correlation}};
  for (const auto& p : r.parameters) j["correlation"]["names"].push_back(p.name);
  j["landscape"] = {
      {"x_name", r.landscape.x_name},
      {"y_name", r.landscape.y_name},
      {"x", r.landscape.x},
      {"y", r.landscape.y},
      {"value", r.landscape.value},
      {"quantity", "log posterior on the emulator, maximum 0; value[i][j] at (x[j], y[i])"}};
  j["features"] = json::array();
  for (const auto& f : r.features) {
    j["features"].push_back({{"condition", f.key.condition},
                             {"name", f.key.name},
                             {"unit", f.unit},
                             {"log_space", f.log_space},
                             {"measured", num(f.measured)},
                             {"measured_sd", num(f.measured_sd)},
                             {"simulated", num(f.simulated)},
                             {"simulated_sd", num(f.simulated_sd)},
                             {"residual", num(f.residual)},
                             {"z", num(f.z)}});
  }
  j["conditions"] = json::array();
  for (const auto& k : r.conditions) {
    j["conditions"].push_back({{"condition", k.condition},
                               {"sensitivity", num(k.sensitivity)},
                               {"informative", k.informative}});
  }
  j["emulators"] = json::array();
  for (const auto& e : r.emulators) {
    j["emulators"].push_back({{"condition", e.key.condition},
                              {"name", e.key.name},
                              {"length_scales", e.length_scales},
                              {"signal_sd", num(e.signal_sd)},
                              {"noise_sd", num(e.noise_sd)}});
    if (e.two_level) {
      j["emulators"].back()["rho"] = num(e.rho);
      j["emulators"].back()["low_length_scales"] = e.low_length_scales;
    }
  }
  j["information"] = json::array();
  for (const auto& fi : r.information) {
    json share;
    for (std::size_t k = 0; k < fi.share.size() && k < r.parameters.size(); ++k)
      share[r.parameters[k].name] = num(fi.share[k]);
    j["information"].push_back({{"condition", fi.key.condition},
                                {"name", fi.key.name},
                                {"share", share},
                                {"mean_share", num(fi.mean_share)},
                                {"carried", fi.carried}});
  }
  j["model_form"] = {{"checked", r.model_form.checked},
                     {"statistic", num(r.model_form.statistic)},
                     {"dof", r.model_form.dof},
                     {"p_value", num(r.model_form.p_value)},
                     {"discrepancy", r.model_form.discrepancy},
                     {"message", r.model_form.message}};
  if (r.verification.checked) {
    j["verification"] = {{"passed", r.verification.passed},
                         {"rounds", r.verification.rounds},
                         {"theta", r.verification.theta},
                         {"runs", r.verification.runs},
                         {"spread_runs", r.verification.spread_runs},
                         {"statistic", num(r.verification.statistic)},
                         {"dof", r.verification.dof},
                         {"p_value", num(r.verification.p_value)},
                         {"worst", r.verification.worst},
                         {"message", r.verification.message}};
  } else {
    j["verification"] = nullptr;
  }
  j["levels"] = json::array();
  for (const auto& l : r.levels) {
    j["levels"].push_back({{"level", l.level},
                           {"runs", l.runs},
                           {"failed", l.failed},
                           {"run_time_s", num(l.run_time_s)}});
  }
  j["likelihood"] = {{"discrepancy_fraction", o.likelihood.discrepancy_fraction},
                     {"student_dof", o.likelihood.student_dof}};
  j["search"] = {
      {"initial_points",
       o.initial_points > 0 ? o.initial_points : 15 * static_cast<int>(o.parameters.size())},
      {"initial_replicates", o.initial_replicates},
      {"batch_size", o.batch_size},
      {"max_evaluations", o.max_evaluations},
      {"stop_change", o.stop_change},
      {"seed", o.seed},
      {"high_evaluations", r.levels.size() > 1 ? o.high_evaluations : 0},
      {"stages", r.stages},
      {"posterior", r.posterior_method},
      {"evaluator", r.evaluator},
      {"wall_time_s", r.wall_time_s}};
  j["evaluations"] = {{"total", r.evaluations.size()},
                      {"new", r.evaluations_new},
                      {"reused", r.evaluations_reused},
                      {"failed", r.evaluations_failed},
                      {"log", c.evaluation_log}};
  if (c.include_evaluations) {
    json list = json::array();
    for (const auto& e : r.evaluations) {
      json x{{"id", e.id}, {"theta", e.theta}, {"seed", e.seed},
             {"ok", e.ok}, {"level", e.level}, {"features", e.features}};
      if (!e.ok) x["error"] = e.error;
      list.push_back(std::move(x));
    }
    j["evaluations"]["list"] = std::move(list);
  }
  json sources = json::array();
  for (const auto& s : measured.sources)
    sources.push_back({{"path", s.path}, {"sha256", s.sha256}});
  j["provenance"] = {{"measured", sources},
                     {"scene", c.scene_path},
                     {"scene_sha256", c.scene_sha256},
                     {"software_version", c.software_version},
                     {"git_hash", c.git_hash},
                     {"command_line", c.command_line},
                     {"calibrated_scene", c.calibrated_scene}};
  return j.dump(indent);
}

}  // namespace damprig::calibration
