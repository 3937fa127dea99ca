#include "damprig/validation/validation.hpp"

#include <algorithm>
#include <cctype>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/analysis/procedure.hpp"
#include "damprig/analysis/profile.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"
#include "damprig/common/recording.hpp"
#include "damprig/gear/scene_spec.hpp"
#include "damprig/scene/coupled_scene.hpp"

namespace damprig::validation {
namespace {

using nlohmann::json;

Quantity parse_quantity(ConfigReader& r) {
  const std::string q =
      r.choice_or("quantity", {"metric", "reduction", "ratio", "argmin"}, "metric");
  if (q == "reduction") return Quantity::kReduction;
  if (q == "ratio") return Quantity::kRatio;
  if (q == "argmin") return Quantity::kArgmin;
  return Quantity::kMetric;
}

Condition read_condition(ConfigReader r) {
  Condition c;
  c.rpm = r.number("rpm", Range::positive());
  c.scene_set = r.strings_or("set", {});
  c.damper_set = r.strings_or("damper_set", {});
  for (const auto& a : c.scene_set) {
    if (a.find('=') == std::string::npos) r.fail("set", fmt::format("'{}' is no key=value", a));
  }
  for (const auto& a : c.damper_set) {
    if (a.find('=') == std::string::npos) {
      r.fail("damper_set", fmt::format("'{}' is no key=value", a));
    }
  }
  r.finish();
  return c;
}

std::filesystem::path resolve(const std::string& source, const std::string& p) {
  const std::filesystem::path path(p);
  return path.is_absolute() ? path : std::filesystem::path(source).parent_path() / path;
}

json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json condition_json(const Condition& c) {
  return {{"rpm", c.rpm},
          {"set", c.scene_set},
          {"damper_set", c.damper_set},
          {"needs_restitution", c.needs_restitution}};
}

// The condition at one value of the row's sweep.
Condition swept(const Condition& base, const Sweep& sw, double value) {
  Condition c = base;
  const std::string a = fmt::format("{}={}", sw.key, value);  // shortest form that round-trips
  (sw.in_scene ? c.scene_set : c.damper_set).push_back(a);
  return c;
}

// One condition: the scene with its overrides, run from rest for the settle plus the record,
// analysed with the paper's procedure. ConfigError propagates (a file or override that does not
// load is the user's to fix); a run that stops is a result.
// HDF5 writes from the condition workers one at a time (the library is not thread-safe).
std::mutex g_run_write_mutex;

ConditionResult run_condition(const ValidationSpec& spec, const ConfigDocument& scene_doc,
                              const analysis::AnalysisProfile& profile, const Condition& cond,
                              const std::filesystem::path& run_file) {
  const auto t0 = std::chrono::steady_clock::now();
  ConditionResult res;
  res.condition = cond;
  ConfigDocument doc = scene_doc;
  gear::SceneOverrides ov;
  ov.set = cond.scene_set;
  ov.rpm = cond.rpm;
  ov.duration_s = spec.duration_s;
  ov.seed = spec.seed;
  gear::apply_scene_overrides(doc, ov);
  const gear::SceneSpec s = gear::load_scene(doc);
  res.damper_kind = s.damper.kind;
  scene::CoupledSceneOptions copt;
  copt.needs_restitution = cond.needs_restitution;
  if (!cond.damper_set.empty()) {
    if (s.damper.kind != "particles") {
      throw ConfigError(fmt::format(
          "{}: a condition with damper_set needs damper.kind = \"particles\" (it is \"{}\")",
          spec.source, s.damper.kind));
    }
    copt.damper = scene::scene_damper_spec(s, cond.damper_set);
  }
  // The files loaded; what can still fail is building this experiment (a bed the initial
  // lattice cannot hold, the selector's probe stopping). That is a finding about the model
  // for this row, reported in it, not a reason to drop the other rows.
  std::optional<scene::SceneModel> model;
  try {
    model.emplace(s, copt);
  } catch (const SimulationError& e) {
    res.status = Status::anomaly("probe", 0.0, e.what());
    return res;
  } catch (const ConfigError& e) {
    res.status = Status::anomaly("not_buildable", 0.0, e.what());
    return res;
  }
  if (model->has_particles()) {
    res.level = damper::damper_level_name(model->level());
    res.level_reasons = model->level_reasons();
    res.slip_number = model->slip_number();
    res.lift_number = model->lift_number();
    res.bead_mass_kg = model->damper().total_bead_mass();
  } else {
    res.bead_mass_kg =
        model->model().added_pinion.mass_kg + model->model().added_gear.mass_kg;
  }
  scene::SceneRun run(*model);
  gear::SimulationResult r = run.run();
  res.damper_dissipated_j = run.damper_energy().dissipated();
  res.structure_dissipated_j = r.energy.dissipated;
  if (!r.status.ok()) {
    res.status = r.status;
    return res;
  }
  Recording rec;
  rec.meta = scene::scene_recording_meta(*model, doc);
  rec.data = std::move(r.acceleration);
  if (!run_file.empty()) {
    // Named as its own condition, so a report shows it beside the measured one, not among
    // its trials.
    rec.meta.condition_id = run_file.stem().string();
    rec.meta.trial = 1;
    rec.meta.extra["validation.condition"] = cond.key();
    const std::lock_guard<std::mutex> lock(g_run_write_mutex);
    acquisition::write_recording(run_file, rec);
    res.run_file = run_file;
  }
  const auto ar = analysis::analyze_recording(profile, std::move(rec), cond.key());
  res.metrics = ar.scalar_metrics();
  res.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace

std::string model_run_file_name(const std::string& name) {
  std::string out = name.empty() ? std::string("condition") : name;
  for (char& ch : out) {
    const bool ok = std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '-' ||
                    ch == '_';
    if (!ok) ch = '_';
  }
  return out + "_model.h5";
}

std::string Condition::key() const {
  std::string k = fmt::format("rpm={:.17g}", rpm);
  for (const auto& a : scene_set) k += " | " + a;
  for (const auto& a : damper_set) k += " | dem:" + a;
  if (needs_restitution) k += " | needs restitution";
  return k;
}

std::string quantity_name(Quantity q) {
  switch (q) {
    case Quantity::kReduction:
      return "reduction";
    case Quantity::kRatio:
      return "ratio";
    case Quantity::kArgmin:
      return "argmin";
    case Quantity::kMetric:
      break;
  }
  return "metric";
}

double ConditionResult::metric(const std::string& name) const {
  for (const auto& [n, v] : metrics) {
    if (n == name) return v;
  }
  return kNaN;
}

ValidationSpec load_validation_file(const std::filesystem::path& path) {
  const ConfigDocument doc = load_config_file(path);
  ValidationSpec spec;
  spec.source = doc.source;
  ConfigReader root = ConfigReader::root(doc);
  {
    ConfigReader v = root.table("validation");
    spec.name = v.string("name");
    spec.description = v.string_or("description", "");
    spec.scene = resolve(doc.source, v.string("scene"));
    if (v.has("profile")) spec.profile = resolve(doc.source, v.string("profile"));
    spec.profile_set = v.strings_or("profile_set", {});
    spec.duration_s = v.number("duration_s", Range::positive());
    spec.seed = static_cast<std::uint64_t>(v.integer_or("seed", 1, Range::non_negative()));
    v.finish();
  }
  std::set<std::string> ids;
  for (ConfigReader r : root.tables("rows")) {
    Row row;
    row.id = r.string("id");
    if (!ids.insert(row.id).second) r.fail("id", fmt::format("'{}' is used twice", row.id));
    row.quantity = parse_quantity(r);
    row.metric = r.string_or("metric", "radial_rms");
    row.exponent = r.number_or("exponent", 1.0, Range::positive());
    row.unit = r.string("unit");
    row.paper = r.number("paper");
    row.source = r.string("source");
    row.damper = r.boolean_or("damper", false);
    row.model_gaps = r.strings_or("model_gaps", {});
    row.condition = read_condition(r.table("condition"));
    if (auto c = r.optional_table("control")) row.control = read_condition(*c);
    if (auto sw = r.optional_table("sweep")) {
      Sweep x;
      x.key = sw->string("key");
      x.in_scene = sw->choice_or("in", {"damper", "scene"}, "damper") == "scene";
      x.values = sw->numbers("values");
      if (x.values.size() < 2) sw->fail("values", "a sweep needs at least two values");
      row.condition.needs_restitution = sw->boolean_or("needs_restitution", false);
      sw->finish();
      row.sweep = std::move(x);
    }
    if ((row.quantity == Quantity::kArgmin) != row.sweep.has_value()) {
      r.fail("sweep", row.sweep ? "only quantity = \"argmin\" takes a [rows.sweep]"
                                : "quantity = \"argmin\" needs a [rows.sweep] (key, values)");
    }
    if (row.quantity == Quantity::kArgmin && row.control) {
      r.fail("control", "quantity = \"argmin\" has no control run");
    }
    if ((row.quantity == Quantity::kReduction || row.quantity == Quantity::kRatio) &&
        !row.control) {
      r.fail("control", fmt::format("quantity = \"{}\" compares against a [rows.control] run",
                                    quantity_name(row.quantity)));
    }
    if (row.quantity == Quantity::kMetric && row.control) {
      r.fail("control", "quantity = \"metric\" has no control run; use \"reduction\" or \"ratio\"");
    }
    if (row.quantity != Quantity::kRatio && r.has("exponent")) {
      r.fail("exponent", "only quantity = \"ratio\" takes an exponent");
    }
    r.finish();
    spec.rows.push_back(std::move(row));
  }
  if (spec.rows.empty()) root.fail("rows", "a validation file needs at least one [[rows]]");
  root.finish();
  return spec;
}

ValidationResult run_validation(const ValidationSpec& spec, const RunOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& id : options.identified_from) {
    const auto it = std::find_if(spec.rows.begin(), spec.rows.end(),
                                 [&](const Row& r) { return r.id == id; });
    if (it == spec.rows.end()) {
      throw ConfigError(fmt::format("{}: identified row '{}' is not a row of the file",
                                    spec.source, id));
    }
    if (it->damper) {
      throw ConfigError(fmt::format(
          "{}: row '{}' measures the beads' effect; structure is identified from baseline rows "
          "only",
          spec.source, id));
    }
  }
  std::vector<const Row*> rows;
  for (const auto& r : spec.rows) {
    if (options.only.empty() ||
        std::find(options.only.begin(), options.only.end(), r.id) != options.only.end()) {
      rows.push_back(&r);
    }
  }
  for (const auto& id : options.only) {
    if (std::none_of(spec.rows.begin(), spec.rows.end(), [&](const Row& r) { return r.id == id; })) {
      throw ConfigError(fmt::format("{}: no row '{}'", spec.source, id));
    }
  }

  // Distinct conditions, in the order rows first name them.
  std::vector<Condition> conds;
  std::map<std::string, std::size_t> index;
  const auto add = [&](const Condition& c) {
    const auto [it, fresh] = index.emplace(c.key(), conds.size());
    if (fresh) conds.push_back(c);
    return it->second;
  };
  ValidationResult out;
  for (const Row* r : rows) {
    RowResult rr;
    rr.id = r->id;
    rr.row = static_cast<std::size_t>(r - spec.rows.data());
    if (r->sweep) {
      for (double v : r->sweep->values) rr.sweep.push_back(add(swept(r->condition, *r->sweep, v)));
      rr.condition = rr.sweep.front();
    } else {
      rr.condition = add(r->condition);
    }
    if (r->control) rr.control = add(*r->control);
    out.rows.push_back(rr);
  }

  ConfigDocument pd = spec.profile.empty() ? parse_config(analysis::builtin_chung2023_text(),
                                                          "chung2023 (built in)")
                                           : load_config_file(spec.profile);
  for (const auto& a : spec.profile_set) apply_override(pd, a);
  const analysis::AnalysisProfile profile = analysis::load_profile(pd);
  const ConfigDocument scene_doc = load_config_file(spec.scene);

  // The metrics each run must produce, checked as soon as it is analysed: a misspelt metric
  // stops the validation after its first run, not after all of them.
  std::vector<std::vector<const Row*>> readers(conds.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const RowResult& rr = out.rows[k];
    readers[rr.condition].push_back(rows[k]);
    if (rr.control) readers[*rr.control].push_back(rows[k]);
    for (std::size_t i : rr.sweep) readers[i].push_back(rows[k]);
  }
  const auto check_metrics = [&](const ConditionResult& c, std::size_t i) {
    if (!c.status.ok()) return;
    for (const Row* r : readers[i]) {
      if (std::none_of(c.metrics.begin(), c.metrics.end(),
                       [&](const auto& p) { return p.first == r->metric; })) {
        throw ConfigError(fmt::format("{}: row '{}': metric '{}' is not a metric of the analysis "
                                      "profile '{}' (e.g. radial_rms, gmf.h1.band_rms.radial)",
                                      spec.source, r->id, r->metric, profile.name));
      }
    }
  };

  // Where each condition's simulated recording goes, if anywhere: its label (a campaign's
  // condition id), else the first row that uses it.
  std::vector<std::filesystem::path> run_files(conds.size());
  if (!options.runs_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options.runs_dir, ec);
    if (ec) {
      throw IoError(fmt::format("{}: cannot create the folder for the model runs: {}",
                                options.runs_dir.string(), ec.message()));
    }
    for (std::size_t i = 0; i < conds.size(); ++i) {
      std::string name = conds[i].label;
      if (name.empty() && !readers[i].empty()) name = readers[i].front()->id;
      run_files[i] = options.runs_dir / model_run_file_name(name);
    }
  }

