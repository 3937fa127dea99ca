// damprig record: one trial from a source URI, or a whole campaign.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_drivers.hpp"
#include "cli_outputs.hpp"
#include "cli_progress.hpp"
#include "cli_support.hpp"
#include "damprig/acquisition/campaign.hpp"
#include "damprig/acquisition/recorder.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"

namespace damprig::cli {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop = true; }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // A file-size limit must fail the write (and be reported), not kill the recorder.
  std::signal(SIGXFSZ, SIG_IGN);
}

struct RecordArgs {
  std::string source;
  std::string output;
  std::string campaign;
  std::vector<std::string> overrides;
  double duration_s = 20.0;
  double rpm = kNaN, load_n_m = kNaN;
  std::string condition, operator_name, notes, rig_id;
  int trial = 0;
  std::string damper_kind = "none", material;
  double bead_diameter_m = kNaN, fill_ratio = kNaN;
  int pinion_teeth = 0, gear_teeth = 0;
  int fdatasync_every = 0;
  std::int64_t storage_reserve_bytes = 0;
  bool unattended = false;
  bool overwrite = false;
  int threads = 0;  ///< 0 = all cores
};

std::string live_text(const acquisition::RecorderProgress& p, const std::vector<ChannelInfo>* ch) {
  std::string levels;
  for (std::size_t c = 0; c < p.running_rms.size(); ++c) {
    const std::string name =
        ch && c < ch->size() ? std::string(1, (*ch)[c].axis) : std::to_string(c);
    levels += fmt::format(" {} {:.3g}/{:.3g}", name, p.running_rms[c], p.level[c]);
  }
  return fmt::format("{:.1f}/{:.1f} s  rms/peak m/s^2:{}  lost {} dup {}", p.elapsed_s, p.target_s,
                     levels, p.frames_lost, p.duplicates);
}

nlohmann::json result_json(const acquisition::RecorderResult& r) {
  nlohmann::json gaps = nlohmann::json::array();
  for (const auto& g : r.gaps) {
    gaps.push_back(
        {{"start_index", g.start_index}, {"length", g.length}, {"cause", to_string(g.cause)}});
  }
  return {{"file", r.path.string()},
          {"frames", r.frames},
          {"frames_lost", r.frames_lost},
          {"gaps", gaps},
          {"duplicates", r.duplicates},
          {"ring_overruns", r.ring_overruns},
          {"stop", to_string(r.stop)},
          {"wall_s", r.wall_s},
          {"rms", r.rms}};
}

void warn_losses(const acquisition::RecorderResult& r) {
  if (r.frames_lost > 0) {
    log_warning(fmt::format("{}: {} samples lost in {} gaps (listed in the file's gap table)",
                            r.path.string(), r.frames_lost, r.gaps.size()));
  }
}

