#include "sidecar.hpp"

#include <unistd.h>

#include <atomic>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "damprig/acquisition/recording_json.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::acquisition {
namespace sidecar {

using nlohmann::json;

namespace {

json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

std::string axis_str(char c) { return std::string(1, c); }

// Typed access with a message naming the file and the key path.
struct Reader {
  const json& j;
  std::string where;
  std::string prefix;

  const json* find(const char* key) const {
    auto it = j.find(key);
    return it == j.end() ? nullptr : &*it;
  }
  [[noreturn]] void bad(const char* key, const char* what) const {
    throw IoError(fmt::format("{}: key '{}{}' {}", where, prefix, key, what));
  }
  std::string str(const char* key, std::string fallback = {}) const {
    const json* v = find(key);
    if (!v || v->is_null()) return fallback;
    if (!v->is_string()) bad(key, "must be a string");
    return v->get<std::string>();
  }
  double number(const char* key, double fallback = std::nan("")) const {
    const json* v = find(key);
    if (!v || v->is_null()) return fallback;
    if (!v->is_number()) bad(key, "must be a number or null");
    return v->get<double>();
  }
  std::int64_t integer(const char* key, std::int64_t fallback = 0) const {
    const json* v = find(key);
    if (!v || v->is_null()) return fallback;
    if (!v->is_number_integer()) bad(key, "must be an integer");
    return v->get<std::int64_t>();
  }
  char axis(const char* key, char fallback) const {
    const std::string s = str(key, axis_str(fallback));
    if (s.size() != 1) bad(key, "must be one character");
    return s[0];
  }
  Reader sub(const char* key) const {
    const json* v = find(key);
    static const json kEmpty = json::object();
    if (!v || v->is_null()) return {kEmpty, where, prefix + key + "."};
    if (!v->is_object()) bad(key, "must be an object");
    return {*v, where, prefix + key + "."};
  }
};

json meta_json(const RecordingMeta& m) {
  json extra = json::object();
  for (const auto& [k, v] : m.extra) extra[k] = v;
  return json{
      {"start_time_utc", m.start_time_utc},
      {"start_time_unix_ns", m.start_time_unix_ns},
      {"rig_id", m.rig_id},
      {"campaign", m.campaign},
      {"condition_id", m.condition_id},
      {"trial", m.trial},
      {"operator", m.operator_name},
      {"notes", m.notes},
      {"source", m.source},
      {"operating_point",
       {{"rpm", num(m.operating_point.rpm)},
        {"load_n_m", num(m.operating_point.load_n_m)},
        {"power_w", num(m.operating_point.power_w)}}},
      {"damper",
       {{"kind", m.damper.kind},
        {"material", m.damper.material},
        {"bead_diameter_m", num(m.damper.bead_diameter_m)},
        {"fill_ratio", num(m.damper.fill_ratio)},
        {"holes", m.damper.holes}}},
      {"gears",
       {{"pinion_teeth", m.gears.pinion_teeth},
        {"gear_teeth", m.gears.gear_teeth},
        {"rpm_shaft", m.gears.rpm_shaft}}},
      {"axes",
       {{"horizontal", axis_str(m.axes.horizontal)},
        {"vertical", axis_str(m.axes.vertical)},
        {"axial", axis_str(m.axes.axial)}}},
      {"software_version", m.software_version},
      {"git_hash", m.git_hash},
      {"config_toml", m.config_toml},
      {"extra", extra},
  };
}

RecordingMeta meta_from(const Reader& r) {
  RecordingMeta m;
  m.start_time_utc = r.str("start_time_utc");
  m.start_time_unix_ns = r.integer("start_time_unix_ns");
  m.rig_id = r.str("rig_id");
  m.campaign = r.str("campaign");
  m.condition_id = r.str("condition_id");
  m.trial = static_cast<int>(r.integer("trial"));
  m.operator_name = r.str("operator");
  m.notes = r.str("notes");
  m.source = r.str("source");
  const Reader op = r.sub("operating_point");
  m.operating_point.rpm = op.number("rpm");
  // Sidecars before the unit-suffix rename hold the load as `load_nm`; they stay readable.
  m.operating_point.load_n_m =
      op.find("load_n_m") || !op.find("load_nm") ? op.number("load_n_m") : op.number("load_nm");
  m.operating_point.power_w = op.number("power_w");
  const Reader d = r.sub("damper");
  m.damper.kind = d.str("kind", "none");
  m.damper.material = d.str("material");
  m.damper.bead_diameter_m = d.number("bead_diameter_m");
  m.damper.fill_ratio = d.number("fill_ratio");
  m.damper.holes = static_cast<int>(d.integer("holes"));
  const Reader g = r.sub("gears");
  m.gears.pinion_teeth = static_cast<int>(g.integer("pinion_teeth"));
  m.gears.gear_teeth = static_cast<int>(g.integer("gear_teeth"));
  m.gears.rpm_shaft = g.str("rpm_shaft", "input");
  const Reader a = r.sub("axes");
  m.axes.horizontal = a.axis("horizontal", 'x');
  m.axes.vertical = a.axis("vertical", 'y');
  m.axes.axial = a.axis("axial", 'z');
  m.software_version = r.str("software_version");
  m.git_hash = r.str("git_hash");
  m.config_toml = r.str("config_toml");
  if (const json* e = r.find("extra"); e && e->is_object()) {
    for (auto it = e->begin(); it != e->end(); ++it) {
      if (!it->is_string()) r.bad("extra", "values must be strings");
      m.extra[it.key()] = it->get<std::string>();
    }
  }
  return m;
}

json channels_json(const std::vector<ChannelInfo>& channels, const std::vector<PcmChannel>& pcm) {
  json out = json::array();
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const auto& ci = channels[c];
    json j{{"name", ci.name},           {"axis", axis_str(ci.axis)},
           {"unit", ci.unit},           {"sensitivity_mv_per_g", num(ci.sensitivity_mv_per_g)},
           {"scale", num(ci.scale)},    {"offset", num(ci.offset)},
           {"sensor_id", ci.sensor_id}, {"full_scale", num(ci.full_scale)}};
    if (ci.pulses_per_rev > 0) j["pulses_per_rev"] = ci.pulses_per_rev;
    if (c < pcm.size()) {
      j["pcm_full_scale"] = pcm[c].full_scale;
      j["pcm_lsb"] = pcm[c].lsb;
    }
    out.push_back(std::move(j));
  }
  return out;
}

json gaps_json(const std::vector<Gap>& gaps) {
  json out = json::array();
  for (const auto& g : gaps) {
    out.push_back(
        {{"start_index", g.start_index}, {"length", g.length}, {"cause", to_string(g.cause)}});
  }
  return out;
}

GapCause cause_from(const std::string& s) {
  for (int c = 0; c <= 5; ++c) {
    if (s == to_string(static_cast<GapCause>(c))) return static_cast<GapCause>(c);
  }
  return GapCause::kUnknown;
}

json document(const RecordingMeta& meta, const std::vector<ChannelInfo>& channels,
              const std::vector<Gap>& gaps, double rate, std::int64_t first, std::int64_t n,
              const std::string& storage, const std::vector<PcmChannel>& pcm,
              const std::string& sample_type) {
  json j{{"format", kFormatName},   {"schema_version", kSchemaVersion},
         {"sample_rate_hz", rate},  {"first_sample_index", first},
         {"n_frames", n},           {"storage", storage},
         {"meta", meta_json(meta)}, {"channels", channels_json(channels, pcm)},
         {"gaps", gaps_json(gaps)}};
  if (!sample_type.empty()) j["sample_type"] = sample_type;
  return j;
}

}  // namespace

