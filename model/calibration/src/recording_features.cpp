#include "damprig/calibration/recording_features.hpp"

#include <algorithm>
#include <map>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"

namespace damprig::calibration {

MeasuredData assemble_measured(const std::vector<TrialMetrics>& trials, bool ratio_to_baseline) {
  // condition -> trial number -> trial (damper or baseline)
  std::map<std::string, std::map<int, const TrialMetrics*>> damper, baseline;
  for (const auto& t : trials) {
    auto& slot = (t.baseline ? baseline : damper)[t.condition];
    if (slot.count(t.trial)) {
      throw DataError(fmt::format(
          "{}: trial {} of condition {} ({}) is measured twice (also {}); give each trial once",
          t.label, t.trial, t.condition, t.baseline ? "baseline" : "damper",
          slot.at(t.trial)->label));
    }
    slot[t.trial] = &t;
  }
  MeasuredData out;
  auto feature = [&](const std::string& condition, const std::string& name) -> MeasuredFeature& {
    auto it = std::find_if(out.features.begin(), out.features.end(), [&](const auto& f) {
      return f.key.condition == condition && f.key.name == name;
    });
    if (it != out.features.end()) return *it;
    out.features.push_back({{condition, name}, ratio_to_baseline ? "1" : "", {}, true, 0, 0, 0});
    return out.features.back();
  };
  for (const auto& [condition, by_trial] : damper) {
    for (const auto& [n, t] : by_trial) {
      if (!ratio_to_baseline) {
        for (const auto& [name, v] : t->values) feature(condition, name).trials.push_back(v);
        continue;
      }
      const auto bc = baseline.find(condition);
      if (bc == baseline.end() || !bc->second.count(n)) {
        throw DataError(fmt::format(
            "{}: damper trial {} of condition {} has no baseline (equivalent-mass) trial {} to "
            "form its ratio; record the baseline condition with the same trial numbers, or set "
            "calibration.ratio_to_baseline = false",
            t->label, n, condition, n));
      }
      const TrialMetrics& b = *bc->second.at(n);
      for (const auto& [name, v] : t->values) {
        const auto it = std::find_if(b.values.begin(), b.values.end(),
                                     [&](const auto& p) { return p.first == name; });
        if (it == b.values.end() || !(it->second != 0.0)) {
          throw DataError(fmt::format("{}: metric {} is missing or zero, so no ratio", b.label, name));
        }
        feature(condition, name + ".ratio").trials.push_back(v / it->second);
      }
    }
  }
  if (out.features.empty()) {
    throw DataError(
        "calibrate: the measured recordings hold no damper trial (damper.kind = particles); "
        "baseline trials alone cannot calibrate the beads");
  }
  compute_statistics(out);
  return out;
}

}  // namespace damprig::calibration
