// damprig report: one self-contained HTML page (tables, interactive charts, data quality,
// calibration) from recordings, analysed exactly as `damprig analyze` analyses them.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_inputs.hpp"
#include "cli_outputs.hpp"
#include "cli_support.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/report/report_builder.hpp"
#include "damprig/report/report_png.hpp"

namespace damprig::cli {
namespace {

namespace fs = std::filesystem;

struct ReportCliOptions {
  std::vector<std::string> inputs;
  std::vector<std::string> baseline;
  std::string profile;
  std::vector<std::string> overrides;
  std::string calibration;
  std::string speed_vs_error;
  std::string validation;
  std::string png_dir;
  std::string svg_dir;
  int png_width = 900;
  int png_height = 320;
  double png_scale = 2.0;
  std::string output;
  bool force = false;
  std::string title = "damprig vibration report";
  std::size_t trace_buckets = 2000;
  std::size_t spectrum_points = 6000;
  double spectrum_max_hz = 0.0;
  bool no_spectrogram = false;
  std::vector<std::string> overlays;  // each "a.h5,b.h5[,...]"
  std::string overlay_channel;
  acquisition::ReadOptions read;
};

void write_atomically(const fs::path& path, const std::string& text) {
  const auto tmp = path.parent_path() / ("." + path.filename().string() + ".partial");
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(fmt::format("{}: cannot write", path.string()));
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!out) throw IoError(fmt::format("{}: write failed", path.string()));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec)
    throw IoError(fmt::format("{}: cannot rename into place: {}", path.string(), ec.message()));
}

void run(const ReportCliOptions& o, const GlobalOptions& global) {
  const auto files = expand_recordings(o.inputs);
  const auto base = expand_recordings(o.baseline);
  if (files.empty() && base.empty() && o.calibration.empty() && o.speed_vs_error.empty() &&
      o.validation.empty()) {
    throw ConfigError(
        "report: give recordings, a campaign folder, --calibration, --speed-vs-error or "
        "--validation");
  }
  {
    std::vector<fs::path> inputs(files.begin(), files.end());
    inputs.insert(inputs.end(), base.begin(), base.end());
    for (const auto* p : {&o.calibration, &o.speed_vs_error, &o.validation, &o.profile})
      if (!p->empty()) inputs.emplace_back(*p);
    for (const auto& p : o.inputs) inputs.emplace_back(p);
    guard_output(o.output, OutputKind::kDocument, inputs, o.force);
  }
  // Overlays name recordings of this report: checked before anything is analysed.
  std::vector<report::OverlaySpec> overlays;
  for (const auto& list : o.overlays) {
    report::OverlaySpec ov;
    ov.channel = o.overlay_channel;
    std::size_t b = 0;
    while (b <= list.size()) {
      const auto e = std::min(list.find(',', b), list.size());
      if (e > b) ov.recordings.push_back(list.substr(b, e - b));
      b = e + 1;
    }
    if (ov.recordings.size() < 2) {
      throw Error(fmt::format("--overlay {}: give two or more recordings, comma-separated", list),
                  ExitCode::kUsage);
    }
    for (const auto& name : ov.recordings) {
      std::size_t hits = 0;
      for (const auto* group : {&files, &base})
        for (const auto& f : *group)
          hits += f.string() == name || f.filename().string() == name || f.stem().string() == name;
      if (hits != 1) {
        throw Error(
            fmt::format("--overlay {}: '{}' {} (name a recording of the report by its path, file "
                        "name or file stem)",
                        list, name,
                        hits == 0 ? "is none of the report's recordings"
                                  : fmt::format("matches {} recordings", hits)),
            ExitCode::kUsage);
      }
    }
    overlays.push_back(std::move(ov));
  }
  if (!o.overlay_channel.empty() && o.overlays.empty()) {
    throw Error("--overlay-channel: only with --overlay", ExitCode::kUsage);
  }
  // The profile is read exactly as `damprig analyze` reads it, so the tables equal its JSON.
  analysis::AnalysisProfile profile = cli::load_analysis_profile(o.profile, o.overrides);
  report::ReportOptions ro;
  ro.title = o.title;
  ro.trace_buckets = o.trace_buckets;
  ro.spectrum_points = o.spectrum_points;
  ro.spectrum_max_hz = o.spectrum_max_hz;
  ro.spectrograms = !o.no_spectrogram;
  ro.overlays = std::move(overlays);
  report::ReportBuilder builder(std::move(profile), ro);

  const bool progress = !global.quiet && !global.json && stderr_is_terminal();
  const std::size_t total = files.size() + base.size();
  std::size_t done = 0;
  auto add = [&](const fs::path& f, bool is_base) {
    if (progress) {
      std::fprintf(stderr, "\rdamprig report: %zu/%zu %s\033[K", done + 1, total,
                   f.filename().string().c_str());
      std::fflush(stderr);
    }
    builder.add(acquisition::read_recording(f, o.read), f.string(), is_base);
    ++done;
  };
  // Same order as `damprig analyze` (files, then baseline), so sums run in the same order.
  for (const auto& f : files) add(f, false);
  for (const auto& f : base) add(f, true);
  if (progress && total > 0)
    std::fprintf(stderr, "\rdamprig report: %zu recordings analysed\033[K\n", total);

  if (!o.calibration.empty())
    builder.set_calibration(report::load_calibration_result(o.calibration));
  if (!o.speed_vs_error.empty())
    builder.set_speed_vs_error(report::load_speed_error_table(o.speed_vs_error));
  if (!o.validation.empty()) builder.set_validation(report::load_validation_table(o.validation));
  const auto report = std::move(builder).finish();
  const std::string html = report::render_report_html(report);
  const fs::path out(o.output);
  write_atomically(out, html);
  const auto plots = report::report_plots(report);

  // Figures from the written page: PNG screenshots and SVG drawings share one renderer.
  const auto render = [&](const std::string& dir, const char* format, double scale) {
    if (dir.empty()) return std::vector<fs::path>{};
    if (progress)
      std::fprintf(stderr, "damprig report: rendering %zu charts as %s\n", plots.size(), format);
    report::PngOptions po;
    po.width_px = o.png_width;
    po.height_px = o.png_height;
    po.device_scale = scale;
    po.format = format;
    return report::render_report_pngs(out, dir, po);
  };
  const auto pngs = render(o.png_dir, "png", o.png_scale);
  const auto svgs = render(o.svg_dir, "svg", 1.0);
  if (global.json) {
    nlohmann::json j = {{"report", out.string()},
                        {"bytes", html.size()},
                        {"recordings", report.analysis.recordings.size()},
                        {"conditions", report.analysis.conditions.size()},
                        {"plots", plots.size()},
                        {"png", nlohmann::json::array()}};
    for (const auto& p : pngs) j["png"].push_back(p.string());
    j["svg"] = nlohmann::json::array();
    for (const auto& p : svgs) j["svg"].push_back(p.string());
    if (!o.png_dir.empty()) {
      j["png_size"] = {
          {"width_px", o.png_width}, {"height_px", o.png_height}, {"device_scale", o.png_scale}};
    }
    fmt::print("{}\n", j.dump());
  } else if (!global.quiet) {
    fmt::print("wrote {} ({:.1f} kB, {} recordings, {} conditions, {} charts)\n", out.string(),
               static_cast<double>(html.size()) / 1e3, report.analysis.recordings.size(),
               report.analysis.conditions.size(), plots.size());
    if (!pngs.empty()) fmt::print("wrote {} PNGs to {}\n", pngs.size(), o.png_dir);
    if (!svgs.empty()) fmt::print("wrote {} SVGs to {}\n", svgs.size(), o.svg_dir);
  }
}