  out.conditions.resize(conds.size());
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  std::size_t done = 0;
  std::exception_ptr first_error;
  std::size_t first_error_index = conds.size();
  const auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= conds.size()) return;
      try {
        ConditionResult res = run_condition(spec, scene_doc, profile, conds[i], run_files[i]);
        check_metrics(res, i);
        const std::lock_guard<std::mutex> lock(mu);
        out.conditions[i] = std::move(res);
        ++done;
        if (options.progress) options.progress(out.conditions[i], done, conds.size());
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mu);
        if (i < first_error_index) {
          first_error_index = i;
          first_error = std::current_exception();
        }
        next = conds.size();  // start nothing more: the file needs fixing
      }
    }
  };
  const unsigned n_threads =
      std::max(1u, std::min<unsigned>(options.threads, static_cast<unsigned>(conds.size())));
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < n_threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (first_error) std::rethrow_exception(first_error);

  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Row& r = *rows[k];
    RowResult& rr = out.rows[k];
    rr.kind = std::find(options.identified_from.begin(), options.identified_from.end(), r.id) !=
                      options.identified_from.end()
                  ? "identified"
                  : "predicted";
    const ConditionResult& c = out.conditions[rr.condition];
    const ConditionResult* ctl = rr.control ? &out.conditions[*rr.control] : nullptr;
    rr.model = kNaN;
    std::vector<const ConditionResult*> used{&c, ctl};
    for (std::size_t i : rr.sweep) used.push_back(&out.conditions[i]);
    for (const ConditionResult* x : used) {
      if (x == nullptr) continue;
      if (!x->status.ok()) {
        rr.note = fmt::format(
            "{} ({}): {}",
            x->status.cause() == "not_buildable" ? "cannot be modelled" : "run stopped",
            x->condition.key(), x->status.message());
      }
    }
    if (rr.note.empty()) {
      const double a = c.metric(r.metric);
      switch (r.quantity) {
        case Quantity::kMetric:
          rr.model = a;
          break;
        case Quantity::kReduction:
          rr.model = 100.0 * (1.0 - a / ctl->metric(r.metric));
          break;
        case Quantity::kRatio:
          rr.model = std::pow(a / ctl->metric(r.metric), r.exponent);
          break;
        case Quantity::kArgmin: {
          std::size_t best = 0;
          double lo = out.conditions[rr.sweep[0]].metric(r.metric), hi = lo;
          for (std::size_t i = 1; i < rr.sweep.size(); ++i) {
            const double m = out.conditions[rr.sweep[i]].metric(r.metric);
            if (m < lo) {
              lo = m;
              best = i;
            }
            hi = std::max(hi, m);
          }
          rr.model = r.sweep->values[best];
          rr.sweep_spread = (hi - lo) / lo;
          if (rr.sweep_spread < 0.005) rr.verdict = "flat";
          break;
        }
      }
    }
    rr.ratio = rr.model / r.paper;
    if (r.damper && r.quantity != Quantity::kArgmin && c.status.ok() &&
        c.damper_kind == "particles" && c.structure_dissipated_j > 0) {
      rr.dissipation_ratio = c.damper_dissipated_j / c.structure_dissipated_j;
      rr.mechanism_bound_pct = 100.0 * rr.dissipation_ratio / (1.0 + rr.dissipation_ratio);
      if (r.quantity == Quantity::kReduction && r.paper > rr.mechanism_bound_pct) {
        rr.verdict = "model-form discrepancy";
      }
    }
  }
  out.identified_from = options.identified_from;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::string to_json(const ValidationSpec& spec, const ValidationResult& result, int indent) {
  json rows = json::array();
  for (const auto& rr : result.rows) {
    const Row& r = spec.rows[rr.row];
    const ConditionResult& c = result.conditions[rr.condition];
    json j{{"id", r.id},
           {"quantity", quantity_name(r.quantity)},
           {"metric", r.metric},
           {"unit", r.unit},
           {"paper", r.paper},
           {"model", num(rr.model)},
           {"ratio", num(rr.ratio)},
           {"kind", rr.kind},
           {"damper", r.damper},
           {"source", r.source},
           {"condition", condition_json(r.condition)},
           {"model_gaps", r.model_gaps}};
    if (r.control) j["control"] = condition_json(*r.control);
    if (!rr.note.empty()) j["note"] = rr.note;
    if (!c.level.empty()) {
      j["level"] = c.level;
      j["slip_number"] = num(c.slip_number);
      j["lift_number"] = num(c.lift_number);
    }
    if (std::isfinite(rr.dissipation_ratio)) {
      j["dissipation_ratio"] = rr.dissipation_ratio;
      j["mechanism_bound_pct"] = rr.mechanism_bound_pct;
    }
    if (!rr.verdict.empty()) j["verdict"] = rr.verdict;
    if (r.sweep) {
      json pts = json::array();
      for (std::size_t i = 0; i < rr.sweep.size(); ++i) {
        pts.push_back({{"value", r.sweep->values[i]},
                       {"metric", num(result.conditions[rr.sweep[i]].metric(r.metric))}});
      }
      j["sweep"] = {{"key", r.sweep->key},
                    {"in", r.sweep->in_scene ? "scene" : "damper"},
                    {"points", pts},
                    {"spread", num(rr.sweep_spread)}};
    }
    rows.push_back(std::move(j));
  }
  json conds = json::array();
  for (const auto& c : result.conditions) {
    json m = json::object();
    for (const auto& [n, v] : c.metrics) m[n] = num(v);
    json j{{"key", c.condition.key()},
           {"rpm", c.condition.rpm},
           {"set", c.condition.scene_set},
           {"damper_set", c.condition.damper_set},
           {"damper_kind", c.damper_kind},
           {"bead_mass_kg", c.bead_mass_kg},
           {"ok", c.status.ok()},
           {"wall_time_s", c.wall_time_s},
           {"metrics", m}};
    if (!c.status.ok()) j["status"] = c.status.message();
    if (!c.condition.label.empty()) j["label"] = c.condition.label;
    if (!c.run_file.empty()) j["run_file"] = c.run_file.string();
    if (!c.level.empty()) {
      j["level"] = c.level;
      j["level_reasons"] = c.level_reasons;
      j["slip_number"] = num(c.slip_number);
      j["lift_number"] = num(c.lift_number);
      j["damper_dissipated_j"] = c.damper_dissipated_j;
    }
    j["structure_dissipated_j"] = c.structure_dissipated_j;
    conds.push_back(std::move(j));
  }
  const json doc{{"validation", spec.name},
                 {"description", spec.description},
                 {"file", spec.source},
                 {"scene", spec.scene.filename().string()},
                 {"duration_s", spec.duration_s},
                 {"seed", spec.seed},
                 {"rows", rows},
                 {"conditions", conds},
                 {"identified_from", result.identified_from},
                 {"reference", spec.reference},
                 {"wall_time_s", result.wall_time_s}};
  return doc.dump(indent);
}

