// The rig simulator: one candidate (e, mu) -> for each condition a gear-model run with the
// particle damper coupled as an external load on its gear body -> the simulated SignalBlock
// through the same analysis profile as the measurements -> the named scalar metrics.
#include "rig_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "damprig/analysis/procedure.hpp"
#include "damprig/analysis/profile.hpp"
#include "damprig/calibration/parameter.hpp"
#include "damprig/calibration/recording_features.hpp"
#include "damprig/calibration/sha256.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/random.hpp"
#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_particle_damper.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/gear/scene_spec.hpp"
#include "damprig/gear/simulation.hpp"
#include "damprig/scene/coupled_scene.hpp"

namespace damprig::calibration::detail {
namespace {

namespace fs = std::filesystem;

struct Condition {
  std::string id;
  double rpm = 0;
};

class RigSimulator final : public Simulator, public RecordingFeatureSource {
 public:
  RigSimulator(ConfigDocument gear, damper::DamperSpec damper, analysis::AnalysisProfile profile,
               std::vector<Condition> conditions, std::vector<std::string> features,
               std::vector<std::string> scene_set, double duration_s, std::string body,
               std::string name, bool ratio, double tolerance, double speed_scatter,
               double load_scatter)
      : gear_(std::move(gear)),
        damper_(std::move(damper)),
        profile_(std::move(profile)),
        conditions_(std::move(conditions)),
        features_(std::move(features)),
        scene_set_(std::move(scene_set)),
        duration_s_(duration_s),
        body_(std::move(body)),
        name_(std::move(name)),
        ratio_(ratio),
        tolerance_(tolerance),
        speed_scatter_(speed_scatter),
        load_scatter_(load_scatter) {
    // Each condition's scene is edited and parsed here, once: an evaluation changes only the
    // noise seed and the contact coefficients, by typed edits of these specs.
    for (const auto& c : conditions_) {
      ConfigDocument doc = gear_;
      gear::SceneOverrides ov;
      ov.set = scene_set_;
      // The beads' mass reaches the gear through the damper load, not as added mass.
      ov.set.push_back("damper.kind=\"particles\"");
      ov.set.push_back("damper.body=\"" + body_ + "\"");
      ov.set.push_back(fmt::format("damper.tolerance={:.17g}", tolerance_));
      ov.rpm = c.rpm;
      ov.duration_s = duration_s_;
      gear::apply_scene_overrides(doc, ov);
      specs_.push_back(gear::load_scene(doc));
    }
  }

  void set_level(damper::DamperLevel level) { level_ = level; }
  void set_model_fingerprint(std::string f) { fingerprint_ = std::move(f); }
  std::string model_fingerprint() const override { return fingerprint_; }
  /// Names this level's own overrides in level(): "dem2d (dem:...steps_per_contact=10)".
  void set_level_note(std::string note) { level_note_ = std::move(note); }

  std::vector<FeatureKey> features() const override {
    std::vector<FeatureKey> keys;
    for (const auto& c : conditions_) {
      for (const auto& f : features_) keys.push_back({c.id, ratio_ ? f + ".ratio" : f});
    }
    return keys;
  }
  std::string level() const override {
    const std::string name = damper::damper_level_name(level_);
    return level_note_.empty() ? name : name + " (" + level_note_ + ")";
  }
  std::string description() const override {
    return fmt::format("rig '{}': gear model + particle damper ({}), {} conditions", name_, level(),
                       conditions_.size());
  }