void add_report_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<ReportCliOptions>();
  auto* cmd = app.add_subcommand(
      "report", "Write a self-contained HTML report with interactive charts (docs/report.md)");
  cmd->add_option("inputs", o->inputs,
                  "Recordings, campaign manifests (campaign.json), or folders holding either");
  cmd->add_option("--baseline", o->baseline, "Recordings (or folders) of the baseline condition");
  cmd->add_option("--profile", o->profile,
                  "Analysis profile (configs/analysis/*.toml); default: built-in chung2023");
  cmd->add_option("--set", o->overrides, "Override a profile key: key.path=value (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--calibration", o->calibration, "Calibration RESULT.json to present");
  cmd->add_option("--speed-vs-error", o->speed_vs_error,
                  "Speed-vs-error table of model runs (.json or markdown .md)");
  cmd->add_option("--validation", o->validation,
                  "Result of damprig validate (-o FILE.json): the model against the rig");
  cmd->add_option("--png", o->png_dir, "Also render every chart to PNG in this folder");
  cmd->add_option("--svg", o->svg_dir,
                  "Also write every chart as an SVG vector figure in this folder (--png-width and "
                  "--png-height set its size)");
  cmd->add_option("--png-width", o->png_width, "PNG chart width in CSS px")
      ->check(CLI::Range(200, 4000))
      ->capture_default_str();
  cmd->add_option("--png-height", o->png_height, "PNG chart plot height in CSS px")
      ->check(CLI::Range(100, 3000))
      ->capture_default_str();
  cmd->add_option("--png-scale", o->png_scale, "Device pixels per CSS px (2 = 192 DPI)")
      ->check(CLI::Range(0.5, 4.0))
      ->capture_default_str();
  cmd->add_option("-o,--output", o->output, "HTML file to write")->required();
  cmd->add_flag("-f,--force", o->force, "Replace an existing report of the same kind");
  cmd->add_option("--title", o->title, "Page title")->capture_default_str();
  cmd->add_option("--trace-buckets", o->trace_buckets, "Min/max buckets per time trace")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--spectrum-points", o->spectrum_points, "Points per spectrum chart")
      ->check(CLI::Range(1, 10000000))
      ->capture_default_str();
  cmd->add_option("--spectrum-max-hz", o->spectrum_max_hz,
                  "Highest plotted frequency (0 = Nyquist)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--no-spectrogram", o->no_spectrogram, "Leave out the spectrograms");
  add_read_options(cmd, o->read);
  cmd->add_option("--overlay", o->overlays,
                  "Draw these recordings' spectra over each other: a.h5,b.h5[,...] by path, file "
                  "name or stem (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--overlay-channel", o->overlay_channel,
                  "Only this channel (name or axis letter) in the overlays");
  cmd->footer(
      "Exit codes: 0 ok, 2 usage, 3 bad profile, 4 unreadable or unwritable file "
      "(also a failed --png rendering), 5 data the profile refuses.");
  cmd->callback([o, &global] { run(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("45-report", add_report_command);
}  // namespace damprig::cli
