// damprig frf: H1, H2 and coherence of a hammer (or shaker) test recording with a force
// channel, written as the FRF file identify reads. Wiring only: damprig::analysis::estimate_frf.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_measured.hpp"
#include "cli_outputs.hpp"
#include "cli_support.hpp"
#include "damprig/analysis/frf.hpp"

namespace damprig::cli {
namespace {

struct FrfCommandOptions {
  FrfInput input;
  std::string output;
  bool force = false;
};

void run_frf(const FrfCommandOptions& o, const GlobalOptions& global) {
  if (!o.output.empty()) {
    guard_output(o.output, OutputKind::kDocument, {o.input.path}, o.force);
  }
  const analysis::FrequencyResponse r = load_frf(o.input);
  if (!o.output.empty()) {
    analysis::write_frf_csv(o.output, r, fmt::format("damprig frf {}", o.input.path));
  }
  // The strongest resonances the test saw: local maxima of |H1| with coherence above 0.8.
  nlohmann::json peaks = nlohmann::json::array();
  for (std::size_t k = 2; k + 2 < r.h1.size(); ++k) {
    const double a = std::abs(r.h1[k]);
    if (!(a > std::abs(r.h1[k - 1]) && a >= std::abs(r.h1[k + 1]) &&
          a > std::abs(r.h1[k - 2]) && a >= std::abs(r.h1[k + 2])))
      continue;
    if (r.coherence.size() == r.h1.size() && !(r.coherence[k] > 0.8)) continue;
    peaks.push_back({{"frequency_hz", r.frequency_hz[k]}, {"magnitude", a},
                     {"coherence", r.coherence.empty() ? NAN : r.coherence[k]}});
  }
  std::sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) {
    return a["magnitude"].template get<double>() > b["magnitude"].template get<double>();
  });
  if (peaks.size() > 8) peaks.erase(peaks.begin() + 8, peaks.end());
  nlohmann::json j = {{"input", o.input.path},     {"estimator", r.estimator},
                      {"averages", r.averages},    {"rejected", r.rejected},
                      {"bins", r.h1.size()},       {"df_hz", r.frequency_hz[1] - r.frequency_hz[0]},
                      {"exponential_tau_s", r.exponential_tau_s}, {"peaks", peaks}};
  if (!o.output.empty()) j["output"] = o.output;
  if (global.json) {
    fmt::print("{}\n", j.dump());
    return;
  }
  if (global.quiet) return;
  if (r.averages > 0) {
    fmt::print("{}: {} estimate, {} averages ({} refused), df {:.4g} Hz{}\n", o.input.path,
               r.estimator, r.averages, r.rejected, j["df_hz"].get<double>(),
               r.exponential_tau_s > 0
                   ? fmt::format(", exponential window tau {:.4g} s", r.exponential_tau_s)
                   : std::string());
  } else {
    // Read from a file (UFF, FRF CSV): its averages are not known.
    fmt::print("{}: FRF read ({}), {} bins, df {:.4g} Hz\n", o.input.path, r.estimator,
               r.h1.size(), j["df_hz"].get<double>());
  }
  const bool coherent = r.coherence.size() == r.h1.size();
  fmt::print("strongest resonances (|H1| local maxima{}):\n",
             coherent ? ", coherence > 0.8" : "; the file gives no coherence");
  for (const auto& p : peaks) {
    if (coherent) {
      fmt::print("  {:8.1f} Hz  |H1| {:.4g}  coherence {:.3f}\n", p["frequency_hz"].get<double>(),
                 p["magnitude"].get<double>(), p["coherence"].get<double>());
    } else {
      fmt::print("  {:8.1f} Hz  |H1| {:.4g}\n", p["frequency_hz"].get<double>(),
                 p["magnitude"].get<double>());
    }
  }
  if (!o.output.empty()) fmt::print("FRF: {}\n", o.output);
}

void add_frf_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<FrfCommandOptions>();
  o->input.spec.method = "impacts";
  auto* cmd = app.add_subcommand(
      "frf", "H1, H2 and coherence of a hammer or shaker test (a recording with a force channel)");
  cmd->add_option("recording", o->input.path, "Recording with a force channel (unit N), an FRF file (.csv) or a UFF58 file (.uff/.unv) "
                  "holding FRFs")
      ->required()
      ->check(existing_input());
  cmd->add_option("-o,--output", o->output, "FRF file to write (.csv), the one identify --frf reads");
  cmd->add_flag("-f,--force", o->force, "Replace an existing FRF file");
  cmd->add_option("--force-channel", o->input.force_channel,
                  "Name of the force channel (default: the channel in N)");
  cmd->add_option("--response-channel", o->input.response_channel,
                  "Name or axis letter of the response (default: the vertical axis; in a UFF file "
                  "the response DOF, e.g. n7_+y)");
  cmd->add_option("--method", o->input.spec.method,
                  "impacts (one record per hammer hit, the default) or welch (continuous excitation)")
      ->check(CLI::IsMember({"impacts", "welch"}));
  cmd->add_option("--record", o->input.record_s, "impacts: record per hit, s")
      ->check(CLI::Range(0.01, 100.0));
  cmd->add_option("--trigger", o->input.spec.trigger_fraction,
                  "impacts: trigger level, fraction of the peak force")
      ->check(CLI::Range(0.001, 0.999));
  cmd->add_option("--pre-trigger", o->input.spec.pre_trigger_s, "impacts: kept before the hit, s")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--force-window", o->input.spec.force_window_s,
                  "impacts: force window after the trigger, s")
      ->check(CLI::Range(1e-5, 10.0));
  cmd->add_option("--decay", o->input.spec.response_decay,
                  "impacts: exponential window's value at the record end (1 = none)")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_option("--nperseg", o->input.spec.welch.nperseg, "welch: segment length, samples")
      ->check(CLI::Range(8, 1 << 24));
  cmd->add_option("--noverlap", o->input.spec.welch.noverlap, "welch: overlap, samples");
  cmd->footer("Exit codes: 3 bad options, 4 unreadable file, 5 bad data (no force channel, no "
              "usable hit).");
  cmd->callback([o, &global] { run_frf(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("46-frf", add_frf_command);
}  // namespace damprig::cli
