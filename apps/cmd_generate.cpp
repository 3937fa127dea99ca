// damprig generate: a synthetic gear-vibration recording with a known spectrum.
#include <cmath>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_outputs.hpp"
#include "cli_support.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/recording_writer.hpp"
#include "damprig/acquisition/signal_generator.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/version.hpp"

namespace damprig::cli {
namespace {

struct GenerateOptions {
  std::string output;
  double tacho = 0.0;  ///< key-phasor pulses per revolution; 0 = no tacho channel
  bool force = false;
  double duration_s = 10.0;
  double rate_hz = 5120.0;
  double rpm = 1500.0;
  int teeth = 23;
  int gear_teeth = 0;
  double mesh_amplitude = 1.0;
  int sidebands = 2;
  double sideband_ratio = 0.2;
  double noise = 0.05;
  double pink = 0.0;
  std::uint64_t seed = 1;
  std::string rig = "siggen";
  std::string condition;
  int trial = 1;
  std::string damper = "none";
  std::string pcm;
  double full_scale = 0.0;
  bool no_time_column = false;
};

void run(const GenerateOptions& o, const GlobalOptions& global) {
  if (!(o.duration_s > 0 && std::isfinite(o.duration_s))) {
    throw ConfigError(fmt::format("--duration {}: must be > 0 s", o.duration_s));
  }
  acquisition::SignalSpec spec;
  spec.sample_rate_hz = o.rate_hz;
  spec.mesh.rpm = o.rpm;
  spec.mesh.teeth = o.teeth;
  spec.mesh.harmonic_amplitudes_m_per_s2 = {o.mesh_amplitude, 0.5 * o.mesh_amplitude,
                                            0.25 * o.mesh_amplitude};
  spec.mesh.sidebands = o.sidebands;
  spec.mesh.sideband_ratio = o.sideband_ratio;
  spec.seed = o.seed;
  for (auto& ax : spec.axes) {
    ax.white_noise_rms_m_per_s2 = o.noise;
    ax.pink_noise_rms_m_per_s2 = o.pink;
  }
  if (o.tacho > 0) {
    spec.tacho_pulses_per_rev = o.tacho;
    spec.axes.push_back({'t', {}, 0.0});
  }

  acquisition::SignalGenerator gen(spec);

  RecordingMeta meta;
  std::tie(meta.start_time_utc, meta.start_time_unix_ns) = utc_now();
  meta.rig_id = o.rig;
  meta.condition_id = o.condition.empty() ? fmt::format("rpm{}", o.rpm) : o.condition;
  meta.trial = o.trial;
  meta.source = "siggen://";
  meta.operating_point.rpm = o.rpm;
  meta.damper.kind = o.damper;
  meta.gears.pinion_teeth = o.teeth;
  meta.gears.gear_teeth = o.gear_teeth;
  meta.gears.rpm_shaft = "input";
  meta.software_version = kVersion;
  meta.git_hash = kGitHash;
  meta.config_toml = fmt::format(
      "# damprig generate\nsample_rate_hz = {}\nduration_s = {}\nrpm = {}\nteeth = {}\n"
      "mesh_amplitude_m_per_s2 = {}\nsidebands = {}\nsideband_ratio = {}\n"
      "white_noise_rms_m_per_s2 = {}\npink_noise_rms_m_per_s2 = {}\nseed = {}\n",
      o.rate_hz, o.duration_s, o.rpm, o.teeth, o.mesh_amplitude, o.sidebands, o.sideband_ratio,
      o.noise, o.pink, o.seed);
  const auto n_total = static_cast<std::int64_t>(std::llround(o.duration_s * o.rate_hz));
  const auto format = acquisition::format_from_path(o.output);
  guard_output(o.output, OutputKind::kRecording, {}, o.force);

  if (format == acquisition::FileFormat::kHdf5) {
    if (!o.pcm.empty() || o.full_scale != 0.0) {
      throw ConfigError("--pcm/--full-scale apply to .wav/.flac outputs only");
    }
    // Streamed through the SWMR writer: memory stays one block whatever the duration.
    const std::filesystem::path out(o.output);
    const auto tmp = out.parent_path() / ("." + out.filename().string() + ".partial");
    try {
      acquisition::RecordingWriterOptions wopt;
      // Synthetic data can be regenerated: no power-loss durability needed.
      wopt.fdatasync_every = 0;
      acquisition::RecordingWriter w(tmp, meta, gen.channels(), o.rate_hz, 0, wopt);
      SignalBlock block(gen.channels(), 4096, o.rate_hz);
      std::int64_t done = 0;
      while (done < n_total) {
        const auto k = static_cast<std::size_t>(std::min<std::int64_t>(4096, n_total - done));
        if (k != block.n_samples()) block.resize(k);
        gen.fill(block);
        w.append(block);
        done += static_cast<std::int64_t>(k);
      }
      w.close();
    } catch (const acquisition::StorageError& e) {
      // Synthetic samples can be generated again: the partial file goes.
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw IoError(fmt::format("{}: not written: {} after {} frames; the partial file was removed",
                                o.output, e.cause, e.frames_committed));
    } catch (...) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw;
    }
    std::error_code ec;
    std::filesystem::rename(tmp, out, ec);
    if (ec) throw IoError(fmt::format("{}: cannot rename into place: {}", o.output, ec.message()));
  } else {
    Recording rec;
    rec.meta = meta;
    rec.data = gen.next(static_cast<std::size_t>(n_total));
    acquisition::WriteOptions wo;
    wo.pcm = o.pcm.empty() ? (format == acquisition::FileFormat::kFlac ? "pcm24" : "float") : o.pcm;
    wo.pcm_full_scale = o.full_scale;
    wo.csv_time_column = !o.no_time_column;
    acquisition::write_recording(o.output, rec, wo);
  }
  const double f_mesh = o.teeth * o.rpm / 60.0;
  if (global.json) {
    fmt::print("{}\n",
               nlohmann::json{{"output", o.output},
                              {"n_frames", n_total},
                              {"sample_rate_hz", o.rate_hz},
                              {"mesh_frequency_hz", f_mesh},
                              {"expected_rms_m_per_s2",
                               {gen.expected_rms(0), gen.expected_rms(1), gen.expected_rms(2)}}}
                   .dump());
  } else if (!global.quiet) {
    fmt::print("wrote {}: {} frames ({} s at {} Hz), gear mesh {} Hz\n", o.output, n_total,
               static_cast<double>(n_total) / o.rate_hz, o.rate_hz, f_mesh);
  }
}

void add_generate_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<GenerateOptions>();
  auto* cmd = app.add_subcommand(
      "generate", "Write a synthetic gear-vibration recording (.h5, .wav, .flac, .csv)");
  cmd->add_option("-o,--output", o->output, "Output file; format from the extension")->required();
  cmd->add_flag("-f,--force", o->force, "Replace an existing recording");
  cmd->add_option("--duration", o->duration_s, "Length in s")->capture_default_str();
  cmd->add_option("--rate", o->rate_hz, "Sample rate in Hz")->capture_default_str();
  cmd->add_option("--rpm", o->rpm, "Input shaft speed in rev/min")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--teeth", o->teeth, "Teeth of the input (pinion) gear")->capture_default_str();
  cmd->add_option("--gear-teeth", o->gear_teeth, "Teeth of the output gear (metadata)");
  cmd->add_option("--tacho", o->tacho,
                  "Add a key-phasor channel with this many pulses per input-shaft revolution")
      ->check(CLI::Range(1.0, 1000.0));
  cmd->add_option("--mesh-amplitude", o->mesh_amplitude,
                  "Amplitude of the first mesh harmonic on x, m/s^2 (y 0.6x, z 0.3x)")
      ->capture_default_str();
  cmd->add_option("--sidebands", o->sidebands, "Shaft-order sidebands per side")
      ->capture_default_str();
  cmd->add_option("--sideband-ratio", o->sideband_ratio, "Amplitude ratio per sideband order")
      ->capture_default_str();
  cmd->add_option("--noise", o->noise, "White noise RMS per axis, m/s^2")->capture_default_str();
  cmd->add_option("--pink", o->pink, "Pink noise RMS per axis, m/s^2")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Noise seed")->capture_default_str();
  cmd->add_option("--rig", o->rig, "Rig id (metadata)")->capture_default_str();
  cmd->add_option("--condition", o->condition, "Condition id (default rpm<R>)");
  cmd->add_option("--trial", o->trial, "Trial index")->capture_default_str();
  cmd->add_option("--damper", o->damper, "Damper kind: none|equivalent_mass|particles|slug")
      ->check(CLI::IsMember({"none", "equivalent_mass", "bolted_mass", "particles", "slug"}))
      ->capture_default_str();
  cmd->add_option("--pcm", o->pcm, "WAV/FLAC storage: float (WAV), pcm16, pcm24")
      ->check(CLI::IsMember({"float", "pcm16", "pcm24"}));
  cmd->add_option("--full-scale", o->full_scale,
                  "PCM full scale in m/s^2 (0 = from the peak, rounded up)");
  cmd->add_flag("--no-time-column", o->no_time_column, "CSV: no leading t_s column");
  cmd->callback([o, &global] { run(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("20-generate", add_generate_command);
}  // namespace damprig::cli
