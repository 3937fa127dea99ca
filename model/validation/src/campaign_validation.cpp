// A lab's recorded campaign as a validation: the measured trial means are the reference, each
// condition's operating point and damper the run.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/analysis/procedure.hpp"
#include "damprig/analysis/profile.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/validation/validation.hpp"

namespace damprig::validation {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct MeasuredCondition {
  std::string id;
  double rpm = 0.0;
  bool baseline = false;
  std::string kind = "none";
  json damper;
  std::vector<std::vector<std::pair<std::string, double>>> trials;  // scalar metrics per trial
};

double trial_mean(const MeasuredCondition& c, const std::string& metric, double& sd) {
  std::vector<double> v;
  for (const auto& t : c.trials) {
    for (const auto& [k, x] : t)
      if (k == metric) v.push_back(x);
  }
  double m = 0.0;
  for (double x : v) m += x / static_cast<double>(v.size());
  double q = 0.0;
  for (double x : v) q += (x - m) * (x - m);
  sd = v.size() > 1 ? std::sqrt(q / static_cast<double>(v.size() - 1)) : 0.0;
  return v.empty() ? std::nan("") : m;
}

}  // namespace

ValidationSpec campaign_validation(const CampaignValidationOptions& o) {
  json manifest;
  {
    std::ifstream in(o.campaign);
    if (!in) throw IoError(fmt::format("{}: cannot open the campaign manifest", o.campaign.string()));
    try {
      in >> manifest;
    } catch (const json::exception& e) {
      throw IoError(fmt::format("{}: not valid JSON: {}", o.campaign.string(), e.what()));
    }
  }
  if (manifest.value("format", std::string()) != "damprig-campaign") {
    throw IoError(fmt::format("{}: not a damprig campaign manifest (format damprig-campaign)",
                              o.campaign.string()));
  }
  ConfigDocument pd = o.profile.empty() ? parse_config(analysis::builtin_chung2023_text(),
                                                       "builtin:chung2023")
                                        : load_config_file(o.profile);
  for (const auto& a : o.profile_set) apply_override(pd, a);
  const analysis::AnalysisProfile profile = analysis::load_profile(pd);

  std::vector<MeasuredCondition> conds;
  std::map<std::string, std::size_t> by_id;
  for (const auto& c : manifest.at("conditions")) {
    MeasuredCondition m;
    m.id = c.at("id").get<std::string>();
    m.rpm = c.at("rpm").get<double>();
    m.baseline = c.value("baseline", false);
    if (c.contains("damper") && c["damper"].is_object()) {
      m.damper = c["damper"];
      m.kind = m.damper.value("kind", std::string("none"));
    }
    by_id[m.id] = conds.size();
    conds.push_back(std::move(m));
  }
  for (const auto& t : manifest.at("trials")) {
    const auto it = by_id.find(t.at("condition_id").get<std::string>());
    if (it == by_id.end()) continue;
    const fs::path file = o.campaign.parent_path() / t.at("file").get<std::string>();
    auto res = analysis::analyze_recording(profile, acquisition::read_recording(file),
                                           file.string());
    conds[it->second].trials.push_back(res.scalar_metrics());
  }

  ValidationSpec spec;
  spec.source = o.campaign.string();
  spec.name = manifest.value("name", o.campaign.stem().string());
  spec.description = fmt::format("campaign {} ({} conditions) against the scene {}", spec.name,
                                 conds.size(), o.scene.filename().string());
  spec.scene = o.scene;
  spec.profile = o.profile;
  spec.profile_set = o.profile_set;
  spec.duration_s = o.duration_s > 0 ? o.duration_s : manifest.value("trial_duration_s", 10.0);
  spec.reference = "measured";
  const auto make_run = [&](const MeasuredCondition& c, std::vector<std::string>& gaps) {
    Condition run;
    run.rpm = c.rpm;
    run.label = c.id;
    if (c.kind == "equivalent_mass" || c.kind == "bolted_mass" || c.kind == "none") {
      run.scene_set.push_back(fmt::format("damper.kind=\"{}\"", c.kind));
      if (c.kind != "none") {
        if (c.damper.contains("fill_ratio") && c.damper["fill_ratio"].is_number()) {
          run.scene_set.push_back(
              fmt::format("damper.fill_ratio={:.17g}", c.damper["fill_ratio"].get<double>()));
        }
        if (c.damper.contains("bead_diameter_m") && c.damper["bead_diameter_m"].is_number()) {
          run.scene_set.push_back(fmt::format("damper.bead_diameter_mm={:.17g}",
                                              1e3 * c.damper["bead_diameter_m"].get<double>()));
        }
      }
    } else if (c.kind == "particles") {
      run.scene_set.push_back("damper.kind=\"particles\"");
      gaps.push_back("beads (material, size, fill, holes) as the scene's DEM damper file has "
                     "them, not read from the campaign's metadata");
    } else {
      throw ConfigError(fmt::format("{}: condition {}: damper kind '{}' has no model (none, "
                                    "equivalent_mass, bolted_mass, particles)",
                                    o.campaign.string(), c.id, c.kind));
    }
    return run;
  };
  for (const auto& c : conds) {
    if (c.trials.empty()) continue;
    std::vector<std::string> gaps;
    const Condition run = make_run(c, gaps);
    for (const auto& metric : o.metrics) {
      double sd = 0.0;
      const double mean = trial_mean(c, metric, sd);
      if (!std::isfinite(mean)) {
        throw ConfigError(fmt::format("metric '{}' is not produced by the analysis profile '{}'",
                                      metric, profile.name));
      }
      Row r;
      r.id = fmt::format("{}.{}", c.id, metric);
      r.metric = metric;
      r.unit = "m/s^2";
      r.paper = mean;
      r.source = fmt::format("campaign {}, condition {}: mean of {} trials, sd {:.3g}", spec.name,
                             c.id, c.trials.size(), sd);
      r.condition = run;
      r.damper = c.kind == "particles";
      r.model_gaps = gaps;
      spec.rows.push_back(std::move(r));
    }
    // A damper condition against its baseline at the same speed.
    if (c.baseline) continue;
    const auto base = std::find_if(conds.begin(), conds.end(), [&](const MeasuredCondition& b) {
      return b.baseline && std::abs(b.rpm - c.rpm) < 0.5 && !b.trials.empty();
    });
    if (base == conds.end()) continue;
    double sd = 0.0;
    const double a = trial_mean(c, "radial_rms", sd), b = trial_mean(*base, "radial_rms", sd);
    Row r;
    r.id = fmt::format("{}.reduction", c.id);
    r.quantity = Quantity::kReduction;
    r.metric = "radial_rms";
    r.unit = "%";
    r.paper = 100.0 * (1.0 - a / b);
    r.source = fmt::format("campaign {}: radial RMS of {} against baseline {}", spec.name, c.id,
                           base->id);
    r.condition = run;
    std::vector<std::string> unused;
    r.control = make_run(*base, unused);
    r.damper = c.kind == "particles";
    r.model_gaps = gaps;
    spec.rows.push_back(std::move(r));
  }
  if (spec.rows.empty()) {
    throw DataError(fmt::format("{}: no condition with a recorded trial", o.campaign.string()));
  }
  return spec;
}

}  // namespace damprig::validation