std::string to_table(const ValidationSpec& spec, const ValidationResult& result) {
  std::size_t w = 4;
  for (const auto& rr : result.rows) w = std::max(w, rr.id.size());
  std::string out = fmt::format("{:<{}}  {:<9}  {:<10}  {:>9}  {:>9}  {:>7}  {:<10}  {}\n", "row",
                                w, "quantity", "unit", spec.reference, "model", "ratio", "kind",
                                "level");
  const auto cell = [](double x, int prec) {
    return std::isfinite(x) ? fmt::format("{:.{}f}", x, prec) : std::string("—");
  };
  for (const auto& rr : result.rows) {
    const Row& r = spec.rows[rr.row];
    const ConditionResult& c = result.conditions[rr.condition];
    const int prec = r.quantity == Quantity::kReduction ? 1 : (r.quantity == Quantity::kRatio ? 3 : 2);
    out += fmt::format("{:<{}}  {:<9}  {:<10}  {:>9}  {:>9}  {:>7}  {:<10}  {}\n", r.id, w,
                       quantity_name(r.quantity), r.unit, cell(r.paper, prec), cell(rr.model, prec),
                       cell(rr.ratio, 3), rr.kind,
                       c.level.empty() ? c.damper_kind : c.level);
  }
  bool header = false;
  for (const auto& rr : result.rows) {
    const Row& r = spec.rows[rr.row];
    const ConditionResult& c = result.conditions[rr.condition];
    if (!r.damper || c.level.empty()) continue;
    if (!header) {
      out +=
          "\nbeads: S = slip number (bed slips when S > 1), L = lift number (beads leave the "
          "wall when L > 1), from the selector's locked-bed probe; r = energy the beads dissipate "
          "over the structure's, in the run; bound = 100 r/(1 + r) %, the largest reduction r "
          "gives one resonant mode (an estimate)\n";
      header = true;
    }
    std::string bound;
    if (std::isfinite(rr.dissipation_ratio)) {
      bound = fmt::format(": r {:.3g}, bound {:.3g} %", rr.dissipation_ratio,
                          rr.mechanism_bound_pct);
      if (rr.verdict == "model-form discrepancy") {
        bound += fmt::format(" < {:.3g} %: {}", r.paper, rr.verdict);
      }
    }
    out += fmt::format("  {:<{}}  S {:.3g}, L {:.3g}, {:.3g} kg of beads, {:.3g} J of {:.3g} J{}\n",
                       r.id, w, c.slip_number, c.lift_number, c.bead_mass_kg,
                       c.damper_dissipated_j, c.structure_dissipated_j, bound);
  }
  header = false;
  for (const auto& rr : result.rows) {
    const Row& r = spec.rows[rr.row];
    if (!r.sweep) continue;
    if (!header) {
      out += "\nsweeps (value: metric):\n";
      header = true;
    }
    std::string pts;
    for (std::size_t i = 0; i < rr.sweep.size(); ++i) {
      pts += fmt::format("{}{:g}: {:.4g}", i ? ", " : "", r.sweep->values[i],
                         result.conditions[rr.sweep[i]].metric(r.metric));
    }
    out += fmt::format("  {:<{}}  {} over {} ({}): {}; spread {:.3g} %{}\n", rr.id, w, r.metric,
                       r.sweep->key, result.conditions[rr.condition].level, pts,
                       100.0 * rr.sweep_spread, rr.verdict.empty() ? "" : ", " + rr.verdict);
  }
  for (const auto& rr : result.rows) {
    if (!rr.note.empty()) out += fmt::format("  {}: {}\n", rr.id, rr.note);
  }
  header = false;
  for (const auto& rr : result.rows) {
    const Row& r = spec.rows[rr.row];
    if (r.model_gaps.empty()) continue;
    if (!header) {
      out += "\nwhat the scene does not represent of the experiment:\n";
      header = true;
    }
    for (const auto& g : r.model_gaps) out += fmt::format("  {:<{}}  {}\n", r.id, w, g);
  }
  out += fmt::format("\nidentified from: {}\n",
                     result.identified_from.empty()
                         ? std::string("no row (the scene's structure is assumed, not identified)")
                         : fmt::format("{}", fmt::join(result.identified_from, ", ")));
  return out;
}

}  // namespace damprig::validation
