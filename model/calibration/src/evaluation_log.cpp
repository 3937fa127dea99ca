#include "damprig/calibration/evaluation_log.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"

namespace damprig::calibration {
namespace {

// Doubles are written with 17 significant digits by nlohmann::json, so they round-trip
// exactly and a resumed search sees bit-identical features.
nlohmann::json to_json(const EvaluationRecord& r) {
  nlohmann::json j{{"type", "evaluation"},
                   {"id", r.id},
                   {"theta", r.theta},
                   {"seed", r.seed},
                   {"ok", r.ok},
                   {"features", nlohmann::json::array()},
                   {"wall_time_s", r.wall_time_s},
                   {"worker", r.worker}};
  for (double f : r.features) j["features"].push_back(f);
  if (!r.ok) j["error"] = r.error;
  if (r.level != 0) j["level"] = r.level;  // single-level logs keep their format
  return j;
}

}  // namespace

std::string record_to_json_line(const EvaluationRecord& record) { return to_json(record).dump(); }

EvaluationRecord record_from_json_line(const std::string& line) {
  try {
    const auto j = nlohmann::json::parse(line);
    EvaluationRecord r;
    r.id = j.at("id").get<std::int64_t>();
    r.theta = j.at("theta").get<std::vector<double>>();
    r.seed = j.at("seed").get<std::uint64_t>();
    r.ok = j.at("ok").get<bool>();
    r.error = j.value("error", std::string());
    r.features = j.at("features").get<std::vector<double>>();
    r.wall_time_s = j.value("wall_time_s", 0.0);
    r.worker = j.value("worker", std::string());
    r.level = j.value("level", 0);
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw DataError(fmt::format("malformed evaluation record: {}", e.what()));
  }
}

EvaluationLog::EvaluationLog(const std::filesystem::path& path, const std::string& fingerprint,
                             bool resume)
    : path_(path) {
  const bool exists = std::filesystem::exists(path);
  if (resume && exists) {
    std::ifstream in(path);
    if (!in) throw IoError(fmt::format("{}: cannot read evaluation log", path.string()));
    std::string line;
    int line_no = 0;
    bool header_seen = false;
    std::streamoff good_end = 0;
    bool torn = false;
    while (std::getline(in, line)) {
      ++line_no;
      if (line.empty()) continue;
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(line);
      } catch (const nlohmann::json::exception&) {
        // Only the last line can be torn by a kill; anything earlier is corruption.
        if (in.peek() == std::char_traits<char>::eof()) {
          log_warning(fmt::format("{}:{}: dropping a torn last line of the evaluation log",
                                  path.string(), line_no));
          torn = true;
          break;
        }
        throw IoError(
            fmt::format("{}:{}: evaluation log line is not JSON", path.string(), line_no));
      }
      if (!header_seen) {
        if (j.value("type", std::string()) != "header") {
          throw IoError(fmt::format("{}:1: evaluation log has no header line", path.string()));
        }
        if (j.value("fingerprint", std::string()) != fingerprint) {
          throw ConfigError(fmt::format(
              "{}: the evaluation log was written for a different calibration (parameters, "
              "bounds, features, search settings, or the scene and model files differ); resume "
              "with the same arguments and files, or remove the log to start afresh",
              path.string()));
        }
        header_seen = true;
      } else {
        auto r = record_from_json_line(line);
        previous_[r.id] = std::move(r);
      }
      good_end = in.tellg();
      if (good_end < 0) good_end = static_cast<std::streamoff>(std::filesystem::file_size(path));
    }
    in.close();
    // Cut the torn line so that appends start on a clean line.
    if (torn) std::filesystem::resize_file(path, static_cast<std::uintmax_t>(good_end));
    out_.open(path, std::ios::app);
    if (!header_seen)
      out_ << nlohmann::json{{"type", "header"}, {"fingerprint", fingerprint}}.dump() << "\n";
  } else {
    out_.open(path, std::ios::trunc);
    out_ << nlohmann::json{{"type", "header"}, {"fingerprint", fingerprint}}.dump() << "\n";
  }
  out_.flush();
  if (!out_) throw IoError(fmt::format("{}: cannot write evaluation log", path.string()));
}

const EvaluationRecord* EvaluationLog::find(std::int64_t id) const {
  const auto it = previous_.find(id);
  return it == previous_.end() ? nullptr : &it->second;
}

void EvaluationLog::append(const EvaluationRecord& record) {
  std::lock_guard lock(mutex_);
  out_ << record_to_json_line(record) << "\n";
  out_.flush();
  if (!out_) throw IoError(fmt::format("{}: cannot append to evaluation log", path_.string()));
}

}  // namespace damprig::calibration
