#include "damprig/report/report_calibration.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::report {

namespace {

using nlohmann::json;

// Typed access to a JSON value with the source and JSON path in every message.
struct Reader {
  const std::string& source;

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw DataError(fmt::format("{}: {}: {}", source, path, what));
  }
  const json& need(const json& obj, const std::string& path, const char* key) const {
    if (!obj.is_object()) fail(path, "must be an object");
    const auto it = obj.find(key);
    if (it == obj.end()) fail(path + "." + key, "required key missing");
    return *it;
  }
  double number(const json& v, const std::string& path) const {
    // null stands for an unknown value, as in the analysis JSON.
    if (v.is_null()) return kNaN;
    if (!v.is_number()) fail(path, "must be a number");
    return v.get<double>();
  }
  double number_or(const json& obj, const std::string& path, const char* key, double dflt) const {
    const auto it = obj.find(key);
    return it == obj.end() ? dflt : number(*it, path + "." + key);
  }
  std::string string(const json& v, const std::string& path) const {
    if (!v.is_string()) fail(path, "must be a string");
    return v.get<std::string>();
  }
  std::string string_or(const json& obj, const std::string& path, const char* key) const {
    const auto it = obj.find(key);
    return it == obj.end() ? std::string() : string(*it, path + "." + key);
  }
  const json& array(const json& v, const std::string& path) const {
    if (!v.is_array()) fail(path, "must be an array");
    return v;
  }
  std::vector<double> numbers(const json& v, const std::string& path) const {
    std::vector<double> out;
    for (std::size_t i = 0; i < array(v, path).size(); ++i) {
      out.push_back(number(v[i], fmt::format("{}[{}]", path, i)));
    }
    return out;
  }
  void increasing(const std::vector<double>& g, const std::string& path) const {
    if (g.size() < 2) fail(path, "needs at least 2 grid values");
    for (std::size_t i = 0; i + 1 < g.size(); ++i) {
      if (!(g[i] < g[i + 1]) || !std::isfinite(g[i + 1]) || !std::isfinite(g[i])) {
        fail(fmt::format("{}[{}]", path, i + 1), "grid must be finite and strictly increasing");
      }
    }
  }
};

}  // namespace