std::filesystem::path path_for(const std::filesystem::path& data_file) {
  return std::filesystem::path(data_file.string() + ".json");
}

Contents contents_of(const Recording& r, std::string storage, std::string sample_type) {
  Contents c;
  c.meta = r.meta;
  c.channels = r.data.channels();
  c.gaps = r.gaps;
  c.sample_rate_hz = r.data.sample_rate_hz();
  c.first_sample_index = r.data.first_sample_index();
  c.n_frames = static_cast<std::int64_t>(r.data.n_samples());
  c.storage = std::move(storage);
  c.sample_type = std::move(sample_type);
  return c;
}

json to_json(const Recording& r) {
  return document(r.meta, r.data.channels(), r.gaps, r.data.sample_rate_hz(),
                  r.data.first_sample_index(), static_cast<std::int64_t>(r.data.n_samples()),
                  "float", {}, to_string(r.sample_type));
}

json to_json(const Contents& c) {
  return document(c.meta, c.channels, c.gaps, c.sample_rate_hz, c.first_sample_index, c.n_frames,
                  c.storage, c.pcm, c.sample_type);
}

Contents from_json(const json& j, const std::string& where) {
  if (!j.is_object()) throw IoError(fmt::format("{}: a sidecar must be a JSON object", where));
  const Reader r{j, where, ""};
  // Every key is optional (a hand-written sidecar states only what the file lacks); what is
  // there must be right.
  if (r.find("format") && r.str("format") != kFormatName) {
    throw IoError(fmt::format("{}: key 'format' must be \"{}\"", where, kFormatName));
  }
  if (r.integer("schema_version", kSchemaVersion) > kSchemaVersion) {
    throw IoError(fmt::format("{}: schema_version {} is newer than this damprig reads ({})", where,
                              r.integer("schema_version"), kSchemaVersion));
  }
  Contents c;
  c.sample_rate_hz = r.number("sample_rate_hz", 0.0);
  if (!(std::isfinite(c.sample_rate_hz) && c.sample_rate_hz >= 0)) {
    r.bad("sample_rate_hz", "must be a number > 0 (or absent: the data file's rate)");
  }
  c.first_sample_index = r.integer("first_sample_index");
  c.n_frames = r.integer("n_frames", -1);
  c.storage = r.str("storage");
  if (!c.storage.empty() && c.storage != "float" && c.storage != "double" &&
      c.storage != "pcm16" && c.storage != "pcm24" && c.storage != "text") {
    r.bad("storage", "must be one of float, double, pcm16, pcm24, text");
  }
  c.sample_type = r.str("sample_type");
  if (!c.sample_type.empty() && c.sample_type != "float32" && c.sample_type != "float64") {
    r.bad("sample_type", "must be float32 or float64");
  }
  c.meta = meta_from(r.sub("meta"));
  const json* ch = r.find("channels");
  if (ch && !ch->is_array()) r.bad("channels", "must be an array of channel objects");
  const std::size_t n_ch = ch ? ch->size() : 0;
  bool any_pcm = false;
  for (std::size_t i = 0; i < n_ch; ++i) {
    if ((*ch)[i].is_object() &&
        ((*ch)[i].contains("pcm_full_scale") || (*ch)[i].contains("pcm_lsb"))) {
      any_pcm = true;
    }
  }
  for (std::size_t i = 0; i < n_ch; ++i) {
    const Reader cr{(*ch)[i], where, fmt::format("channels[{}].", i)};
    if (!(*ch)[i].is_object()) r.bad("channels", "entries must be objects");
    ChannelInfo ci;
    ci.name = cr.str("name", fmt::format("ch{}", i));
    ci.axis = cr.axis("axis", '-');
    ci.unit = cr.str("unit", "m/s^2");
    ci.sensitivity_mv_per_g = cr.number("sensitivity_mv_per_g", 0.0);
    ci.pulses_per_rev = cr.number("pulses_per_rev", 0.0);
    ci.scale = cr.number("scale", 1.0);
    ci.offset = cr.number("offset", 0.0);
    ci.sensor_id = cr.str("sensor_id");
    ci.full_scale = cr.number("full_scale", 0.0);
    c.channels.push_back(ci);
    if (any_pcm) {
      // The step follows from the full scale and the file's bit depth: lsb 0 = derive it.
      const PcmChannel p{cr.number("pcm_full_scale", 0.0), cr.number("pcm_lsb", 0.0)};
      if (!(std::isfinite(p.full_scale) && p.full_scale >= 0) ||
          !(std::isfinite(p.lsb) && p.lsb >= 0) || (p.full_scale == 0 && p.lsb == 0)) {
        cr.bad("pcm_full_scale", "must be a number > 0 for every channel of a PCM file");
      }
      c.pcm.push_back(p);
    }
  }
  // Three channels, none given an axis: the tri-axial sensor's x, y, z (as a file without a
  // sidecar reads), so that the radial metrics exist.
  if (c.channels.size() == 3 && std::none_of(ch->begin(), ch->end(), [](const json& e) {
        return e.is_object() && e.contains("axis");
      })) {
    c.channels[0].axis = 'x';
    c.channels[1].axis = 'y';
    c.channels[2].axis = 'z';
  }
  if (const json* g = r.find("gaps"); g && g->is_array()) {
    for (std::size_t i = 0; i < g->size(); ++i) {
      const Reader gr{(*g)[i], where, fmt::format("gaps[{}].", i)};
      c.gaps.push_back({gr.integer("start_index"), gr.integer("length"),
                        cause_from(gr.str("cause", "unknown"))});
    }
  }
  return c;
}