int run_single(const RecordArgs& a, const GlobalOptions& g) {
  if (a.output.empty()) throw ConfigError("record: -o OUT.h5 is required with a source URI");
  {
    std::vector<std::filesystem::path> inputs;
    if (a.source.rfind("file://", 0) == 0) inputs.emplace_back(a.source.substr(7));
    guard_output(a.output, OutputKind::kRecording, inputs, a.overwrite);
  }
  auto driver = driver_registry().open(a.source);
  const auto desc = driver->describe();
  RecordingMeta meta;
  meta.operating_point.rpm = a.rpm;
  meta.operating_point.load_n_m = a.load_n_m;
  meta.condition_id = a.condition;
  meta.trial = a.trial;
  meta.operator_name = a.operator_name;
  meta.notes = a.notes;
  meta.rig_id = a.rig_id;
  meta.damper.kind = a.damper_kind;
  meta.damper.material = a.material;
  meta.damper.bead_diameter_m = a.bead_diameter_m;
  meta.damper.fill_ratio = a.fill_ratio;
  meta.gears.pinion_teeth = a.pinion_teeth;
  meta.gears.gear_teeth = a.gear_teeth;
  acquisition::RecorderOptions opt;
  opt.duration_s = a.duration_s;
  opt.stop = &g_stop;
  opt.writer.fdatasync_every = a.fdatasync_every;
  opt.storage_reserve_bytes = a.storage_reserve_bytes;
  ProgressLine line(!g.quiet);
  opt.on_progress = [&](const acquisition::RecorderProgress& p) {
    line.update(p.target_s > 0 ? p.elapsed_s / p.target_s : -1.0, live_text(p, &desc.channels));
  };
  auto r = acquisition::record(*driver, a.output, meta, opt);
  line.finish();
  warn_losses(r);
  if (g.json) {
    std::cout << result_json(r).dump(2) << '\n';
  } else if (!g.quiet) {
    fmt::print(stderr, "damprig: recorded {} ({} frames, {:.1f} s, stop: {})\n", r.path.string(),
               r.frames, r.frames / desc.sample_rate_hz, to_string(r.stop));
  }
  if (r.stop == acquisition::RecorderStop::kStorageFull) {
    throw IoError(
        fmt::format("{}: recording stopped early: storage nearly full (disk space or file-size "
                    "limit); the file is closed and valid with {:.1f} s",
                    r.path.string(), r.frames / desc.sample_rate_hz));
  }
  return r.stop == acquisition::RecorderStop::kInterrupted
             ? static_cast<int>(ExitCode::kInterrupted)
             : 0;
}

int run_campaign_cmd(const RecordArgs& a, const GlobalOptions& g) {
  auto spec = acquisition::load_campaign(a.campaign, a.overrides);
  if (!a.output.empty()) spec.output_dir = a.output;
  acquisition::RecorderOptions opt;
  opt.stop = &g_stop;
  opt.writer.fdatasync_every = a.fdatasync_every;
  opt.storage_reserve_bytes = a.storage_reserve_bytes;
  ProgressLine line(!g.quiet);
  std::string trial_label;
  acquisition::CampaignCallbacks cb;
  cb.on_trial = [&](std::size_t ci, int t, int total) {
    line.finish();
    trial_label = fmt::format("{} trial {}/{}", spec.conditions[ci].id, t, spec.trials);
    if (!g.quiet) fmt::print(stderr, "damprig: {} ({} trials in all)\n", trial_label, total);
  };
  cb.on_progress = [&](const acquisition::RecorderProgress& p) {
    line.update(p.target_s > 0 ? p.elapsed_s / p.target_s : -1.0, live_text(p, nullptr));
  };
  cb.confirm_condition = [&](const acquisition::CampaignCondition& c) {
    if (a.unattended) return true;
    line.finish();
    fmt::print(stderr,
               "damprig: set the rig to condition '{}' (rpm {}, damper {}), then press Enter "
               "(q to stop): ",
               c.id, c.operating_point.rpm, c.damper.kind);
    std::string answer;
    if (!std::getline(std::cin, answer)) return false;
    return answer != "q";
  };
  cb.on_trial_done = [&](std::size_t ci, int t, int done, int total) {
    if (!g.quiet) {
      fmt::print(stderr, "damprig: {} trial {}/{} recorded ({} of {})\n", spec.conditions[ci].id, t,
                 spec.trials, done, total);
    }
  };
  const int threads = use_threads(a.threads);
  auto res = acquisition::run_campaign(spec, driver_registry(), opt, cb, a.overwrite,
                                       static_cast<std::size_t>(threads));
  line.finish();
  nlohmann::json trials = nlohmann::json::array();
  std::int64_t lost = 0;
  for (const auto& t : res.trials) {
    lost += t.frames_lost;
    trials.push_back({{"file", t.file},
                      {"condition_id", t.condition_id},
                      {"trial", t.trial},
                      {"frames", t.frames},
                      {"frames_lost", t.frames_lost},
                      {"stop", t.stop}});
  }
  if (lost > 0)
    log_warning(fmt::format("campaign {}: {} samples lost in all (see each file's gap table)",
                            spec.name, lost));
  if (g.json) {
    std::cout << nlohmann::json{{"manifest", res.manifest.string()},
                                {"trials", trials},
                                {"interrupted", res.interrupted}}
                     .dump(2)
              << '\n';
  } else if (!g.quiet) {
    fmt::print(stderr, "damprig: {} trials recorded; manifest {}\n", res.trials.size(),
               res.manifest.string());
  }
  return res.interrupted ? static_cast<int>(ExitCode::kInterrupted) : 0;
}

