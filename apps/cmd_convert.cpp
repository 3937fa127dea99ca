// damprig convert: between HDF5, WAV, FLAC, CSV and MAT, metadata preserved.
#include <string>

#include <fmt/format.h>

#include "cli_outputs.hpp"
#include "cli_inputs.hpp"
#include "cli_support.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"

namespace damprig::cli {
namespace {

struct ConvertOptions {
  std::string input;
  std::string output;
  std::string pcm;
  std::string sample_type;
  std::string mat_version = "7.3";
  double full_scale = 0.0;
  bool no_time_column = false;
  bool force = false;
  acquisition::ReadOptions read;
};

void run(const ConvertOptions& o, const GlobalOptions& global) {
  const auto out_format = acquisition::format_from_path(o.output);
  guard_output(o.output, OutputKind::kRecording,
               {o.input, std::filesystem::path(o.input).string() + ".json"}, o.force);
  const Recording rec = acquisition::read_recording(o.input, o.read);
  acquisition::WriteOptions wo;
  const bool audio =
      out_format == acquisition::FileFormat::kWav || out_format == acquisition::FileFormat::kFlac;
  if (!audio && (!o.pcm.empty() || o.full_scale != 0.0)) {
    throw ConfigError(
        fmt::format("{}: --pcm/--full-scale apply to .wav/.flac outputs only", o.output));
  }
  if (audio) {
    wo.pcm =
        o.pcm.empty() ? (out_format == acquisition::FileFormat::kFlac ? "pcm24" : "float") : o.pcm;
  }
  if (o.mat_version != "7.3" && out_format != acquisition::FileFormat::kMat) {
    throw ConfigError(fmt::format("{}: --mat-version applies to .mat outputs only", o.output));
  }
  wo.pcm_full_scale = o.full_scale;
  wo.sample_type = o.sample_type;
  wo.mat_version = o.mat_version;
  wo.csv_time_column = !o.no_time_column;
  acquisition::write_recording(o.output, rec, wo);
  if (!global.quiet && !global.json) {
    fmt::print("{} -> {}: {} frames x {} channels\n", o.input, o.output, rec.data.n_samples(),
               rec.data.n_channels());
  } else if (global.json) {
    fmt::print("{{\"input\": \"{}\", \"output\": \"{}\", \"n_frames\": {}}}\n", o.input, o.output,
               rec.data.n_samples());
  }
}

void add_convert_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<ConvertOptions>();
  auto* cmd = app.add_subcommand(
      "convert", "Convert a recording between .h5, .wav, .flac, .csv and .mat (metadata kept)");
  cmd->add_option("input", o->input, "Input recording")->required();
  cmd->add_option("output", o->output, "Output recording; format from the extension")->required();
  cmd->add_option("--pcm", o->pcm,
                  "WAV/FLAC storage: float (WAV only), pcm16, pcm24 (default float for WAV, "
                  "pcm24 for FLAC)")
      ->check(CLI::IsMember({"float", "pcm16", "pcm24"}));
  cmd->add_option("--sample-type", o->sample_type,
                  "Precision of float storage (HDF5, MAT, float WAV, CSV): float32 or float64 "
                  "(default: the input's; a float64 source stays float64)")
      ->check(CLI::IsMember({"float32", "float64"}));
  cmd->add_option("--mat-version", o->mat_version,
                  "MAT file version: 7.3 (HDF5-based, no size limit) or 5 (2 GB per variable)")
      ->check(CLI::IsMember({"7.3", "5"}));
  cmd->add_option("--full-scale", o->full_scale,
                  "PCM full scale in the channel unit (0 = from the peak, rounded up)");
  cmd->add_flag("--no-time-column", o->no_time_column, "CSV: no leading t_s column");
  cmd->add_flag("-f,--force", o->force, "Replace an existing output");
  add_read_options(cmd, o->read);
  cmd->footer(
      "WAV/FLAC/CSV outputs get a <file>.json sidecar with the full metadata; a .mat output "
      "holds it as the struct `damprig` (docs/file-format.md). .uff/.unv files are read, not "
      "written.");
  cmd->callback([o, &global] { run(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("11-convert", add_convert_command);
}  // namespace damprig::cli
