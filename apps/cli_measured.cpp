#include "cli_measured.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/calibration/recording_features.hpp"
#include "damprig/calibration/sha256.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/recording.hpp"

namespace damprig::cli {
namespace {
namespace cal = damprig::calibration;
namespace fs = std::filesystem;

nlohmann::json read_json(const std::string& p) {
  std::ifstream in(p);
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw IoError(fmt::format("{}: not valid JSON: {}", p, e.what()));
  }
  return j;
}

// A campaign manifest's trial files, or the path itself.
std::vector<fs::path> measured_files(const std::string& p) {
  if (fs::path(p).extension() != ".json") return {fs::path(p)};
  const nlohmann::json j = read_json(p);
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
    const nlohmann::json j = read_json(p);
    std::set<std::string> recorded;
    for (const auto& t : j.at("trials")) recorded.insert(t.at("condition_id").get<std::string>());
    for (const auto& c : j.at("conditions")) {
      if (recorded.count(c.at("id").get<std::string>()) != 0) rpms.push_back(c.at("rpm").get<double>());
    }
  }
  return rpms;
}

analysis::FrequencyResponse load_frf(const FrfInput& in) {
  if (fs::path(in.path).extension() == ".csv") {
    // A CSV is an FRF file when its header names the FRF's columns; a recording exported as
    // CSV has channel columns instead and goes through the estimator like any recording.
    std::ifstream f(in.path);
    std::string line;
    while (std::getline(f, line) && (line.empty() || line[0] == '#')) {
    }
    if (line.find("frequency_hz") != std::string::npos) return analysis::read_frf_csv(in.path);
  }
  const Recording rec = acquisition::read_recording(in.path);
  const SignalBlock& d = rec.data;
  int force = -1, response = -1;
  for (std::size_t c = 0; c < d.n_channels(); ++c) {
    const auto& info = d.info(c);
    const bool match =
        in.force_channel.empty() ? info.unit == "N" : info.name == in.force_channel;
    if (!match) continue;
    if (force >= 0) {
      throw DataError(fmt::format("{}: channels {} and {} could both be the force; name one "
                                  "with --force-channel",
                                  in.path, d.info(static_cast<std::size_t>(force)).name,
                                  info.name));
    }
    force = static_cast<int>(c);
  }
  if (force < 0) {
    throw DataError(fmt::format("{}: no force channel ({}): a hammer test records the "
                                "hammer's force beside the response",
                                in.path,
                                in.force_channel.empty() ? "no channel in N"
                                                         : "no channel " + in.force_channel));
  }
  const std::string want =
      in.response_channel.empty() ? std::string(1, rec.meta.axes.vertical) : in.response_channel;
  for (std::size_t c = 0; c < d.n_channels(); ++c) {
    const auto& info = d.info(c);
    if (static_cast<int>(c) == force) continue;
    if (info.name == want || (want.size() == 1 && info.axis == want[0])) {
      response = static_cast<int>(c);
      break;
    }
  }
  if (response < 0) {
    throw DataError(fmt::format("{}: no response channel '{}' (name or axis letter)", in.path,
                                want));
  }
  analysis::FrfSpec spec = in.spec;
  spec.record_samples =
      static_cast<std::size_t>(std::llround(in.record_s * d.sample_rate_hz()));
  try {
    return analysis::estimate_frf(d.channel(static_cast<std::size_t>(force)),
                                  d.channel(static_cast<std::size_t>(response)),
                                  d.sample_rate_hz(), spec);
  } catch (const DataError& e) {
    throw DataError(fmt::format("{}: {}", in.path, e.what()));
  }
}

}  // namespace damprig::cli