void add_record_command(CLI::App& app, GlobalOptions& global) {
  auto a = std::make_shared<RecordArgs>();
  auto* cmd = app.add_subcommand("record", "Record one trial from a source, or a whole campaign");
  cmd->footer(
      "Sources: siggen://?rpm=600, udp://127.0.0.1:9000, file://rec.h5, alsa://hw:1,0, "
      "rig://scene.toml\n"
      "The file is an HDF5 recording committed at least once a second; after a crash it is read\n"
      "up to the last commit by `damprig info` and h5py (open with swmr=True). Never run plain\n"
      "`h5clear -s` on such a file: it destroys the data.");
  cmd->add_option("source", a->source, "Source URI (see `damprig devices`)");
  cmd->add_option("--campaign", a->campaign, "Campaign file (configs/campaigns/*.toml)")
      ->excludes("source");
  cmd->add_option("-o,--output", a->output, "Output file (single trial) or directory (campaign)");
  cmd->add_option("--set", a->overrides, "Override a campaign key: key.path=value")
      ->allow_extra_args(false);
  cmd->add_option("--duration", a->duration_s, "Trial length in s (0 = until stopped)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--rpm", a->rpm, "Operating speed, rev/min")->check(CLI::PositiveNumber);
  cmd->add_option("--load-nm", a->load_n_m, "Load torque, N m");
  cmd->add_option("--condition", a->condition, "Condition id");
  cmd->add_option("--trial", a->trial, "Trial index within the condition");
  cmd->add_option("--operator", a->operator_name, "Operator name");
  cmd->add_option("--notes", a->notes, "Free-form notes");
  cmd->add_option("--rig", a->rig_id, "Rig id");
  cmd->add_option("--damper", a->damper_kind, "Damper kind")
      ->check(CLI::IsMember({"none", "equivalent_mass", "bolted_mass", "particles", "slug"}));
  cmd->add_option("--material", a->material, "Bead material");
  cmd->add_option("--bead-diameter-m", a->bead_diameter_m, "Bead diameter, m");
  cmd->add_option("--fill-ratio", a->fill_ratio, "Fill ratio, 0..1")->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--pinion-teeth", a->pinion_teeth, "Teeth of the driving gear");
  cmd->add_option("--gear-teeth", a->gear_teeth, "Teeth of the driven gear");
  cmd->add_option("--fdatasync-every", a->fdatasync_every,
                  "fdatasync after every N commits (power-loss safety; 0 = off)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--storage-reserve", a->storage_reserve_bytes,
                  "Stop and close the file cleanly when less than this many bytes are left on "
                  "the disk or under the file-size limit (0 = two seconds of samples + 64 KiB)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--unattended", a->unattended, "Do not prompt between conditions");
  cmd->add_option("--threads", a->threads,
                  "Campaign of a simulated or replayed source: trials recorded at once (default: "
                  "all cores); each file's samples do not depend on it. A live device records "
                  "one trial at a time")
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("-f,--force,--overwrite", a->overwrite,
                "Replace existing output files (--overwrite is the old spelling)");
  cmd->callback([a, &global] {
    install_signal_handlers();
    int rc;
    if (!a->campaign.empty()) {
      rc = run_campaign_cmd(*a, global);
    } else if (!a->source.empty()) {
      rc = run_single(*a, global);
    } else {
      throw ConfigError("record: give a source URI or --campaign FILE");
    }
    if (rc != 0)
      throw Error("recording interrupted; everything up to the stop is saved",
                  ExitCode::kInterrupted);
  });
}

}  // namespace
DAMPRIG_COMMAND("record", add_record_command);
}  // namespace damprig::cli
