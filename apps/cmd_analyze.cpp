// damprig analyze: run an analysis profile over recordings and report per file and per
// condition (trimmed means over trials, reduction against the baseline). Wiring only: the
// procedure and the report formats live in damprig::analysis.
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "cli_inputs.hpp"
#include "cli_outputs.hpp"
#include "cli_support.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/table_io.hpp"
#include "damprig/analysis/export.hpp"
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
  std::vector<std::string> outputs;  ///< -o FILE, repeatable; format from the extension
  bool force = false;
  int threads = 0;  ///< 0 = all cores
  std::string export_dir;
  acquisition::ReadOptions read;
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

enum class ReportFormat { kJson, kCsv };

ReportFormat report_format(const std::string& path) {
  if (path == "-") return ReportFormat::kJson;
  const auto ext = std::filesystem::path(path).extension().string();
  if (ext == ".json") return ReportFormat::kJson;
  if (ext == ".csv") return ReportFormat::kCsv;
  throw Error(fmt::format("-o {}: the report format comes from the extension: .json or .csv", path),
              ExitCode::kUsage);
}

void run(const AnalyzeOptions& o, const GlobalOptions& global) {
  // Every output is checked before any recording is read, so a wrong argument order fails
  // at once and nothing is written over an input.
  const auto inputs = expand_recordings(o.files);
  const auto baselines = expand_recordings(o.baseline);
  std::vector<std::filesystem::path> all_inputs = inputs;
  all_inputs.insert(all_inputs.end(), baselines.begin(), baselines.end());
  for (const auto& f : o.files) all_inputs.emplace_back(f);
  for (const auto& f : o.baseline) all_inputs.emplace_back(f);
  // A recording's sidecar is part of it.
  for (std::size_t i = 0, n = all_inputs.size(); i < n; ++i)
    all_inputs.emplace_back(all_inputs[i].string() + ".json");
  for (const auto& out : o.outputs) {
    report_format(out);
    guard_output(out, OutputKind::kDocument, all_inputs, o.force);
  }
  if (!o.export_dir.empty() && std::filesystem::exists(o.export_dir)) {
    if (!std::filesystem::is_directory(o.export_dir)) {
      throw Error(fmt::format("--export {}: exists and is not a folder", o.export_dir),
                  ExitCode::kUsage);
    }
    // Its spectra.h5 would be read as a recording by the next analysis of that folder.
    for (const auto& in : all_inputs) {
      std::error_code ec;
      if (std::filesystem::exists(in, ec) &&
          std::filesystem::equivalent(std::filesystem::absolute(in).parent_path(), o.export_dir,
                                      ec)) {
        throw Error(fmt::format("--export {}: holds the input {}; export to a folder of its own",
                                o.export_dir, in.string()),
                    ExitCode::kUsage);
      }
    }
  }
  analysis::AnalysisProfile profile = cli::load_analysis_profile(o.profile, o.overrides);

  std::vector<std::string> paths;
  std::vector<bool> flags;
  for (const auto& f : inputs) {
    paths.push_back(f.string());
    flags.push_back(false);
  }
  for (const auto& f : baselines) {
    paths.push_back(f.string());
    flags.push_back(true);
  }
  const int threads = use_threads(o.threads);
  // Reads are serialised (libhdf5 takes a global lock anyway); the analyses overlap.
  std::mutex read_mutex;
  analysis::AnalyzeOptions ao;
  ao.keep_amplitude_spectrum = ao.keep_order_spectrum = !o.export_dir.empty();
  auto results = analysis::analyze_recordings(
      profile, ao, paths.size(),
      [&](std::size_t i) {
        const std::lock_guard<std::mutex> lock(read_mutex);
        return acquisition::read_recording(paths[i], o.read);
      },
      [&](std::size_t i) { return paths[i]; }, threads);
  const auto report = analysis::summarize(profile, std::move(results), flags);

  if (!o.export_dir.empty()) {
    const auto tables = analysis::export_tables(report);
    const std::filesystem::path dir(o.export_dir);
    std::filesystem::create_directories(dir);
    std::vector<std::filesystem::path> outs;
    for (const auto& t : tables) outs.push_back(dir / (analysis::export_stem(t) + ".csv"));
    outs.push_back(dir / "spectra.h5");
    for (std::size_t i = 0; i + 1 < outs.size(); ++i)
      guard_output(outs[i].string(), OutputKind::kDocument, all_inputs, o.force);
    // An HDF5 file: replaced with --force, never when it is an input.
    guard_output(outs.back().string(), OutputKind::kRecording, all_inputs, o.force);
    for (std::size_t i = 0; i < tables.size(); ++i)
      write_text(outs[i].string(), analysis::export_csv(tables[i]));
    acquisition::write_tables_h5(outs.back(), tables);
    if (!global.quiet && !global.json) {
      fmt::print(stderr, "damprig: exported {} tables to {} (CSV and spectra.h5)\n", tables.size(),
                 o.export_dir);
    }
  }
  bool to_stdout = false;
  for (const auto& out : o.outputs) {
    to_stdout = to_stdout || out == "-";
    write_text(out, report_format(out) == ReportFormat::kJson ? analysis::report_to_json(report)
                                                              : analysis::report_to_csv(report));
  }
  if (global.json) {
    fmt::print("{}\n", analysis::report_to_json(report));
  } else if (!global.quiet && !to_stdout) {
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
      ->check(existing_input(true));
  cmd->add_option("--baseline", o->baseline,
                  "Recordings of the baseline condition (e.g. the equivalent-mass runs)")
      ->check(existing_input(true));
  cmd->add_option("--profile", o->profile,
                  "Analysis profile (configs/analysis/*.toml); default: built-in chung2023");
  cmd->add_option("--set", o->overrides, "Override a profile key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("-o,--output", o->outputs,
                  "Write the report to FILE, .json or .csv by extension (repeatable). An input, "
                  "a recording or (without --force) any existing file is never written over");
  cmd->add_flag("-f,--force", o->force, "Replace an existing report file of the same kind");
  add_read_options(cmd, o->read);
  cmd->add_option("--export", o->export_dir,
                  "Write spectra to this folder: amplitude, PSD, 1/3-octave and order spectra per "
                  "recording and per condition (trimmed mean), as CSV and one spectra.h5");
  cmd->add_option("--threads", o->threads,
                  "Threads: files in parallel, or one file's channels (default: all cores); "
                  "the numbers do not depend on it")
      ->check(CLI::Range(1, 1024));
  // The old file options now fail loudly: `--csv a.h5 b.h5` used to write over a.h5.
  cmd->add_option_function<std::string>(
         "--csv",
         [](const std::string& p) {
           throw Error(fmt::format("--csv {}: write the CSV report with -o FILE.csv", p),
                       ExitCode::kUsage);
         },
         "Removed: use -o FILE.csv")
      ->group("");
  cmd->callback([o, &global] { run(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("30-analyze", add_analyze_command);
}  // namespace damprig::cli
