// damprig analyze: run an analysis profile over recordings and report per file and per
// condition (trimmed means over trials, reduction against the baseline). Wiring only: the
// procedure and the report formats live in damprig::analysis.
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli_inputs.hpp"
#include "cli_support.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/analysis/procedure.hpp"
#include "damprig/analysis/profile.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::cli {
namespace {

struct AnalyzeOptions {
  std::vector<std::string> files;
  std::vector<std::string> baseline;
  std::string profile;
  std::vector<std::string> overrides;
  std::string json_out;
  std::string csv_out;
};

void write_text(const std::string& path, const std::string& text) {
  if (path == "-") {
    fmt::print("{}\n", text);
    return;
  }
  std::ofstream out(path, std::ios::binary);
  out << text << '\n';
  if (!out) throw IoError(fmt::format("{}: cannot write", path));
}

void run(const AnalyzeOptions& o, const GlobalOptions& global) {
  ConfigDocument doc = o.profile.empty()
                           ? parse_config(analysis::builtin_chung2023_text(), "builtin:chung2023")
                           : load_config_file(o.profile);
  for (const auto& s : o.overrides) apply_override(doc, s);
  analysis::AnalysisProfile profile = analysis::load_profile(doc);

  std::vector<analysis::RecordingResult> results;
  std::vector<bool> flags;
  // One runner keeps windows, plans and buffers from file to file of equal length.
  analysis::ProfileRunner runner(profile);
  auto add = [&](const std::string& path, bool is_baseline) {
    results.push_back(runner.run(acquisition::read_recording(path), path));
    flags.push_back(is_baseline);
  };
  for (const auto& f : expand_recordings(o.files)) add(f.string(), false);
  for (const auto& f : expand_recordings(o.baseline)) add(f.string(), true);
  const auto report = analysis::summarize(profile, std::move(results), flags);

  if (!o.json_out.empty()) write_text(o.json_out, analysis::report_to_json(report));
  if (!o.csv_out.empty()) write_text(o.csv_out, analysis::report_to_csv(report));
  if (global.json) {
    fmt::print("{}\n", analysis::report_to_json(report));
  } else if (!global.quiet && o.json_out != "-" && o.csv_out != "-") {
    fmt::print("{}", analysis::report_to_table(report));
  }
}

void add_analyze_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<AnalyzeOptions>();
  auto* cmd = app.add_subcommand(
      "analyze", "RMS, spectra, gear-mesh orders and trial statistics of recordings");
  cmd->add_option(
         "files", o->files,
         "Recordings (.h5, .wav, .flac, .csv), campaign manifests (campaign.json) or folders")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--baseline", o->baseline,
                  "Recordings of the baseline condition (e.g. the equivalent-mass runs)")
      ->check(CLI::ExistingPath);
  cmd->add_option("--profile", o->profile,
                  "Analysis profile (configs/analysis/*.toml); default: built-in chung2023");
  cmd->add_option("--set", o->overrides, "Override a profile key: key.path=value (repeatable)");
  cmd->add_option("--json", o->json_out, "Write the JSON report to this file ('-' = stdout)");
  cmd->add_option("--csv", o->csv_out, "Write the CSV report to this file ('-' = stdout)");
  cmd->callback([o, &global] { run(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("30-analyze", add_analyze_command);
}  // namespace damprig::cli
