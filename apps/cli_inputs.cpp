#include "cli_inputs.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "damprig/acquisition/campaign.hpp"
#include "damprig/analysis/procedure.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::cli {

namespace fs = std::filesystem;

std::vector<fs::path> expand_recordings(const std::vector<std::string>& inputs) {
  std::vector<fs::path> out;
  auto add_manifest = [&](const fs::path& m) {
    const auto files = acquisition::read_manifest(m).files();
    if (files.empty()) throw IoError(fmt::format("{}: the campaign lists no trial", m.string()));
    out.insert(out.end(), files.begin(), files.end());
  };
  for (const auto& in : inputs) {
    const fs::path p(in);
    if (fs::is_directory(p)) {
      if (fs::exists(p / "campaign.json")) {
        add_manifest(p / "campaign.json");
        continue;
      }
      std::vector<fs::path> found;
      for (const auto& e : fs::directory_iterator(p)) {
        const auto ext = e.path().extension().string();
        if (e.is_regular_file() && (ext == ".h5" || ext == ".hdf5")) found.push_back(e.path());
      }
      std::sort(found.begin(), found.end());
      if (found.empty()) throw IoError(fmt::format("{}: folder holds no .h5 recording", in));
      out.insert(out.end(), found.begin(), found.end());
    } else if (p.extension() == ".json") {
      add_manifest(p);
    } else {
      out.push_back(p);
    }
  }
  return out;
}

analysis::AnalysisProfile load_analysis_profile(const std::string& file,
                                                const std::vector<std::string>& overrides) {
  ConfigDocument doc =
      file.empty() ? parse_config(analysis::builtin_chung2023_text(), "builtin:chung2023")
                   : load_config_file(file);
  for (const auto& s : overrides) apply_override(doc, s);
  analysis::AnalysisProfile profile = analysis::load_profile(doc);
  if (!overrides.empty()) {
    const std::string set = fmt::format("{}", fmt::join(overrides, ", "));
    profile.source += " with --set " + set;
    if (!profile.description.empty()) {
      profile.description += " (the profile's own description; changed by --set " + set + ")";
    }
  }
  return profile;
}

void add_read_options(CLI::App* cmd, acquisition::ReadOptions& o) {
  const char* group = "Metadata for files from other software (override the file)";
  cmd->add_option("--rate", o.sample_rate_hz, "Sample rate, Hz")
      ->check(CLI::PositiveNumber)
      ->group(group);
  cmd->add_option("--rpm", o.rpm, "Shaft speed, rev/min (the input shaft's)")
      ->check(CLI::PositiveNumber)
      ->group(group);
  cmd->add_option("--pinion-teeth", o.pinion_teeth, "Teeth of the driving gear")
      ->check(CLI::Range(1, 100000))
      ->group(group);
  cmd->add_option("--gear-teeth", o.gear_teeth, "Teeth of the driven gear")
      ->check(CLI::Range(1, 100000))
      ->group(group);
  cmd->add_option("--channels", o.channels,
                  "Axis role per channel, in order: x,y,z,t (t: a once-per-rev tacho) or -")
      ->group(group);
  cmd->add_option("--unit", o.unit, "Unit of the values: m/s^2, g or mV (mV needs --sensitivity)")
      ->check(CLI::IsMember({"m/s^2", "g", "mV"}))
      ->group(group);
  cmd->add_option("--sensitivity", o.sensitivity_mv_per_g, "Accelerometer sensitivity, mV/g")
      ->check(CLI::PositiveNumber)
      ->group(group);
  cmd->add_option("--sensor-range", o.sensor_range,
                  "|value| at which the input clips, in --unit (counted as clipping)")
      ->check(CLI::PositiveNumber)
      ->group(group);
  cmd->add_option("--dataset", o.dataset,
                  "HDF5 or MAT from other software: the samples dataset or variable")
      ->group(group);
  cmd->add_option("--skip-rows", o.skip_rows,
                  "CSV: title/metadata lines above the header (default: detected)")
      ->check(CLI::Range(0, 1000000))
      ->group(group);
  cmd->add_option("--time-column", o.time_column,
                  "CSV: the time column by name or 1-based number, or none (default: a column "
                  "named like Time or t_s)")
      ->group(group);
}

}  // namespace damprig::cli