  // The coupled scene of condition c with the candidate's contact values; `level` empty lets
  // the selector pick (from its locked-bed probe), as `damprig simulate` does.
  scene::SceneModel scene(const Condition& c, const ParameterValues& values, std::uint64_t seed,
                          std::optional<damper::DamperLevel> level,
                          bool needs_restitution = false, bool scatter = true) const {
    const gear::SceneSpec& base = spec_of(c);
    gear::SceneSpec spec = base;
    spec.sensor.noise_seed = seed & 0x7fffffffffffffffull;  // as a scene file could hold it
    if (scatter && (speed_scatter_ > 0 || load_scatter_ > 0)) {
      // The bench's own trial-to-trial scatter of speed and load, drawn per run as the
      // simulated rig draws it per trial: a tumbling bed answers it in its mean, not only in
      // its spread, so runs at the nominal point would fit a recording that has it with a
      // bias. The baseline of the run shares the draw, as a trial shares it with its control.
      // The condition's index is mixed in: condition i runs seed + i, so without it trial t of
      // one speed would draw what trial t + 1 of the previous one drew.
      const auto index = static_cast<std::uint64_t>(&base - specs_.data());
      Rng rng(derive_seed(derive_seed(seed, 0x5ca77e4ULL), index));
      const double fs = 1.0 + speed_scatter_ * rng.normal();
      const double fl = 1.0 + load_scatter_ * rng.normal();
      for (double& r : spec.operating.profile_rpm) r *= fs;
      spec.operating.load_torque_n_m *= fl;
      spec.operating.power_w *= fl;
    }
    damper::DamperSpec ds = damper_;
    for (const auto& [n, v] : values) scene::set_contact_parameter(ds, n, v);
    scene::CoupledSceneOptions opt;
    opt.level = level;
    opt.damper = std::move(ds);
    opt.needs_restitution = needs_restitution;
    return scene::SceneModel(spec, opt);
  }

  const gear::SceneSpec& spec_of(const Condition& c) const {
    for (std::size_t i = 0; i < conditions_.size(); ++i) {
      if (conditions_[i].id == c.id) return specs_[i];
    }
    DAMPRIG_CHECK(false, "a condition of this simulator");
    return specs_.front();
  }

  std::vector<double> metrics(Recording rec, const std::string& label) const {
    const auto res = analysis::analyze_recording(profile_, std::move(rec), label);
    const auto all = res.scalar_metrics();
    std::vector<double> out;
    for (const auto& f : features_) {
      const auto it =
          std::find_if(all.begin(), all.end(), [&](const auto& p) { return p.first == f; });
      if (it == all.end()) {
        throw ConfigError(
            fmt::format("calibration feature '{}' is not a metric of the analysis "
                        "profile '{}'",
                        f, profile_.name));
      }
      out.push_back(it->second);
    }
    return out;
  }

  Recording as_recording(const gear::SimulationResult& r, const Condition& c) const {
    Recording rec;
    rec.data = r.acceleration;
    rec.meta.operating_point.rpm = c.rpm;
    const auto& spec = spec_of(c);
    rec.meta.gears.pinion_teeth = spec.pinion.teeth;
    rec.meta.gears.gear_teeth = spec.gear.teeth;
    rec.meta.axes.horizontal = spec.sensor.horizontal_axis;
    rec.meta.axes.vertical = spec.sensor.vertical_axis;
    rec.meta.axes.axial = spec.sensor.axial_axis;
    rec.meta.damper.kind = "particles";
    return rec;
  }

  Evaluation evaluate(const ParameterValues& values, std::uint64_t seed) const override {
    std::vector<double> out;
    for (std::size_t i = 0; i < conditions_.size(); ++i) {
      const auto& c = conditions_[i];
      // Compiled once per candidate and condition: the seed moves the sensor noise and the
      // bead layout, the contact values only the damper's pairs.
      const scene::SceneModel s = scene(c, values, seed + i, level_);
      const auto r = scene::SceneRun(s).run();
      if (!r.status.ok()) return {{}, r.status.with_context("condition " + c.id)};
      auto m = metrics(as_recording(r, c), c.id);
      if (ratio_) {
        // The baseline of the same seed (sensor noise, speed): the equivalent mass is the
        // locked bed of the same beads, which no fitted parameter changes.
        // At level none the gear model carries no bed, and a locked bed passed as a load
        // lags a step: that baseline compiles its own model.
        const auto rb =
            scene::SceneRun(s.level() == damper::DamperLevel::kNone
                                ? scene(c, values, seed + i, damper::DamperLevel::kLockedBed)
                                : s.at_level(damper::DamperLevel::kLockedBed))
                .run();
        if (!rb.status.ok()) return {{}, rb.status.with_context("baseline of condition " + c.id)};
        const auto b = metrics(as_recording(rb, c), c.id);
        for (std::size_t k = 0; k < m.size(); ++k) m[k] /= b[k];
      }
      out.insert(out.end(), m.begin(), m.end());
    }
    return {std::move(out), {}};
  }

