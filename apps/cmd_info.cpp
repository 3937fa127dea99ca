// damprig info: what a recording holds — metadata, duration, per-channel summary, gaps and,
// for HDF5 recordings, the block table with the sample rate refitted from its host times.
#include <cmath>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_inputs.hpp"
#include "cli_support.hpp"
#include "damprig/acquisition/block_table.hpp"
#include "damprig/acquisition/channel_summary.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/recording_json.hpp"

namespace damprig::cli {
namespace {

const char* format_name(acquisition::FileFormat f) {
  switch (f) {
    case acquisition::FileFormat::kHdf5:
      return "HDF5";
    case acquisition::FileFormat::kWav:
      return "WAV";
    case acquisition::FileFormat::kFlac:
      return "FLAC";
    case acquisition::FileFormat::kCsv:
      return "CSV";
    case acquisition::FileFormat::kMat:
      return "MAT";
    case acquisition::FileFormat::kUff:
      return "UFF";
  }
  return "?";
}

std::string num(double x, const char* unit = "") {
  if (std::isnan(x)) return "-";
  return fmt::format("{:g}{}", x, unit);
}

std::string text(const std::string& s) { return s.empty() ? "-" : s; }

nlohmann::json jnum(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

nlohmann::json block_json(const acquisition::BlockTable& t, const acquisition::RateFit& f) {
  nlohmann::json j = {{"n_blocks", t.blocks.size()}, {"source_paced", t.source_paced}};
  if (f.ok) {
    j["host_fit"] = {{"rate_hz", f.rate_hz},
                     {"ppm", f.ppm},
                     {"span_s", f.span_s},
                     {"residual_rms_s", f.residual_rms_s},
                     {"residual_max_s", f.residual_max_s}};
  }
  if (f.device_ok) j["device_fit"] = {{"rate_hz", f.device_rate_hz}, {"ppm", f.device_ppm}};
  return j;
}

// One line on the block table: how many blocks and, for a paced source, the rate the host
// clock saw (a drifting device clock shows here as tens of ppm).
std::string block_line(const acquisition::BlockTable& t, const acquisition::RateFit& f) {
  if (t.blocks.empty()) return "none listed (file written whole, or by an older damprig)";
  std::string s = fmt::format("{} read from the driver", t.blocks.size());
  if (!t.source_paced) {
    s += "; source not paced, so host times show the recorder's speed, not the sample clock";
  } else if (f.ok) {
    s += fmt::format(
        "; host clock {:.3f} Hz = {:+.1f} ppm vs nominal over {:.1f} s (read "
        "jitter rms {:.3g} ms)",
        f.rate_hz, f.ppm, f.span_s, f.residual_rms_s * 1e3);
  }
  if (f.device_ok) {
    s += fmt::format("; device clock {:.3f} Hz = {:+.1f} ppm", f.device_rate_hz, f.device_ppm);
  }
  return s;
}

void run(const std::string& path, const acquisition::ReadOptions& read,
         const GlobalOptions& global) {
  const auto format = acquisition::format_from_path(path);
  const Recording rec = acquisition::read_recording(path, read);
  const auto& d = rec.data;
  const auto summaries = acquisition::summarize(d);
  std::int64_t nan_total = 0, inf_total = 0;
  for (const auto& s : summaries) {
    nan_total += s.nan_count;
    inf_total += s.inf_count;
  }
  // NaN inside declared gaps is expected; NaN elsewhere means damaged or unfaithful data.
  const std::int64_t nan_outside_gaps =
      nan_total - rec.frames_lost() * static_cast<std::int64_t>(d.n_channels());
  const bool hdf5 = format == acquisition::FileFormat::kHdf5;
  const acquisition::BlockTable blocks =
      hdf5 ? acquisition::read_block_table(path) : acquisition::BlockTable{};
  const acquisition::RateFit fit = acquisition::fit_sample_rate(blocks);

  if (global.json) {
    auto j = nlohmann::json::parse(acquisition::metadata_json(rec));
    j["file"] = path;
    j["file_format"] = format_name(format);
    j["duration_s"] = d.duration_s();
    j["frames_lost"] = rec.frames_lost();
    j["nan_count"] = nan_total;
    j["inf_count"] = inf_total;
    j["nan_outside_gaps"] = nan_outside_gaps;
    if (hdf5) j["block_table"] = block_json(blocks, fit);
    auto& cs = j["channel_summary"] = nlohmann::json::array();
    for (std::size_t c = 0; c < d.n_channels(); ++c) {
      const auto& s = summaries[c];
      cs.push_back({{"name", d.info(c).name},
                    {"unit", d.info(c).unit},
                    {"min", jnum(s.min)},
                    {"max", jnum(s.max)},
                    {"mean", jnum(s.mean)},
                    {"rms", jnum(s.rms)},
                    {"peak", jnum(s.peak)},
                    {"nan_count", s.nan_count},
                    {"inf_count", s.inf_count}});
    }
    fmt::print("{}\n", j.dump(2));
    return;
  }
  const auto& m = rec.meta;
  fmt::print("file       {} ({})\n", path, format_name(format));
  fmt::print("samples    {} frames x {} channels at {:g} Hz = {:.6g} s, first index {}\n",
             d.n_samples(), d.n_channels(), d.sample_rate_hz(), d.duration_s(),
             d.first_sample_index());
  fmt::print("start      {}\n", text(m.start_time_utc));
  fmt::print("rig        {}  campaign {}  condition {}  trial {}\n", text(m.rig_id),
             text(m.campaign), text(m.condition_id), m.trial);
  fmt::print("operating  rpm {}  load {}  power {}\n", num(m.operating_point.rpm),
             num(m.operating_point.load_n_m, " N m"), num(m.operating_point.power_w, " W"));
  fmt::print("gears      pinion {}  gear {}  rpm shaft {}  mesh {}\n", m.gears.pinion_teeth,
             m.gears.gear_teeth, m.gears.rpm_shaft,
             num(m.gears.mesh_frequency_hz(m.operating_point.rpm), " Hz"));
  fmt::print("damper     {}  material {}  bead {}  fill {}  holes {}\n", m.damper.kind,
             text(m.damper.material), num(m.damper.bead_diameter_m, " m"), num(m.damper.fill_ratio),
             m.damper.holes);
  fmt::print("axes       horizontal {}  vertical {}  axial {}\n", m.axes.horizontal,
             m.axes.vertical, m.axes.axial);
  fmt::print("source     {}\n", text(m.source));
  fmt::print("software   {} ({})\n", text(m.software_version), text(m.git_hash));
  if (!m.operator_name.empty()) fmt::print("operator   {}\n", m.operator_name);
  if (!m.notes.empty()) fmt::print("notes      {}\n", m.notes);
  for (const auto& [k, v] : m.extra) fmt::print("extra      {} = {}\n", k, v);
  fmt::print("\n{:<10} {:<7} {:>12} {:>12} {:>12} {:>12} {:>8} {:>6}\n", "channel", "unit", "min",
             "max", "rms", "peak", "NaN", "Inf");
  for (std::size_t c = 0; c < d.n_channels(); ++c) {
    const auto& s = summaries[c];
    fmt::print("{:<10} {:<7} {:>12.6g} {:>12.6g} {:>12.6g} {:>12.6g} {:>8} {:>6}\n", d.info(c).name,
               d.info(c).unit, s.min, s.max, s.rms, s.peak, s.nan_count, s.inf_count);
  }
  if (rec.gaps.empty()) {
    fmt::print("\ngaps       none\n");
  } else {
    fmt::print("\ngaps       {} ({} frames lost)\n", rec.gaps.size(), rec.frames_lost());
    for (const auto& g : rec.gaps) {
      fmt::print("  [{}, {}) {} frames, {}\n", g.start_index, g.start_index + g.length, g.length,
                 to_string(g.cause));
    }
  }
  if (hdf5) fmt::print("blocks     {}\n", block_line(blocks, fit));
  if (nan_outside_gaps > 0 || inf_total > 0) {
    fmt::print("non-finite {} NaN outside declared gaps, {} Inf\n",
               std::max<std::int64_t>(nan_outside_gaps, 0), inf_total);
  }
}

void add_info_command(CLI::App& app, GlobalOptions& global) {
  auto path = std::make_shared<std::string>();
  auto read = std::make_shared<acquisition::ReadOptions>();
  auto* cmd = app.add_subcommand(
      "info", "Print a recording's metadata, duration, channel summary and gaps");
  cmd->add_option("file", *path, "Recording (.h5, .wav, .flac, .csv)")->required();
  cmd->footer(
      "A recording whose writer was killed is read up to its last committed sample.\n"
      "Never run `h5clear -s` on such a file: it truncates SWMR files and loses the data.");
  add_read_options(cmd, *read);
  cmd->callback([path, read, &global] { run(*path, *read, global); });
}

}  // namespace
DAMPRIG_COMMAND("10-info", add_info_command);
}  // namespace damprig::cli
