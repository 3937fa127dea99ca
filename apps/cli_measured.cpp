#include "cli_measured.hpp"

#include <filesystem>
#include <fstream>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/calibration/recording_features.hpp"
#include "damprig/calibration/sha256.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::cli {
namespace {
namespace cal = damprig::calibration;
namespace fs = std::filesystem;

// A campaign manifest's trial files, or the path itself.
std::vector<fs::path> measured_files(const std::string& p) {
  if (fs::path(p).extension() != ".json") return {fs::path(p)};
  std::ifstream in(p);
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw IoError(fmt::format("{}: not valid JSON: {}", p, e.what()));
  }
  if (j.value("format", std::string()) != "damprig-campaign") {
    throw IoError(fmt::format("{}: neither a damprig-features file nor a campaign manifest", p));
  }
  std::vector<fs::path> files;
  for (const auto& t : j.at("trials")) {
    files.push_back(fs::path(p).parent_path() / t.at("file").get<std::string>());
  }
  return files;
}
}  // namespace

// Measured inputs: damprig-features files are read as they are; recordings and campaigns go
// through the analysis profile into the same features the rig simulator produces.
cal::MeasuredData load_measured(const std::vector<std::string>& paths, const cal::Simulator& sim,
                                bool refuse_features_files) {
  cal::MeasuredData all;
  std::vector<std::string> recordings;
  for (const auto& p : paths) {
    if (cal::is_features_file(p)) {
      if (refuse_features_files) {
        throw ConfigError(fmt::format("{}: a features file does not say which recordings it came "
                                      "from; give the campaign or its recordings",
                                      p));
      }
      auto d = cal::read_measured_features(p);
      for (auto& f : d.features) all.features.push_back(std::move(f));
      all.sources.push_back({p, cal::sha256_file(p)});
    } else {
      recordings.push_back(p);
    }
  }
  if (!recordings.empty()) {
    const auto* source = dynamic_cast<const cal::RecordingFeatureSource*>(&sim);
    if (source == nullptr) {
      throw ConfigError(
          fmt::format("calibrate: {}: the scene's simulator ({}) takes measured "
                      "features files, not recordings",
                      recordings.front(), sim.description()));
    }
    // A campaign manifest stands for its trial files.
    std::vector<fs::path> files;
    for (const auto& p : recordings) {
      if (fs::path(p).extension() == ".json") all.sources.push_back({p, cal::sha256_file(p)});
      for (auto& f : measured_files(p)) files.push_back(std::move(f));
    }
    std::vector<cal::TrialMetrics> trials;
    for (const auto& f : files) {
      all.sources.push_back({f.string(), cal::sha256_file(f)});
      trials.push_back(source->trial_metrics(acquisition::read_recording(f), f.string()));
    }
    auto from_recordings = cal::assemble_measured(trials, source->ratio_to_baseline());
    for (auto& f : from_recordings.features) all.features.push_back(std::move(f));
  }
  cal::compute_statistics(all);
  return all;
}

std::vector<double> measured_speeds(const std::vector<std::string>& paths) {
  // A manifest names each condition's speed: its recordings are read once, later, for their
  // features (which refuse a trial whose own speed matches no condition).
  std::vector<double> rpms;
  for (const auto& p : paths) {
    if (fs::path(p).extension() != ".json") {
      rpms.push_back(acquisition::read_recording(p).meta.operating_point.rpm);
      continue;
    }
    std::ifstream in(p);
    nlohmann::json j;
    try {
      in >> j;
    } catch (const nlohmann::json::exception& e) {
      throw IoError(fmt::format("{}: not valid JSON: {}", p, e.what()));
    }
    std::set<std::string> recorded;
    for (const auto& t : j.at("trials")) recorded.insert(t.at("condition_id").get<std::string>());
    for (const auto& c : j.at("conditions")) {
      if (recorded.count(c.at("id").get<std::string>()) != 0) rpms.push_back(c.at("rpm").get<double>());
    }
  }
  return rpms;
}

}  // namespace damprig::cli