  TrialMetrics trial_metrics(Recording rec, const std::string& label) const override {
    const double rpm = rec.meta.operating_point.rpm;
    const auto it = std::find_if(conditions_.begin(), conditions_.end(),
                                 [&](const Condition& c) { return std::abs(c.rpm - rpm) < 0.5; });
    if (it == conditions_.end()) {
      std::string known;
      for (const auto& c : conditions_)
        known += fmt::format("{}{:g}", known.empty() ? "" : ", ", c.rpm);
      throw DataError(fmt::format(
          "{}: recorded at {} rpm, which is no condition of the calibration scene (rpm = [{}])",
          label, rpm, known));
    }
    TrialMetrics t;
    t.label = label;
    t.condition = it->id;
    // A particle-damper trial, or its control group: the same holes with an equivalent
    // (locked) mass, or empty.
    t.baseline = rec.meta.damper.kind != "particles";
    t.trial = rec.meta.trial;
    const auto m = metrics(std::move(rec), label);
    for (std::size_t k = 0; k < m.size(); ++k) t.values.emplace_back(features_[k], m[k]);
    return t;
  }
  bool ratio_to_baseline() const override { return ratio_; }

  const std::vector<Condition>& conditions() const { return conditions_; }
  const damper::DamperSpec& damper() const { return damper_; }

