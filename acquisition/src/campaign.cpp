#include "damprig/acquisition/campaign.hpp"

#include <atomic>
#include <cmath>
#include <exception>
#include <fstream>
#include <mutex>
#include <optional>
#include <regex>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/thread_pool.hpp"

namespace damprig::acquisition {
namespace {

const std::vector<std::string> kPlaceholders = {
    "rpm",         "load_n_m", "trial",           "seed",       "condition",
    "damper_kind", "material", "bead_diameter_m", "fill_ratio", "holes"};
// Placeholders that differ between conditions: their presence lets a driver set the condition.
const std::vector<std::string> kConditionPlaceholders = {
    "rpm",      "load_n_m",        "condition",  "damper_kind",
    "material", "bead_diameter_m", "fill_ratio", "holes"};

char axis_of(ConfigReader& r, const char* key, const char* fallback) {
  const std::string a = r.choice_or(key, {"x", "y", "z"}, fallback);
  return a[0];
}

std::string number_text(double x) { return std::isfinite(x) ? fmt::format("{:g}", x) : "nan"; }

std::set<std::string> placeholders_in(const std::string& text) {
  std::set<std::string> out;
  static const std::regex re(R"(\{([A-Za-z0-9_]+)\})");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it) {
    out.insert((*it)[1].str());
  }
  return out;
}

nlohmann::json condition_json(const CampaignCondition& c) {
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  return {{"id", c.id},
          {"rpm", num(c.operating_point.rpm)},
          {"load_n_m", num(c.operating_point.load_n_m)},
          {"power_w", num(c.operating_point.power_w)},
          {"baseline", c.baseline},
          {"damper",
           {{"kind", c.damper.kind},
            {"material", c.damper.material},
            {"bead_diameter_m", num(c.damper.bead_diameter_m)},
            {"fill_ratio", num(c.damper.fill_ratio)},
            {"holes", c.damper.holes}}}};
}

double json_num(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN;
}

void write_manifest(const CampaignSpec& spec, const std::vector<ManifestTrial>& trials,
                    const std::filesystem::path& path) {
  nlohmann::json j;
  j["format"] = "damprig-campaign";
  j["format_version"] = 1;
  j["name"] = spec.name;
  j["source"] = spec.source;
  j["campaign_file"] = spec.source_file;
  j["trials_per_condition"] = spec.trials;
  j["trial_duration_s"] = spec.trial_duration_s;
  j["conditions"] = nlohmann::json::array();
  for (const auto& c : spec.conditions) j["conditions"].push_back(condition_json(c));
  j["trials"] = nlohmann::json::array();
  for (const auto& t : trials) {
    j["trials"].push_back({{"file", t.file},
                           {"condition_id", t.condition_id},
                           {"trial", t.trial},
                           {"frames", t.frames},
                           {"frames_lost", t.frames_lost},
                           {"stop", t.stop}});
  }
  // Written beside and renamed, so the manifest on disk is always a whole one.
  const auto tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << j.dump(2) << '\n';
    if (!out) throw IoError(fmt::format("{}: cannot write the campaign manifest", tmp));
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace

CampaignSpec parse_campaign(const ConfigDocument& doc) {
  CampaignSpec s;
  // The document as loaded, overrides included, is what each recording keeps.
  std::ostringstream text;
  text << doc.root;
  s.text = text.str();
  s.source_file = doc.source;
  auto r = ConfigReader::root(doc, "campaign");
  s.name = r.string("name");
  if (!std::regex_match(s.name, std::regex("[A-Za-z0-9_.-]+"))) {
    r.fail("name", fmt::format("= \"{}\": must use only letters, digits, '_', '.', '-'", s.name));
  }
  s.source = r.string("source");
  s.output_dir = r.string_or("output_dir", s.name);
  s.trials = static_cast<int>(r.integer_or("trials", 5, Range::closed(1, 1000)));
  s.trial_duration_s = r.number_or("trial_duration_s", 20.0, Range::open_closed(0, 86400));
  s.seed = static_cast<std::uint64_t>(r.integer_or("seed", 1, Range::non_negative()));
  s.operator_name = r.string_or("operator", "");
  s.notes = r.string_or("notes", "");
  if (auto rig = r.optional_table("rig")) {
    s.rig_id = rig->string_or("id", "");
    s.gears.pinion_teeth =
        static_cast<int>(rig->integer_or("pinion_teeth", 0, Range::closed(0, 10000)));
    s.gears.gear_teeth =
        static_cast<int>(rig->integer_or("gear_teeth", 0, Range::closed(0, 10000)));
    s.gears.rpm_shaft = rig->choice_or("rpm_shaft", {"input", "output"}, "input");
    s.axes.horizontal = axis_of(*rig, "horizontal_axis", "x");
    s.axes.vertical = axis_of(*rig, "vertical_axis", "y");
    s.axes.axial = axis_of(*rig, "axial_axis", "z");
    rig->finish();
  }
  std::set<std::string> ids;
  for (auto& c : r.tables("conditions")) {
    CampaignCondition cond;
    cond.id = c.string("id");
    if (!std::regex_match(cond.id, std::regex("[A-Za-z0-9_.-]+"))) {
      c.fail("id", fmt::format("= \"{}\": must use only letters, digits, '_', '.', '-'", cond.id));
    }
    if (!ids.insert(cond.id).second) c.fail("id", fmt::format("= \"{}\": used twice", cond.id));
    cond.operating_point.rpm = c.number("rpm", Range::closed(0, 100000));
    cond.operating_point.load_n_m = c.number_or("load_n_m", kNaN, Range::non_negative());
    if (!c.has("load_n_m")) cond.operating_point.load_n_m = kNaN;
    cond.operating_point.power_w =
        c.has("power_w") ? c.number("power_w", Range::non_negative()) : kNaN;
    cond.baseline = c.boolean_or("baseline", false);
    if (auto d = c.optional_table("damper")) {
      cond.damper.kind = d->choice_or(
          "kind", {"none", "equivalent_mass", "bolted_mass", "particles", "slug"}, "none");
      cond.damper.material = d->string_or("material", "");
      cond.damper.bead_diameter_m = d->has("bead_diameter_m")
                                        ? d->number("bead_diameter_m", Range::open_closed(0, 0.1))
                                        : kNaN;
      cond.damper.fill_ratio =
          d->has("fill_ratio") ? d->number("fill_ratio", Range::closed(0, 1)) : kNaN;
      cond.damper.holes = static_cast<int>(d->integer_or("holes", 0, Range::closed(0, 1000)));
      d->finish();
    }
    if (auto o = c.optional_table("source")) {
      // Extra placeholders, e.g. [conditions.source] scene_fill = "0.36"
      for (const auto& [k, v] : *o->raw()) {
        std::ostringstream os;
        if (auto str = v.as_string()) {
          os << str->get();
        } else {
          v.visit([&](auto&& n) { os << n; });
        }
        cond.source_overrides[std::string(k.str())] = os.str();
      }
    }
    c.finish();
    s.conditions.push_back(std::move(cond));
  }
  if (s.conditions.empty()) r.fail("conditions", "at least one [[conditions]] table is required");
  r.finish();

  // Placeholders with an old unit spelling ({load_nm}) are read as the current one.
  for (const auto& p : placeholders_in(s.source)) {
    const std::string current = current_unit_spelling(p);
    if (current == p) continue;
    log_warning(
        fmt::format("{}: campaign.source: {{{}}} is the old spelling of {{{}}}: read as such",
                    doc.source, p, current));
    const std::string from = "{" + p + "}", to = "{" + current + "}";
    for (auto pos = s.source.find(from); pos != std::string::npos; pos = s.source.find(from, pos)) {
      s.source.replace(pos, from.size(), to);
    }
  }
  for (const auto& p : placeholders_in(s.source)) {
    const bool known =
        std::find(kPlaceholders.begin(), kPlaceholders.end(), p) != kPlaceholders.end();
    bool extra = true;
    for (const auto& c : s.conditions) extra &= c.source_overrides.count(p) > 0;
    if (!known && !extra) {
      throw ConfigError(fmt::format("{}: campaign.source: unknown placeholder {{{}}}; known: {}",
                                    doc.source, p, fmt::join(kPlaceholders, ", ")));
    }
  }
  return s;
}

CampaignSpec load_campaign(const std::filesystem::path& path,
                           const std::vector<std::string>& overrides) {
  ConfigDocument doc = load_config_file(path);
  for (const auto& o : overrides) apply_override(doc, o);
  return parse_campaign(doc);
}

bool source_sets_condition(const CampaignSpec& spec) {
  for (const auto& p : placeholders_in(spec.source)) {
    if (std::find(kConditionPlaceholders.begin(), kConditionPlaceholders.end(), p) !=
        kConditionPlaceholders.end()) {
      return true;
    }
    if (!spec.conditions.empty() && spec.conditions[0].source_overrides.count(p)) return true;
  }
  return false;
}

std::string source_for(const CampaignSpec& spec, std::size_t ci, int trial) {
  const CampaignCondition& c = spec.conditions.at(ci);
  std::map<std::string, std::string> v = c.source_overrides;
  v["rpm"] = number_text(c.operating_point.rpm);
  v["load_n_m"] = number_text(c.operating_point.load_n_m);
  v["trial"] = std::to_string(trial);
  v["seed"] = std::to_string(spec.seed + 1000 * ci + static_cast<std::uint64_t>(trial));
  v["condition"] = c.id;
  v["damper_kind"] = c.damper.kind;
  v["material"] = c.damper.material;
  v["bead_diameter_m"] = number_text(c.damper.bead_diameter_m);
  v["fill_ratio"] = number_text(c.damper.fill_ratio);
  v["holes"] = std::to_string(c.damper.holes);
  std::string out = spec.source;
  for (const auto& [k, val] : v) {
    const std::string key = "{" + k + "}";
    for (auto pos = out.find(key); pos != std::string::npos;
         pos = out.find(key, pos + val.size())) {
      out.replace(pos, key.size(), val);
    }
  }
  return out;
}

std::string trial_file_name(const CampaignSpec& spec, std::size_t ci, int trial) {
  return fmt::format("{}_{}_trial{:02d}.h5", spec.name, spec.conditions.at(ci).id, trial);
}

namespace {

RecordingMeta trial_meta(const CampaignSpec& spec, std::size_t ci, int t) {
  const CampaignCondition& c = spec.conditions[ci];
  RecordingMeta meta;
  meta.campaign = spec.name;
  meta.condition_id = c.id;
  meta.trial = t;
  meta.rig_id = spec.rig_id;
  meta.operator_name = spec.operator_name;
  meta.notes = spec.notes;
  meta.operating_point = c.operating_point;
  meta.damper = c.damper;
  meta.gears = spec.gears;
  meta.axes = spec.axes;
  meta.config_toml = spec.text;
  meta.extra["baseline"] = c.baseline ? "true" : "false";
  return meta;
}

// Records the trials on up to `threads` threads of the shared pool, `first` being trial 1 of
// condition 0 already opened. The manifest is rewritten after every finished trial and lists
// the finished ones in campaign order, so a stop leaves the same kind of exact list as a
// sequential run. After a stop (signal or storage) no new trial starts; the running ones
// close their files. Returns the file that found the storage nearly full, if one did. Errors of a
// trial are rethrown here after the others have finished, the first in campaign order.
std::optional<std::string> record_parallel(const CampaignSpec& spec, const DriverRegistry& registry,
                                           const RecorderOptions& recorder,
                                           const CampaignCallbacks& cb,
                                           std::unique_ptr<Driver> first, std::size_t threads,
                                           CampaignResult& res) {
  struct Job {
    std::size_t ci = 0;
    int t = 0;
    std::optional<ManifestTrial> done;
    std::exception_ptr error;
  };
  std::vector<Job> jobs;
  for (std::size_t ci = 0; ci < spec.conditions.size(); ++ci) {
    for (int t = 1; t <= spec.trials; ++t) jobs.push_back({ci, t, std::nullopt, nullptr});
  }
  const int total = static_cast<int>(jobs.size());
  std::mutex m;
  std::atomic<bool> halt{false};
  bool interrupted = false;
  std::optional<std::string> full;
  int finished = 0;
  ThreadPool::shared().run(jobs.size(), threads, [&](std::size_t, std::size_t i) {
    Job& job = jobs[i];
    if (halt.load() || (recorder.stop && recorder.stop->load())) {
      std::lock_guard lock(m);
      interrupted = interrupted || !full;
      return;
    }
    try {
      std::unique_ptr<Driver> driver;
      if (i == 0) {
        driver = std::move(first);
      } else {
        driver = registry.open(source_for(spec, job.ci, job.t));
      }
      const std::string file = trial_file_name(spec, job.ci, job.t);
      RecorderOptions ro = recorder;
      ro.duration_s = spec.trial_duration_s;
      ro.on_progress = nullptr;  // one live line cannot follow several trials
      ro.concurrent_recorders = static_cast<int>(threads);
      const RecorderResult rr =
          record(*driver, spec.output_dir / file, trial_meta(spec, job.ci, job.t), ro);
      std::lock_guard lock(m);
      job.done = ManifestTrial{file,           spec.conditions[job.ci].id, job.t, rr.frames,
                               rr.frames_lost, to_string(rr.stop)};
      ++finished;
      std::vector<ManifestTrial> listed;
      for (const auto& j : jobs) {
        if (j.done) listed.push_back(*j.done);
      }
      write_manifest(spec, listed, res.manifest);
      if (cb.on_trial_done) cb.on_trial_done(job.ci, job.t, finished, total);
      if (rr.stop == RecorderStop::kInterrupted) interrupted = true, halt = true;
      if (rr.stop == RecorderStop::kStorageFull && !full) full = file, halt = true;
    } catch (...) {
      std::lock_guard lock(m);
      job.error = std::current_exception();
      halt = true;
    }
  });
  for (const auto& j : jobs) {
    if (j.done) res.trials.push_back(*j.done);
  }
  for (const auto& j : jobs) {
    if (j.error) std::rethrow_exception(j.error);
  }
  res.interrupted = interrupted && !full;
  return full;
}

}  // namespace

CampaignResult run_campaign(const CampaignSpec& spec, const DriverRegistry& registry,
                            const RecorderOptions& recorder, const CampaignCallbacks& cb,
                            bool overwrite, std::size_t threads) {
  std::filesystem::create_directories(spec.output_dir);
  CampaignResult res;
  res.manifest = spec.output_dir / "campaign.json";
  // Check every target before recording anything, so a clash is found at the start.
  if (!overwrite) {
    for (std::size_t ci = 0; ci < spec.conditions.size(); ++ci) {
      for (int t = 1; t <= spec.trials; ++t) {
        const auto p = spec.output_dir / trial_file_name(spec, ci, t);
        if (std::filesystem::exists(p)) {
          throw IoError(
              fmt::format("{}: exists; recorded data is never overwritten (use --overwrite "
                          "or another output directory)",
                          p.string()));
        }
      }
    }
  }
  const bool automatic = source_sets_condition(spec);
  const int total = static_cast<int>(spec.conditions.size()) * spec.trials;
  auto storage_full = [&](const std::string& file, std::size_t recorded) {
    return IoError(
        fmt::format("{}: campaign stopped: storage nearly full after {} trials; every "
                    "recorded trial is valid and listed in {}",
                    (spec.output_dir / file).string(), recorded, res.manifest.string()));
  };

  // A source that sets the condition itself and delivers faster than real time (a simulated
  // rig, a generator, a file replay) can record several trials at once: each trial is its
  // own driver and file, and a trial's samples depend only on its source URI. A paced
  // source is a live device and records one trial after another.
  std::unique_ptr<Driver> first;
  if (automatic && total > 0 && (recorder.stop == nullptr || !recorder.stop->load())) {
    first = registry.open(source_for(spec, 0, 1));
  }
  const std::size_t pool = threads == 0 ? ThreadPool::shared().size() : threads;
  if (first && !first->describe().paced && pool > 1 && total > 1) {
    if (const auto full =
            record_parallel(spec, registry, recorder, cb, std::move(first), pool, res)) {
      throw storage_full(*full, res.trials.size());
    }
    if (res.trials.empty()) write_manifest(spec, res.trials, res.manifest);
    return res;
  }

  int done = 0;
  for (std::size_t ci = 0; ci < spec.conditions.size(); ++ci) {
    const CampaignCondition& c = spec.conditions[ci];
    if (!automatic && cb.confirm_condition && !cb.confirm_condition(c)) {
      res.interrupted = true;
      break;
    }
    for (int t = 1; t <= spec.trials; ++t) {
      if (recorder.stop && recorder.stop->load()) {
        res.interrupted = true;
        break;
      }
      if (cb.on_trial) cb.on_trial(ci, t, total);
      auto driver = first ? std::move(first) : registry.open(source_for(spec, ci, t));
      const std::string file = trial_file_name(spec, ci, t);
      RecorderOptions ro = recorder;
      ro.duration_s = spec.trial_duration_s;
      ro.on_progress = cb.on_progress;
      RecorderResult rr = record(*driver, spec.output_dir / file, trial_meta(spec, ci, t), ro);
      res.trials.push_back({file, c.id, t, rr.frames, rr.frames_lost, to_string(rr.stop)});
      write_manifest(spec, res.trials, res.manifest);
      ++done;
      if (rr.stop == RecorderStop::kInterrupted) {
        res.interrupted = true;
        break;
      }
      if (rr.stop == RecorderStop::kStorageFull) throw storage_full(file, res.trials.size());
    }
    if (res.interrupted) break;
  }
  if (res.trials.empty()) write_manifest(spec, res.trials, res.manifest);
  return res;
}

std::vector<std::filesystem::path> Manifest::files() const {
  std::vector<std::filesystem::path> out;
  for (const auto& t : trials) out.push_back(dir / t.file);
  return out;
}

std::vector<std::string> Manifest::baselines() const {
  std::vector<std::string> out;
  for (const auto& c : conditions) {
    if (c.baseline) out.push_back(c.id);
  }
  return out;
}

Manifest read_manifest(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open campaign manifest", path.string()));
  auto j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("format", "") != "damprig-campaign") {
    throw IoError(fmt::format("{}: not a damprig campaign manifest (format \"damprig-campaign\")",
                              path.string()));
  }
  Manifest m;
  m.name = j.value("name", "");
  m.dir = std::filesystem::absolute(path).parent_path();
  for (const auto& c : j.value("conditions", nlohmann::json::array())) {
    CampaignCondition cond;
    cond.id = c.value("id", "");
    cond.operating_point.rpm = json_num(c, "rpm");
    cond.operating_point.load_n_m =
        json_num(c, c.contains("load_n_m") || !c.contains("load_nm") ? "load_n_m" : "load_nm");
    cond.operating_point.power_w = json_num(c, "power_w");
    cond.baseline = c.value("baseline", false);
    if (c.contains("damper")) {
      const auto& d = c["damper"];
      cond.damper.kind = d.value("kind", "none");
      cond.damper.material = d.value("material", "");
      cond.damper.bead_diameter_m = json_num(d, "bead_diameter_m");
      cond.damper.fill_ratio = json_num(d, "fill_ratio");
      cond.damper.holes = d.value("holes", 0);
    }
    m.conditions.push_back(cond);
  }
  for (const auto& t : j.value("trials", nlohmann::json::array())) {
    m.trials.push_back({t.value("file", ""), t.value("condition_id", ""), t.value("trial", 0),
                        t.value("frames", std::int64_t{0}), t.value("frames_lost", std::int64_t{0}),
                        t.value("stop", "")});
  }
  return m;
}

}  // namespace damprig::acquisition
