// damprig sensor-sim: a network tri-axial sensor for people without one.
#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_drivers.hpp"
#include "cli_support.hpp"
#include "damprig/acquisition/udp_sensor.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::cli {
namespace {

struct SimArgs {
  std::string to = "127.0.0.1:9000";
  std::string from = "siggen://";
  double duration_s = 20.0;
  bool fast = false;
  acquisition::FaultPlan faults;
  double jitter_ms = 0.0;
  std::string format = "float32";
  double counts_per_unit = 1000.0;
  int frames_per_message = 100;
  int stream_id = 1;
};

void add_sensor_sim_command(CLI::App& app, GlobalOptions& global) {
  auto a = std::make_shared<SimArgs>();
  auto* cmd = app.add_subcommand("sensor-sim",
                                 "Emulate a network tri-axial sensor (ACC1 frames over UDP) with "
                                 "injected loss, duplication, reordering, jitter and restarts");
  cmd->add_option("--to", a->to, "Receiver HOST:PORT")->capture_default_str();
  cmd->add_option("--from", a->from, "Sample source: a siggen:// URI or file://REC")
      ->capture_default_str();
  cmd->add_option("--duration", a->duration_s,
                  "Seconds of signal to send (0 = the source's length)")
      ->capture_default_str();
  cmd->add_flag("--fast", a->fast, "Send as fast as possible instead of in real time");
  cmd->add_option("--loss", a->faults.loss, "Probability a message is lost")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--duplicate", a->faults.duplicate, "Probability a message is sent twice")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--reorder", a->faults.reorder, "Probability a message swaps with the next")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--jitter-ms", a->jitter_ms, "Uniform send delay in [0, ms]")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--restart-after", a->faults.restart_after_messages,
                  "Restart the sensor's index after N messages");
  cmd->add_option("--seed", a->faults.seed, "Seed of the fault pattern");
  cmd->add_option("--format", a->format, "Sample format")
      ->check(CLI::IsMember({"float32", "int16", "int24", "int32"}))
      ->capture_default_str();
  cmd->add_option("--counts-per-unit", a->counts_per_unit, "Integer formats: counts per m/s^2")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--frames-per-message", a->frames_per_message, "Frames per datagram")
      ->check(CLI::Range(1, 236));
  cmd->add_option("--stream-id", a->stream_id, "Sensor id in the frames");
  cmd->callback([a, &global] {
    acquisition::EmulatorConfig cfg;
    const auto colon = a->to.rfind(':');
    if (colon == std::string::npos)
      throw ConfigError(fmt::format("--to {}: expected HOST:PORT", a->to));
    cfg.host = a->to.substr(0, colon);
    cfg.port = std::stoi(a->to.substr(colon + 1));
    cfg.paced = !a->fast;
    cfg.faults = a->faults;
    cfg.faults.jitter_s = a->jitter_ms * 1e-3;
    cfg.stream_id = static_cast<std::uint32_t>(a->stream_id);
    cfg.frames_per_message = static_cast<std::uint16_t>(a->frames_per_message);
    cfg.counts_per_unit = a->counts_per_unit;
    const std::map<std::string, acquisition::SampleFormat> formats = {
        {"float32", acquisition::SampleFormat::kFloat32},
        {"int16", acquisition::SampleFormat::kInt16},
        {"int24", acquisition::SampleFormat::kInt24},
        {"int32", acquisition::SampleFormat::kInt32}};
    cfg.format = formats.at(a->format);
    // The emulator itself reads as fast as it can; it paces its own sends.
    auto source = driver_registry().open(a->from);
    const auto desc = source->describe();
    const auto limit =
        a->duration_s > 0
            ? static_cast<std::int64_t>(std::llround(a->duration_s * desc.sample_rate_hz))
            : -1;
    std::int64_t sent = 0;
    source->start();
    auto rep = acquisition::run_sensor_emulator(
        cfg,
        [&](SignalBlock& b) {
          if (limit >= 0 && sent >= limit) return false;
          for (;;) {
            auto r = source->read(b, std::chrono::milliseconds(1000));
            if (r.status == ReadStatus::kEndOfStream || r.status == ReadStatus::kDisconnected)
              return false;
            if (b.n_samples() > 0) break;
          }
          if (limit >= 0 && sent + static_cast<std::int64_t>(b.n_samples()) > limit) {
            b = b.slice(0, static_cast<std::size_t>(limit - sent));
          }
          sent += static_cast<std::int64_t>(b.n_samples());
          return true;
        },
        desc.channels, desc.sample_rate_hz);
    source->stop();
    if (global.json) {
      nlohmann::json lost = nlohmann::json::array();
      for (const auto& g : rep.lost)
        lost.push_back({{"start_index", g.start_index}, {"length", g.length}});
      std::cout << nlohmann::json{{"messages", rep.messages},
                                  {"frames", rep.frames},
                                  {"sent", rep.sent},
                                  {"lost", lost},
                                  {"duplicated", rep.duplicated},
                                  {"reordered", rep.reordered},
                                  {"restart_at_frame", rep.restart_at_frame}}
                       .dump(2)
                << '\n';
    } else if (!global.quiet) {
      fmt::print(
          stderr,
          "damprig: sent {} frames in {} messages to {} ({} lost, {} duplicated, {} reordered)\n",
          rep.frames, rep.messages, a->to, rep.lost.size(), rep.duplicated, rep.reordered);
    }
  });
}

void add_devices_command(CLI::App& app, GlobalOptions& global) {
  auto* cmd = app.add_subcommand("devices", "List the source drivers and their URI schemes");
  cmd->callback([&global] {
    const auto schemes = driver_registry().schemes();
    if (global.json) {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& [s, d] : schemes) j.push_back({{"scheme", s + "://"}, {"summary", d}});
      std::cout << j.dump(2) << '\n';
      return;
    }
    for (const auto& [s, d] : schemes) fmt::print("{:<10} {}\n", s + "://", d);
  });
}

}  // namespace
DAMPRIG_COMMAND("sensor-sim", add_sensor_sim_command);
DAMPRIG_COMMAND("devices", add_devices_command);
}  // namespace damprig::cli
