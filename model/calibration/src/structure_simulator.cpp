#include "damprig/calibration/structure_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "damprig/analysis/procedure.hpp"
#include "damprig/analysis/profile.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/gear/frf.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/gear/simulation.hpp"

namespace damprig::calibration {
namespace {

namespace fs = std::filesystem;

// Where a scene key path ("gearbox.mass_kg", "errors.te_amplitudes_um[1]") lives: the
// table or array holding it and the key or index there.
struct Slot {
  toml::table* table = nullptr;
  toml::array* array = nullptr;
  std::string key;
  std::size_t index = 0;

  toml::node* node() const {
    if (table != nullptr) return table->get(key);
    return index < array->size() ? array->get(index) : nullptr;
  }
  void set(double x) const {
    if (table != nullptr) {
      table->insert_or_assign(key, x);
    } else {
      array->replace(array->cbegin() + static_cast<std::ptrdiff_t>(index), x);
    }
  }
};

std::optional<Slot> find_slot(toml::table& root, const std::string& path) {
  toml::table* cur = &root;
  std::string_view rest = path;
  while (true) {
    const auto dot = rest.find('.');
    std::string seg(rest.substr(0, dot));
    std::optional<std::size_t> index;
    if (const auto lb = seg.find('['); lb != std::string::npos) {
      const auto rb = seg.find(']', lb);
      if (rb == std::string::npos || rb != seg.size() - 1) return std::nullopt;
      try {
        index = std::stoul(seg.substr(lb + 1, rb - lb - 1));
      } catch (const std::exception&) {
        return std::nullopt;
      }
      seg = seg.substr(0, lb);
    }
    const bool last = dot == std::string_view::npos;
    if (last) {
      Slot s;
      if (index) {
        s.array = cur->get_as<toml::array>(seg);
        if (s.array == nullptr) return std::nullopt;
        s.index = *index;
      } else {
        s.table = cur;
        s.key = seg;
      }
      return s;
    }
    if (index) {
      auto* arr = cur->get_as<toml::array>(seg);
      if (arr == nullptr || *index >= arr->size() || !arr->get(*index)->is_table())
        return std::nullopt;
      cur = arr->get(*index)->as_table();
    } else {
      cur = cur->get_as<toml::table>(seg);
      if (cur == nullptr) return std::nullopt;
    }
    rest = rest.substr(dot + 1);
  }
}

double number_of(const toml::node* n) {
  if (n == nullptr) return std::nan("");
  if (const auto d = n->value<double>()) return *d;
  return std::nan("");
}

}  // namespace

struct StructureSimulator::Impl {
  ConfigDocument scene;
  StructureSimulatorOptions options;
  analysis::AnalysisProfile profile;
  // Per fitted unknown: its keys and their scene values (for mode "scale").
  std::vector<std::vector<std::pair<std::string, double>>> base;
  std::vector<std::string> condition_ids;
  std::string name;
};

std::vector<double> distinct_speeds(const std::vector<double>& rpms) {
  std::set<long long> tenths;
  for (double r : rpms) tenths.insert(std::llround(r * 10.0));
  std::vector<double> out;
  for (long long t : tenths) out.push_back(static_cast<double>(t) / 10.0);
  return out;
}

StructureSimulator::StructureSimulator(ConfigDocument scene, StructureSimulatorOptions o)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  const gear::SceneSpec spec = gear::load_scene(scene);  // validates the scene, and its unknowns
  m.name = spec.name;
  unknowns_ = spec.unknowns;
  if (spec.damper.kind == "particles") {
    // The baseline of a particle scene is its beads locked in place: the equivalent mass.
    apply_override(scene, "damper.kind=\"equivalent_mass\"");
    (void)gear::load_scene(scene);
  }
  if (o.rpms.empty() && o.frf_frequency_hz.empty()) {
    throw ConfigError("identify: no speed to identify at and no FRF");
  }
  if (o.fitted.empty()) throw ConfigError("identify: --fit names no unknown");
  if (o.features.empty()) {
    o.features = {"radial_rms", "gmf.h1.band_rms.radial", "gmf.h2.band_rms.radial",
                  "gmf.h3.band_rms.radial"};
  }
  std::string known;
  for (const auto& u : unknowns_) known += (known.empty() ? "" : ", ") + u.name;
  for (const auto& f : o.fitted) {
    const auto it = std::find_if(unknowns_.begin(), unknowns_.end(),
                                 [&](const gear::UnknownSpec& u) { return u.name == f; });
    if (it == unknowns_.end()) {
      throw ConfigError(fmt::format(
          "{}: --fit {}: not an unknown of the scene ([[identify.unknowns]]: {})", scene.source, f,
          known.empty() ? "none" : known));
    }
    if (std::count(o.fitted.begin(), o.fitted.end(), f) > 1)
      throw ConfigError(fmt::format("identify: --fit names {} twice", f));
    params_.push_back({it->name, it->lo, it->hi});
    std::vector<std::pair<std::string, double>> keys;
    for (const auto& k : it->keys) {
      const auto slot = find_slot(scene.root, k);
      const double v = slot ? number_of(slot->node()) : std::nan("");
      if (!std::isfinite(v)) {
        throw ConfigError(fmt::format(
            "{}: identify.unknowns '{}': key {} is not a number of the scene (the key must be "
            "written in the scene, an array element as key[i])",
            scene.source, it->name, k));
      }
      keys.emplace_back(k, v);
    }
    m.base.push_back(std::move(keys));
  }
  ConfigDocument profile_doc = o.profile == "builtin:chung2023"
                                   ? parse_config(analysis::builtin_chung2023_text(), o.profile)
                                   : load_config_file(o.profile);
  for (const auto& s : o.profile_set) apply_override(profile_doc, s);
  m.profile = analysis::load_profile(profile_doc);
  for (double r : o.rpms) m.condition_ids.push_back(fmt::format("rpm{:g}", r));
  m.scene = std::move(scene);
  m.options = std::move(o);
  // Every fitted value at both ends of its prior must give a valid scene: a prior that
  // reaches outside a key's range is refused now, not in the middle of a search.
  for (std::size_t p = 0; p < params_.size(); ++p) {
    for (double x : {params_[p].lo, params_[p].hi}) {
      ParameterValues v{{params_[p].name, x}};
      try {
        (void)gear::compile(gear::load_scene(scene_with(v)));
      } catch (const ConfigError& e) {
        throw ConfigError(fmt::format("identify.unknowns '{}' = {:g} (an end of its prior): {}",
                                      params_[p].name, x, e.what()));
      }
    }
  }
}