std::optional<Contents> read(const std::filesystem::path& data_file) {
  const auto p = path_for(data_file);
  std::error_code ec;
  if (!std::filesystem::exists(p, ec)) return std::nullopt;
  std::ifstream in(p);
  if (!in) throw IoError(fmt::format("{}: cannot open the sidecar", p.string()));
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw IoError(fmt::format("{}: not valid JSON at byte {}: {}", p.string(), e.byte, e.what()));
  } catch (const json::exception& e) {
    // A number beyond a double's range (1e999) is an out_of_range error, not a parse_error.
    throw IoError(fmt::format("{}: not valid JSON: {}", p.string(), e.what()));
  }
  return from_json(j, p.string());
}

std::filesystem::path temp_path_for(const std::filesystem::path& target) {
  static std::atomic<int> counter{0};
  const auto name =
      fmt::format(".{}.tmp-{}-{}", target.filename().string(), ::getpid(), counter.fetch_add(1));
  return target.parent_path() / name;
}

void commit_rename(const std::filesystem::path& from, const std::filesystem::path& to) {
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  if (ec) {
    std::filesystem::remove(from, ec);
    throw IoError(fmt::format("{}: cannot rename the finished file into place: {}", to.string(),
                              ec.message()));
  }
}

void write_text_atomic(const std::filesystem::path& path, const std::string& text) {
  const auto tmp = temp_path_for(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw IoError(fmt::format("{}: cannot write", path.string()));
    }
  }
  commit_rename(tmp, path);
}

}  // namespace sidecar

std::string metadata_json(const Recording& recording, int indent) {
  return sidecar::to_json(recording).dump(indent);
}

}  // namespace damprig::acquisition
