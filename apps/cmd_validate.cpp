// damprig validate: the published rig's measured numbers against the model, row by row
// (damprig::validation; file format and the committed result in docs/validation.md).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_outputs.hpp"
#include "cli_support.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/validation/validation.hpp"

namespace damprig::cli {
namespace {

struct ValidateOptions {
  std::string file;
  std::string scene;
  std::string measured;
  std::string profile;
  std::vector<std::string> profile_set;
  std::string output;
  std::vector<std::string> rows;
  std::string identified;
  double duration = -1;
  int threads = 0;
  std::string runs;
  bool force = false;
};

void run_validate(const ValidateOptions& o, const GlobalOptions& global) {
  if (!o.output.empty()) {
    if (std::filesystem::path(o.output).extension() != ".json") {
      throw ConfigError(
          fmt::format("-o {}: the validation result is written as JSON (.json)", o.output));
    }
    std::vector<std::filesystem::path> inputs;
    for (const auto& p : {o.file, o.scene, o.measured})
      if (!p.empty()) inputs.emplace_back(p);
    guard_output(o.output, OutputKind::kDocument, inputs, o.force);
  }
  if (o.file.empty() == o.measured.empty() || (!o.measured.empty() && o.scene.empty())) {
    throw ConfigError(
        "validate: give a validation file, or --scene SCENE and --measured campaign.json (not "
        "both)");
  }
  validation::ValidationSpec spec;
  std::vector<std::string> identified_from;
  if (!o.file.empty()) {
    spec = validation::load_validation_file(o.file);
    if (!o.identified.empty()) {
      // An identification from this file's baseline rows: its scene, and its rows marked.
      std::ifstream in(o.identified);
      nlohmann::json j;
      try {
        in >> j;
      } catch (const nlohmann::json::exception& e) {
        throw IoError(fmt::format("{}: not an identify result: {}", o.identified, e.what()));
      }
      if (j.value("kind", std::string()) != "identify" || !j.contains("identified_from_rows")) {
        throw ConfigError(fmt::format("{}: not a result of `damprig identify --measured` on a "
                                      "validation file (no identified_from_rows)",
                                      o.identified));
      }
      identified_from = j["identified_from_rows"].get<std::vector<std::string>>();
      for (const auto& id : identified_from) {
        const bool known = std::any_of(spec.rows.begin(), spec.rows.end(),
                                       [&](const validation::Row& r) { return r.id == id; });
        if (!known) {
          throw ConfigError(fmt::format("{}: row {} it was identified from is no row of {}",
                                        o.identified, id, o.file));
        }
      }
      if (o.scene.empty()) spec.scene = j.at("provenance").at("calibrated_scene").get<std::string>();
    }
    if (!o.scene.empty()) spec.scene = o.scene;
  } else {
    validation::CampaignValidationOptions co;
    co.scene = o.scene;
    co.campaign = o.measured;
    co.profile = o.profile;
    co.profile_set = o.profile_set;
    spec = validation::campaign_validation(co);
  }
  if (o.duration > 0) spec.duration_s = o.duration;
  validation::RunOptions ro;
  ro.threads = o.threads > 0 ? static_cast<unsigned>(o.threads)
                             : std::max(1u, std::thread::hardware_concurrency());
  ro.only = o.rows;
  ro.identified_from = identified_from;
  ro.runs_dir = o.runs;
  ro.progress = [](const validation::ConditionResult& c, std::size_t done, std::size_t total) {
    log_info(fmt::format("[{}/{}] {}: {} in {:.1f} s{}", done, total, c.condition.key(),
                         c.level.empty() ? c.damper_kind : c.level, c.wall_time_s,
                         c.status.ok() ? "" : " (stopped: " + c.status.message() + ")"));
  };
  log_info(fmt::format("validation '{}': {} rows, {} s per run after the scene's settle, {} threads",
                       spec.name, o.rows.empty() ? spec.rows.size() : o.rows.size(),
                       spec.duration_s, ro.threads));
  const validation::ValidationResult res = validation::run_validation(spec, ro);
  if (!o.output.empty()) {
    std::ofstream f(o.output, std::ios::binary);
    f << validation::to_json(spec, res) << '\n';
    if (!f) throw IoError(fmt::format("{}: cannot write", o.output));
  }
  if (global.json && o.output.empty()) {
    fmt::print("{}\n", validation::to_json(spec, res));
  } else if (!global.quiet) {
    fmt::print("{}", validation::to_table(spec, res));
    fmt::print("{} conditions simulated in {:.1f} s\n", res.conditions.size(), res.wall_time_s);
    if (!o.runs.empty() && !o.measured.empty()) {
      // The report that lays each model run over its condition's first measured trial.
      nlohmann::json manifest;
      {
        std::ifstream in(o.measured);
        in >> manifest;
      }
      std::string overlays;
      for (const auto& c : res.conditions) {
        if (c.run_file.empty() || c.condition.label.empty()) continue;
        for (const auto& t : manifest.at("trials")) {
          if (t.value("condition_id", std::string()) != c.condition.label) continue;
          overlays += fmt::format(" \\\n    --overlay {},{}",
                                  std::filesystem::path(t.at("file").get<std::string>()).stem().string(),
                                  c.run_file.stem().string());
          break;
        }
      }
      fmt::print("model runs in {}; measured and simulated spectra over each other:\n"
                 "  damprig report {} {} -o validation_report.html{}\n",
                 o.runs, o.measured, o.runs, overlays);
    }
  }
}

void add_validate_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<ValidateOptions>();
  auto* cmd = app.add_subcommand(
      "validate", "Run the experiments of a validation file and print paper against model");
  cmd->add_option("file", o->file, "Validation file (configs/validation/*.toml)")
      ->check(existing_input());
  cmd->add_option("--scene", o->scene,
                  "With --measured: the rig's scene; with a file: run this scene instead of the "
                  "file's (an identified one)")
      ->check(existing_input());
  cmd->add_option("--identified", o->identified,
                  "With a file: the RESULT.json of `damprig identify` on this file's baseline "
                  "rows; its rows print as identified and its scene is run")
      ->check(existing_input());
  cmd->add_option("--measured", o->measured, "... and its campaign.json (measured against model "
                                             "per condition)")
      ->check(existing_input());
  cmd->add_option("--profile", o->profile, "With --measured: the analysis profile (default: "
                                           "built-in chung2023)")
      ->check(existing_input());
  cmd->add_option("--profile-set", o->profile_set,
                  "With --measured: override a profile key (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("-o,--output", o->output, "Also write the result as JSON (.json)");
  cmd->add_flag("-f,--force", o->force, "Replace an existing output");
  cmd->add_option("--rows", o->rows, "Run only these row ids (repeatable)")->delimiter(',');
  cmd->add_option("--duration", o->duration,
                  "Simulated seconds per run after the settle (replaces validation.duration_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--runs", o->runs,
                  "Write each condition's simulated recording to this folder (<condition>_model.h5) "
                  "and, with --measured, print the report command that overlays them on the "
                  "measured trials");
  cmd->add_option("--threads", o->threads, "Runs at once (default: all cores)")
      ->check(CLI::NonNegativeNumber);
  cmd->footer(
      "Rows are predicted unless the scene was identified from them. A run that stops is "
      "reported in its rows; a file or override that does not load is an error (exit 3).");
  cmd->callback([o, &global] { run_validate(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("validate", add_validate_command);
}  // namespace damprig::cli