StructureSimulator::~StructureSimulator() = default;

ConfigDocument StructureSimulator::scene_with(const ParameterValues& values) const {
  const Impl& m = *impl_;
  ConfigDocument doc = m.scene;
  for (const auto& [name, x] : values) {
    const auto it = std::find_if(params_.begin(), params_.end(),
                                 [&](const ParameterSpec& p) { return p.name == name; });
    if (it == params_.end()) throw ConfigError(fmt::format("identify: unknown parameter {}", name));
    const auto p = static_cast<std::size_t>(it - params_.begin());
    const auto u = std::find_if(unknowns_.begin(), unknowns_.end(),
                                [&](const gear::UnknownSpec& s) { return s.name == name; });
    for (const auto& [key, v0] : m.base[p]) {
      const auto slot = find_slot(doc.root, key);
      slot->set(u->mode == "scale" ? v0 * x : x);
    }
  }
  return doc;
}

std::string frf_feature_name(bool vertical, double f) {
  return fmt::format("accelerance.{}.{:.6g}hz", vertical ? "y" : "x", f);
}

std::vector<FeatureKey> StructureSimulator::features() const {
  std::vector<FeatureKey> keys;
  for (const auto& c : impl_->condition_ids) {
    for (const auto& f : impl_->options.features) keys.push_back({c, f});
  }
  for (double f : impl_->options.frf_frequency_hz)
    keys.push_back({"frf", frf_feature_name(impl_->options.frf_vertical, f)});
  return keys;
}

std::string StructureSimulator::description() const {
  return fmt::format("scene '{}': gear model with its baseline damper, {} speeds, {} unknowns",
                     impl_->name, impl_->options.rpms.size(), params_.size());
}

namespace {

std::vector<double> pick(const analysis::RecordingResult& res,
                         const std::vector<std::string>& features, const std::string& profile) {
  const auto all = res.scalar_metrics();
  std::vector<double> out;
  for (const auto& f : features) {
    const auto it =
        std::find_if(all.begin(), all.end(), [&](const auto& p) { return p.first == f; });
    if (it == all.end()) {
      throw ConfigError(fmt::format(
          "identify feature '{}' is not a metric of the analysis profile '{}'", f, profile));
    }
    out.push_back(it->second);
  }
  return out;
}

}  // namespace

