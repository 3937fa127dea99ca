#include "damprig/calibration/parameter.hpp"

#include <algorithm>
#include <cstdlib>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"

namespace damprig::calibration {
namespace {

std::vector<std::string> split(std::string_view text, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(sep, start), text.size());
    std::string item(text.substr(start, end - start));
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (!item.empty()) out.push_back(item);
    start = end + 1;
  }
  return out;
}

bool is_restitution(std::string_view name) { return name.rfind("restitution", 0) == 0; }

double parse_number(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size()) {
    throw ConfigError(fmt::format("{}: '{}' is not a number", what, text));
  }
  return v;
}

}  // namespace

const std::vector<std::string>& known_parameter_names() {
  static const std::vector<std::string> names = {"restitution_pw", "friction_pw", "restitution_pp",
                                                 "friction_pp"};
  return names;
}

ParameterSpec default_parameter(std::string_view name) {
  const auto& known = known_parameter_names();
  if (std::find(known.begin(), known.end(), name) == known.end()) {
    throw ConfigError(fmt::format("calibration parameter '{}' is unknown: must be one of {}", name,
                                  fmt::join(known, ", ")));
  }
  if (is_restitution(name)) return {std::string(name), 0.05, 0.95};
  return {std::string(name), 0.05, 1.0};
}

std::vector<ParameterSpec> parse_parameters(std::string_view fit_list,
                                            const std::vector<std::string>& bounds) {
  std::vector<ParameterSpec> params;
  for (const auto& name : split(fit_list, ',')) {
    for (const auto& p : params) {
      if (p.name == name) throw ConfigError(fmt::format("--fit lists '{}' twice", name));
    }
    params.push_back(default_parameter(name));
  }
  if (params.empty() || params.size() > 4) {
    throw ConfigError(fmt::format("--fit '{}': must name 1 to 4 parameters", fit_list));
  }
  for (const auto& b : bounds) {
    const auto eq = b.find('=');
    const auto colon = b.find(':', eq == std::string::npos ? 0 : eq);
    if (eq == std::string::npos || colon == std::string::npos) {
      throw ConfigError(fmt::format("--bounds '{}': must be name=lo:hi", b));
    }
    const std::string name = b.substr(0, eq);
    auto it = std::find_if(params.begin(), params.end(),
                           [&](const ParameterSpec& p) { return p.name == name; });
    if (it == params.end()) {
      throw ConfigError(
          fmt::format("--bounds '{}': '{}' is not among the fitted parameters", b, name));
    }
    const double lo = parse_number(b.substr(eq + 1, colon - eq - 1), "--bounds " + b);
    const double hi = parse_number(b.substr(colon + 1), "--bounds " + b);
    const double max_lo = is_restitution(name) ? 0.01 : 0.0;
    const double max_hi = is_restitution(name) ? 1.0 : 10.0;
    if (!(lo >= max_lo && hi <= max_hi && lo < hi)) {
      throw ConfigError(
          fmt::format("--bounds '{}': must satisfy {} <= lo < hi <= {}", b, max_lo, max_hi));
    }
    it->lo = lo;
    it->hi = hi;
  }
  return params;
}

}  // namespace damprig::calibration
