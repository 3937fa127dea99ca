#include "damprig/calibration/features.hpp"
#include "damprig/calibration/simulator.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/common/errors.hpp"

namespace damprig::calibration {

void compute_statistics(MeasuredData& data, bool prefer_log_space) {
  for (std::size_t i = 0; i < data.features.size(); ++i) {
    auto& f = data.features[i];
    for (std::size_t j = 0; j < i; ++j) {
      if (data.features[j].key == f.key) {
        throw DataError(fmt::format("measured feature {} appears twice", f.key.label()));
      }
    }
    if (f.trials.empty()) {
      throw DataError(fmt::format("measured feature {} has no trials", f.key.label()));
    }
    bool positive = true;
    for (double t : f.trials) {
      if (!std::isfinite(t)) {
        throw DataError(fmt::format("measured feature {} has a non-finite trial", f.key.label()));
      }
      positive = positive && t > 0.0;
    }
    f.log_space = prefer_log_space && positive;
    const double n = static_cast<double>(f.trials.size());
    double sum = 0.0;
    for (double t : f.trials) sum += f.log_space ? std::log(t) : t;
    f.mean = sum / n;
    double ss = 0.0;
    for (double t : f.trials) {
      const double d = (f.log_space ? std::log(t) : t) - f.mean;
      ss += d * d;
    }
    f.sd = f.trials.size() > 1 ? std::sqrt(ss / (n - 1.0)) : 0.0;
    f.se = f.sd / std::sqrt(n);
  }
}

MeasuredData read_measured_features(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open measured-features file", path.string()));
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw IoError(fmt::format("{}: not valid JSON: {}", path.string(), e.what()));
  }
  MeasuredData data;
  try {
    if (j.value("format", std::string()) != "damprig-features") {
      throw DataError(fmt::format("{}: \"format\" must be \"damprig-features\"", path.string()));
    }
    for (const auto& s : j.value("sources", nlohmann::json::array())) {
      data.sources.push_back({s.at("path").get<std::string>(), s.value("sha256", std::string())});
    }
    for (const auto& f : j.at("features")) {
      MeasuredFeature m;
      m.key = {f.at("condition").get<std::string>(), f.at("name").get<std::string>()};
      m.unit = f.value("unit", std::string());
      m.trials = f.at("trials").get<std::vector<double>>();
      data.features.push_back(std::move(m));
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(fmt::format("{}: {}", path.string(), e.what()));
  }
  compute_statistics(data);
  return data;
}

bool is_features_file(const std::filesystem::path& path) {
  if (path.extension() != ".json") return false;
  std::ifstream in(path);
  if (!in) return false;
  try {
    nlohmann::json j;
    in >> j;
    return j.is_object() && j.value("format", std::string()) == "damprig-features";
  } catch (const nlohmann::json::exception&) {
    return false;
  }
}

void write_measured_features(const std::filesystem::path& path, const MeasuredData& data) {
  nlohmann::json j;
  j["format"] = "damprig-features";
  j["version"] = 1;
  j["sources"] = nlohmann::json::array();
  for (const auto& s : data.sources)
    j["sources"].push_back({{"path", s.path}, {"sha256", s.sha256}});
  j["features"] = nlohmann::json::array();
  for (const auto& f : data.features) {
    j["features"].push_back({{"condition", f.key.condition},
                             {"name", f.key.name},
                             {"unit", f.unit},
                             {"trials", f.trials}});
  }
  std::ofstream out(path);
  out << j.dump(2) << "\n";
  if (!out) throw IoError(fmt::format("{}: cannot write measured-features file", path.string()));
}

double value_or(const ParameterValues& values, const std::string& name, double fallback) {
  for (const auto& [n, v] : values) {
    if (n == name) return v;
  }
  return fallback;
}

MeasuredData synthetic_measurement(const Simulator& sim, const ParameterValues& truth, int n_trials,
                                   std::uint64_t seed) {
  MeasuredData data;
  const auto keys = sim.features();
  for (const auto& k : keys) data.features.push_back({k, "", {}, true, 0, 0, 0});
  for (int t = 0; t < n_trials; ++t) {
    // Trial seeds live far from the calibration's per-evaluation seeds.
    const Evaluation e =
        sim.evaluate(truth, seed * 1000003ULL + 0x7f4a7c15ULL + static_cast<std::uint64_t>(t));
    if (!e.status.ok()) {
      throw SimulationError(e.status.with_context("synthetic measurement").message());
    }
    const auto& values = e.features;
    for (std::size_t i = 0; i < keys.size(); ++i) data.features[i].trials.push_back(values[i]);
  }
  std::ostringstream label;
  label << "synthetic:" << sim.description() << " truth";
  for (const auto& [n, v] : truth) label << " " << n << "=" << v;
  data.sources.push_back({label.str(), ""});
  compute_statistics(data);
  return data;
}

}  // namespace damprig::calibration