Evaluation StructureSimulator::evaluate(const ParameterValues& values, std::uint64_t seed) const {
  const Impl& m = *impl_;
  std::vector<double> out;
  const ConfigDocument candidate = scene_with(values);
  for (std::size_t i = 0; i < m.options.rpms.size(); ++i) {
    ConfigDocument doc = candidate;
    gear::SceneOverrides ov;
    ov.rpm = m.options.rpms[i];
    ov.duration_s = m.options.duration_s;
    ov.seed = (seed + i) & 0x7fffffffffffffffull;
    gear::apply_scene_overrides(doc, ov);
    const gear::Model model = gear::compile(gear::load_scene(doc));
    auto r = gear::simulate(model);
    if (!r.status.ok()) return {{}, r.status.with_context("condition " + m.condition_ids[i])};
    Recording rec;
    rec.data = std::move(r.acceleration);
    rec.meta.operating_point.rpm = m.options.rpms[i];
    rec.meta.gears.pinion_teeth = model.spec.pinion.teeth;
    rec.meta.gears.gear_teeth = model.spec.gear.teeth;
    rec.meta.axes.horizontal = model.spec.sensor.horizontal_axis;
    rec.meta.axes.vertical = model.spec.sensor.vertical_axis;
    rec.meta.axes.axial = model.spec.sensor.axial_axis;
    rec.meta.damper.kind = model.spec.damper.kind;
    const auto res = analysis::analyze_recording(m.profile, std::move(rec), m.condition_ids[i]);
    const auto v = pick(res, m.options.features, m.profile.name);
    out.insert(out.end(), v.begin(), v.end());
  }
  if (!m.options.frf_frequency_hz.empty()) {
    // A hammer test is made on the stopped rig: no load, the teeth resting in contact.
    gear::SceneSpec spec = gear::load_scene(candidate);
    spec.operating.power_w = 0.0;
    spec.operating.load_torque_n_m = 0.0;
    const auto h = gear::sensor_frf(gear::compile(spec), m.options.frf_vertical ? 1 : 0,
                                    m.options.frf_frequency_hz);
    for (const auto& x : h) out.push_back(std::abs(x));
  }
  return {std::move(out), {}};
}

TrialMetrics StructureSimulator::trial_metrics(Recording rec, const std::string& label) const {
  const Impl& m = *impl_;
  if (rec.meta.damper.kind == "particles") {
    throw DataError(fmt::format(
        "{}: a particle-damper recording (damper.kind = particles): identify fits the structure "
        "from baseline runs only (equivalent mass or empty holes); pass the damper runs to "
        "`damprig calibrate` once the structure is identified",
        label));
  }
  const double rpm = rec.meta.operating_point.rpm;
  std::size_t k = m.options.rpms.size();
  for (std::size_t i = 0; i < m.options.rpms.size(); ++i) {
    if (std::abs(m.options.rpms[i] - rpm) < 0.5) k = i;
  }
  if (k == m.options.rpms.size()) {
    throw DataError(fmt::format("{}: recorded at {:g} rpm, which is no speed of this "
                                "identification",
                                label, rpm));
  }
  TrialMetrics t;
  t.label = label;
  t.condition = m.condition_ids[k];
  t.baseline = false;  // the trials fitted here; "baseline" pairs damper runs in calibrate
  t.trial = rec.meta.trial;
  const auto res = analysis::analyze_recording(m.profile, std::move(rec), label);
  const auto v = pick(res, m.options.features, m.profile.name);
  for (std::size_t j = 0; j < v.size(); ++j) t.values.emplace_back(m.options.features[j], v[j]);
  return t;
}

void write_identified_scene(const StructureSimulator& sim, const CalibrationResult& result,
                            const fs::path& out, const std::string& provenance) {
  ParameterValues values;
  std::ostringstream head;
  head << "# Identified scene written by `damprig identify`.\n# " << provenance << "\n";
  for (const auto& p : result.parameters) {
    head << fmt::format("# {} = {:.5g}, 90 % interval [{:.5g}, {:.5g}]: {}\n", p.name, p.estimate,
                        p.ci_low, p.ci_high, p.verdict);
    if (p.identifiable) {
      values.emplace_back(p.name, p.estimate);
    } else {
      head << "# " << p.name << " is not identified: the scene's value is kept.\n";
    }
  }
  const ConfigDocument doc = sim.scene_with(values);
  std::ofstream f(out);
  f << head.str() << "\n" << toml::toml_formatter(doc.root) << "\n";
  if (!f) throw IoError(fmt::format("{}: cannot write the identified scene", out.string()));
}

}  // namespace damprig::calibration