 private:
  ConfigDocument gear_;
  damper::DamperSpec damper_;
  analysis::AnalysisProfile profile_;
  std::vector<Condition> conditions_;
  std::vector<std::string> features_;
  std::vector<std::string> scene_set_;
  double duration_s_ = 1.0;
  std::string body_ = "gear";  ///< gear | pinion | both: where the beads are
  std::string name_;
  bool ratio_ = false;
  double tolerance_ = 0.05;  ///< the selector's tolerance (damper.tolerance of each scene)
  double speed_scatter_ = 0.0;  ///< relative sd of the shaft speed per run
  double load_scatter_ = 0.0;   ///< relative sd of the load per run
  std::string fingerprint_;     ///< SHA-256 of the files as read (model_fingerprint)
  std::vector<gear::SceneSpec> specs_;  ///< per condition, parallel to conditions_
  damper::DamperLevel level_ = damper::DamperLevel::kLockedBed;
  std::string level_note_;
};

fs::path relative_to(const fs::path& base_file, const std::string& p) {
  const fs::path q(p);
  return q.is_absolute() ? q : base_file.parent_path() / q;
}

}  // namespace

SimulatorChoice make_rig_simulator(const ConfigDocument& scene, const SceneSimulatorOptions& o) {
  auto root = ConfigReader::root(scene, "");
  auto c = root.table("calibration");
  const std::string name = c.string_or("name", o.scene_path.stem().string());
  const auto gear_path = relative_to(o.scene_path, c.string("gear_scene"));
  const auto damper_path = relative_to(o.scene_path, c.string("damper"));
  const std::string body = c.choice_or("body", {"gear", "pinion", "both"}, "gear");
  const double duration = c.number_or("duration_s", 1.0, Range::open_closed(0.0, 100.0));
  auto scene_set = c.strings_or("scene_set", {});
  std::vector<std::string> damper_set;
  for (const auto& s : o.set) {
    if (s.starts_with("dem:")) {
      damper_set.push_back(s.substr(4));
    } else {
      scene_set.push_back(s);
    }
  }
  const std::string profile_name = c.string_or("profile", "builtin:chung2023");
  const auto profile_set = c.strings_or("profile_set", {});
  const auto features = c.strings_or("features", {"radial_rms", "rms.z", "gmf.h1.band_rms.radial"});
  auto rpms = c.numbers("rpm", Range::positive());
  if (!o.rpm_override.empty()) rpms = o.rpm_override;
  const double tolerance = c.number_or("selector_tolerance", 0.05, Range::open_closed(0.0, 1.0));
  const bool ratio = c.boolean_or("ratio_to_baseline", false);
  // The bench's speed regulation and brake scatter from trial to trial (relative standard
  // deviations); 0 runs every evaluation at the nominal operating point. The caps keep a
  // Gaussian factor positive (5 standard deviations): a negative load would drive the gear.
  const double speed_scatter = c.number_or("speed_scatter", 0.0, Range::closed(0.0, 0.05));
  const double load_scatter = c.number_or("load_scatter", 0.0, Range::closed(0.0, 0.2));
  // The level that runs a two-level fit's design (with its own overrides), when the scene
  // knows one that moves with its DEM levels.
  const std::string cheap_level = c.string_or("cheap_level", "");
  if (!cheap_level.empty()) (void)damper::parse_damper_level(cheap_level, scene.source + ": calibration.cheap_level");
  const auto cheap_set = c.strings_or("cheap_set", {});
  if (cheap_level.empty() && !cheap_set.empty())
    c.fail("cheap_set", "overrides the cheap level, but calibration.cheap_level is not given");
  // Values written by an earlier calibration (write_calibrated_scene) or set by hand.
  ParameterValues fixed;
  if (auto p = c.optional_table("parameters")) {
    for (const auto& n : known_parameter_names()) {
      if (p->has(n)) fixed.emplace_back(n, p->number(n, Range::closed(0.0, 10.0)));
    }
    p->finish();
  }
  c.finish();
  root.finish();
  if (rpms.empty()) c.fail("rpm", "must list at least one speed");

  ConfigDocument gear = load_config_file(gear_path);
  (void)gear::load_scene(gear);  // validate now, not in the first run
  ConfigDocument profile_doc = profile_name == "builtin:chung2023"
                                   ? parse_config(analysis::builtin_chung2023_text(), profile_name)
                                   : load_config_file(relative_to(o.scene_path, profile_name));
  for (const auto& s : profile_set) apply_override(profile_doc, s);
  auto profile = analysis::load_profile(profile_doc);
  ConfigDocument damper_doc = load_config_file(damper_path);
  for (const auto& s : damper_set) apply_override(damper_doc, s);
  auto damper_scene = damper::read_damper_scene(damper_doc);
  // Every input of a run as read, overrides applied: an edit of any file, or other --set
  // values, is another model.
  std::ostringstream inputs;
  inputs << scene.root << "\n--\n" << gear.root << "\n--\n" << damper_doc.root << "\n--\n"
         << profile_doc.root << "\n--\n" << fmt::format("{}", fmt::join(o.set, "\n"))
         << "\n--\n" << fmt::format("{}", fmt::join(rpms, ","));
  const std::string fingerprint = sha256_hex(inputs.str());

  std::vector<Condition> conds;
  for (double r : rpms) conds.push_back({fmt::format("rpm{:g}", r), r});
  for (const auto& [n, v] : fixed) scene::set_contact_parameter(damper_scene.damper, n, v);
  auto sim = std::make_unique<RigSimulator>(std::move(gear), damper_scene.damper,
                                            std::move(profile), conds, features, scene_set,
                                            duration, body, name, ratio, tolerance,
                                            speed_scatter, load_scatter);
  sim->set_model_fingerprint(fingerprint);
  SimulatorChoice out;
  damper::DamperLevel level = damper::DamperLevel::kNone;
  bool needs_e = false;
  for (const auto& n : o.fitted) needs_e = needs_e || n.starts_with("restitution");
  std::optional<damper::DamperLevel> forced;
  if (o.level) forced = damper::parse_damper_level(*o.level, "--level");
  // Each speed's coupled scene runs the selector (a locked-bed probe for its slip and lift
  // numbers); the highest level any speed needs is used for all.
  for (const auto& cond : sim->conditions()) {
    // At the nominal operating point, as `damprig simulate` probes it.
    const scene::SceneModel s = sim->scene(cond, {}, 1, forced, needs_e, /*scatter=*/false);
    level = std::max(level, s.level());
    for (const auto& r : s.level_reasons()) out.reasons.push_back(cond.id + ": " + r);
  }
  // Restitution acts only through impacts, which the levels below 2D DEM do not model (the
  // pendulum is a Coulomb slider, the slug's impacts are plastic): a fit there would report
  // the prior as the answer.
  if (level < damper::DamperLevel::kDem2d && !o.allow_unseen) {
    for (const auto& n : o.fitted) {
      if (!n.starts_with("restitution")) continue;
      // The probes above ran with needs_e, so the selector's restitution rule is among
      // their reasons (an override keeps them): quote the first.
      std::string why;
      for (const auto& r : out.reasons) {
        if (r.find("restitution") != std::string::npos) {
          why = " (" + r + ")";
          break;
        }
      }
      throw ConfigError(fmt::format(
          "level {} cannot see {}: it models no bead impacts, and the fidelity selector asks "
          "for a DEM level for restitution{}. Fit it at dem2d or dem3d, or with two levels "
          "(--low-level {} --level dem2d)",
          damper::damper_level_name(level), n, why, damper::damper_level_name(level)));
    }
  }
  sim->set_level(level);
  if (!o.set.empty()) sim->set_level_note(fmt::format("{}", fmt::join(o.set, ", ")));
  out.level = sim->level();
  out.simulator = std::move(sim);
  out.cheap_level = cheap_level;
  out.cheap_set = cheap_set;
  return out;
}

void write_calibrated_gear_scene(const ConfigDocument& scene, const CalibrationResult& result,
                                 const std::filesystem::path& out, const std::string& provenance) {
  const fs::path scene_path(scene.source);
  const toml::table& c = *scene.root["calibration"].as_table();
  const auto text = [&](const char* key, const std::string& fallback) {
    const auto* v = c.get(key);
    return v != nullptr && v->is_string() ? v->as_string()->get() : fallback;
  };
  const fs::path gear_path = relative_to(scene_path, text("gear_scene", ""));
  const fs::path damper_path = relative_to(scene_path, text("damper", ""));
  ConfigDocument gear = load_config_file(gear_path);
  if (const auto* set = c.get("scene_set"); set != nullptr && set->is_array()) {
    for (const auto& v : *set->as_array()) {
      if (v.is_string()) apply_override(gear, v.as_string()->get());
    }
  }
  if (!gear.root.contains("damper")) gear.root.insert("damper", toml::table{});
  toml::table& d = *gear.root["damper"].as_table();
  d.insert_or_assign("kind", "particles");
  const fs::path out_dir = fs::absolute(out).parent_path();
  d.insert_or_assign("dem", fs::relative(fs::absolute(damper_path), out_dir).generic_string());
  d.insert_or_assign("body", text("body", "gear"));
  std::ostringstream head;
  head << "# Calibrated scene written by `damprig calibrate`: run it with `damprig simulate`.\n# "
       << provenance << "\n# Gear scene " << gear_path.filename().string() << ", particles of "
       << damper_path.filename().string() << ".\n";
  // Values the calibration scene fixed by hand (or an earlier calibration) stay fixed.
  if (const auto* fixed = c.get("parameters"); fixed != nullptr && fixed->is_table()) {
    for (const auto& [k, v] : *fixed->as_table()) {
      if (v.is_number()) d.insert_or_assign(std::string(k.str()), v.value<double>().value_or(0.0));
    }
  }
  for (const auto& p : result.parameters) {
    head << fmt::format("# {} = {:.4g} [{:.4g}, {:.4g}]: {}\n", p.name, p.estimate, p.ci_low,
                        p.ci_high, p.verdict);
    if (p.identifiable) {
      d.insert_or_assign(p.name, p.estimate);
    } else {
      head << "# " << p.name << " is not identified: the damper file's value is kept.\n";
    }
  }
  std::ofstream f(out);
  f << head.str() << "\n" << toml::toml_formatter(gear.root) << "\n";
  if (!f) throw IoError(fmt::format("{}: cannot write the calibrated scene", out.string()));
}

void set_rig_parameter(toml::table& root, const std::string& name, double value) {
  auto* c = root["calibration"].as_table();
  if (!c) return;
  if (!c->contains("parameters")) c->insert("parameters", toml::table{});
  (*c)["parameters"].as_table()->insert_or_assign(name, value);
}

}  // namespace damprig::calibration::detail