CalibrationResult parse_calibration_result(std::string_view text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw DataError(fmt::format("{}: not valid JSON: {}", source, e.what()));
  }
  const Reader r{source};
  if (!doc.is_object()) r.fail("$", "the calibration result must be a JSON object");
  CalibrationResult c;
  c.source = source;
  c.model_level = r.string_or(doc, "$", "model_level");
  // "credible_mass" is the calibration engine's name for the same probability.
  c.ci_level = r.number_or(doc, "$", "ci_level", r.number_or(doc, "$", "credible_mass", 0.95));
  if (const auto it = doc.find("complete"); it != doc.end()) {
    if (!it->is_boolean()) r.fail("$.complete", "must be true or false");
    c.complete = it->get<bool>();
  }
  if (!(c.ci_level > 0 && c.ci_level < 1)) r.fail("$.ci_level", "must be in (0, 1)");

  const json& params = r.array(r.need(doc, "$", "parameters"), "$.parameters");
  if (params.empty()) r.fail("$.parameters", "needs at least one parameter");
  for (std::size_t i = 0; i < params.size(); ++i) {
    const std::string p = fmt::format("$.parameters[{}]", i);
    CalibratedParameter q;
    q.name = r.string(r.need(params[i], p, "name"), p + ".name");
    q.unit = r.string_or(params[i], p, "unit");
    q.estimate = r.number(r.need(params[i], p, "estimate"), p + ".estimate");
    q.ci_low = r.number(r.need(params[i], p, "ci_low"), p + ".ci_low");
    q.ci_high = r.number(r.need(params[i], p, "ci_high"), p + ".ci_high");
    if (const auto it = params[i].find("identifiable"); it != params[i].end()) {
      if (!it->is_boolean()) r.fail(p + ".identifiable", "must be true or false");
      q.identifiable = it->get<bool>();
    }
    q.verdict = r.string_or(params[i], p, "verdict");
    q.regimes = r.string_or(params[i], p, "regimes");
    if (const auto it = params[i].find("bound"); it != params[i].end() && it->is_object())
      q.bound = r.string_or(*it, p + ".bound", "side");
    if (std::isfinite(q.estimate) && std::isfinite(q.ci_low) && std::isfinite(q.ci_high) &&
        !(q.ci_low <= q.estimate && q.estimate <= q.ci_high)) {
      r.fail(p, fmt::format("needs ci_low <= estimate <= ci_high (got {:g} <= {:g} <= {:g})",
                            q.ci_low, q.estimate, q.ci_high));
    }
    c.parameters.push_back(std::move(q));
  }

  if (const auto it = doc.find("correlation");
      it != doc.end() && !it->is_null() && !(it->is_array() && it->empty())) {
    // Either {names, matrix} or a bare matrix over the parameters in their order.
    const bool bare = it->is_array();
    const std::string mp = bare ? "$.correlation" : "$.correlation.matrix";
    if (bare) {
      for (const auto& q : c.parameters) c.correlation_names.push_back(q.name);
    } else {
      const json& names = r.array(r.need(*it, "$.correlation", "names"), "$.correlation.names");
      for (std::size_t i = 0; i < names.size(); ++i) {
        c.correlation_names.push_back(
            r.string(names[i], fmt::format("$.correlation.names[{}]", i)));
      }
    }
    const json& m = bare ? r.array(*it, mp) : r.array(r.need(*it, "$.correlation", "matrix"), mp);
    const std::size_t k = c.correlation_names.size();
    if (m.size() != k) r.fail(mp, fmt::format("must have {} rows", k));
    for (std::size_t i = 0; i < k; ++i) {
      const auto row = r.numbers(m[i], fmt::format("{}[{}]", mp, i));
      if (row.size() != k)
        r.fail(fmt::format("{}[{}]", mp, i), fmt::format("must have {} values", k));
      c.correlation.insert(c.correlation.end(), row.begin(), row.end());
    }
  }

  const auto land = doc.find("landscape");
  // A landscape with an empty grid (not computed) is the same as none.
  const bool has_land = land != doc.end() && !land->is_null() &&
                        !(land->is_object() && land->contains("x") && (*land)["x"].is_array() &&
                          (*land)["x"].empty());
  if (has_land) {
    const auto it = land;
    const std::string p = "$.landscape";
    auto& l = c.landscape;
    l.x_name = r.string(r.need(*it, p, "x_name"), p + ".x_name");
    l.y_name = r.string(r.need(*it, p, "y_name"), p + ".y_name");
    l.value_name = r.string_or(*it, p, "value_name");
    if (l.value_name.empty()) l.value_name = r.string_or(*it, p, "quantity");
    if (l.value_name.empty()) l.value_name = "value";
    l.x = r.numbers(r.need(*it, p, "x"), p + ".x");
    l.y = r.numbers(r.need(*it, p, "y"), p + ".y");
    r.increasing(l.x, p + ".x");
    // A one-parameter calibration has a one-row landscape over x and no y grid.
    if (!l.y.empty()) r.increasing(l.y, p + ".y");
    const json& v = r.array(r.need(*it, p, "value"), p + ".value");
    const std::size_t rows = l.y.empty() ? 1 : l.y.size();
    if (v.size() != rows) {
      r.fail(p + ".value", fmt::format("must have one row per y value ({})", rows));
    }
    for (std::size_t j = 0; j < v.size(); ++j) {
      const auto row = r.numbers(v[j], fmt::format("{}.value[{}]", p, j));
      if (row.size() != l.x.size()) {
        r.fail(fmt::format("{}.value[{}]", p, j),
               fmt::format("must have one value per x value ({})", l.x.size()));
      }
      l.value.insert(l.value.end(), row.begin(), row.end());
    }
  }

  if (const auto it = doc.find("features"); it != doc.end() && !it->is_null()) {
    const json& f = r.array(*it, "$.features");
    for (std::size_t i = 0; i < f.size(); ++i) {
      const std::string p = fmt::format("$.features[{}]", i);
      CalibrationFeature x;
      x.condition = r.string(r.need(f[i], p, "condition"), p + ".condition");
      x.name = r.string(r.need(f[i], p, "name"), p + ".name");
      x.unit = r.string_or(f[i], p, "unit");
      x.measured = r.number(r.need(f[i], p, "measured"), p + ".measured");
      x.measured_sd = r.number_or(f[i], p, "measured_sd", kNaN);
      x.simulated = r.number(r.need(f[i], p, "simulated"), p + ".simulated");
      c.features.push_back(std::move(x));
    }
  }
  if (const auto it = doc.find("levels"); it != doc.end() && it->is_array()) {
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string p = fmt::format("$.levels[{}]", i);
      CalibrationLevel l;
      l.level = r.string(r.need((*it)[i], p, "level"), p + ".level");
      const double runs = r.number(r.need((*it)[i], p, "runs"), p + ".runs");
      if (!(runs >= 0 && runs < 1e9)) r.fail(p + ".runs", "must be a count >= 0");
      l.runs = static_cast<int>(runs);
      l.run_time_s = r.number_or((*it)[i], p, "run_time_s", 0.0);
      c.levels.push_back(std::move(l));
    }
  }
  if (const auto it = doc.find("information"); it != doc.end() && it->is_array()) {
    for (std::size_t i = 0; i < it->size(); ++i) {
      const std::string p = fmt::format("$.information[{}]", i);
      const auto& x = (*it)[i];
      if (!x.is_object()) r.fail(p, "must be an object");
      const auto carried = x.find("carried");
      if (carried != x.end() && !carried->is_boolean()) r.fail(p + ".carried", "must be true or false");
      if (carried != x.end() && carried->get<bool>()) {
        c.carried_features.push_back(r.string(r.need(x, p, "condition"), p + ".condition") + "/" +
                                     r.string(r.need(x, p, "name"), p + ".name"));
      }
    }
  }
  if (const auto it = doc.find("model_form"); it != doc.end() && it->is_object()) {
    c.model_form = r.string_or(*it, "$.model_form", "message");
    c.model_form_discrepancy = it->value("discrepancy", false);
  }
  if (const auto it = doc.find("verification"); it != doc.end() && it->is_object()) {
    c.verification = r.string_or(*it, "$.verification", "message");
    c.verification_failed = !it->value("passed", true);
  }
  return c;
}

CalibrationResult load_calibration_result(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(fmt::format("{}: cannot open the calibration result", path.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_calibration_result(ss.str(), path.string());
}

}  // namespace damprig::report
