// damprig calibrate: fit bead restitution and friction to measured features with a
// Gaussian-process emulator of the scene's simulator; threads on one machine, or ranks under
// `mpirun` (rank 0 searches, the others run the model). Wiring only: the engine is
// damprig::calibration.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_measured.hpp"
#include "cli_outputs.hpp"
#include "cli_support.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/calibration/calibrator.hpp"
#include "damprig/calibration/evaluator.hpp"
#include "damprig/calibration/propose.hpp"
#include "damprig/calibration/recording_features.hpp"
#include "damprig/calibration/result_json.hpp"
#include "damprig/calibration/scene_simulator.hpp"
#include "damprig/calibration/sha256.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/version.hpp"

namespace damprig::cli {
namespace {

namespace cal = damprig::calibration;
namespace fs = std::filesystem;

struct CalibrateOptions {
  std::string scene;
  std::vector<std::string> measured;
  std::string fit = "restitution_pw,friction_pw";
  std::vector<std::string> bounds;
  std::string level;
  std::string low_level;
  std::vector<std::string> low_set;
  int high_evaluations = 16;
  int high_initial_points = 0;
  int high_replicates = 2;
  int verify_spread = 0;
  int evaluations = 150;
  int threads = 0;
  bool resume = false;
  std::string log;
  std::string output;
  std::string scene_out;
  std::uint64_t seed = 1;
  double discrepancy = 0.05;
  double student_dof = 4.0;
  int initial_points = 0;
  int replicates = 2;
  int batch = 10;
  int stop_after = -1;
  std::string emit_truth;
  int trials = 5;
  bool force = false;
  std::string propose;
  std::vector<double> candidate_rpm;
};

cal::ParameterValues parse_truth(const std::string& text) {
  cal::ParameterValues v;
  std::size_t start = 0;
  while (start < text.size()) {
    const auto end = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, end - start);
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      throw ConfigError(fmt::format("--emit-measured '{}': must be name=value,...", text));
    (void)cal::default_parameter(item.substr(0, eq));
    try {
      v.emplace_back(item.substr(0, eq), std::stod(item.substr(eq + 1)));
    } catch (const std::exception&) {
      throw ConfigError(
          fmt::format("--emit-measured '{}': '{}' is not a number", text, item.substr(eq + 1)));
    }
    start = end + 1;
  }
  return v;
}

std::string format_duration(double s) {
  if (s < 0) return "?";
  if (s < 90) return fmt::format("{:.0f} s", s);
  if (s < 5400) return fmt::format("{:.0f} min", s / 60);
  return fmt::format("{:.1f} h", s / 3600);
}

// --propose: which candidate speed's recording would shrink the fit's intervals most.
void run_propose(const CalibrateOptions& o, const GlobalOptions& global) {
  guard_output(o.output, OutputKind::kDocument, {o.scene, o.propose}, o.force);
  nlohmann::json fit_json;
  {
    std::ifstream in(o.propose);
    if (!in) throw IoError(fmt::format("{}: cannot read the calibration result", o.propose));
    try {
      fit_json = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      throw DataError(fmt::format("{}: not a calibration result: {}", o.propose, e.what()));
    }
  }
  cal::CurrentFit fit;
  std::vector<std::string> names;
  try {
    for (const auto& p : fit_json.at("parameters")) {
      cal::ParameterSpec s;
      s.name = p.at("name").get<std::string>();
      s.lo = p.at("prior_low").get<double>();
      s.hi = p.at("prior_high").get<double>();
      fit.parameters.push_back(s);
      fit.estimate.push_back(p.at("estimate").get<double>());
      fit.sd.push_back(p.at("sd").get<double>());
      names.push_back(s.name);
    }
    if (fit_json.contains("correlation"))
      fit.correlation =
          fit_json["correlation"].at("matrix").get<std::vector<std::vector<double>>>();
    fit.discrepancy_fraction = fit_json.at("likelihood").at("discrepancy_fraction").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw DataError(fmt::format("{}: not a complete calibration result ({})", o.propose, e.what()));
  }
  const ConfigDocument scene = load_config_file(o.scene);
  cal::SceneSimulatorOptions so;
  so.scene_path = o.scene;
  so.fitted = names;
  so.rpm_override = o.candidate_rpm;
  so.level = o.level.empty() ? fit_json.value("model_level", std::string()) : o.level;
  if (so.level->empty()) so.level.reset();
  const auto built = cal::make_scene_simulator(scene, so);
  auto evaluator = cal::make_thread_pool_evaluator(*built.simulator, names, use_threads(o.threads));
  cal::ProposalOptions po;
  po.trials = o.trials;
  po.seed = o.seed;
  log_info(fmt::format("proposing among {} candidate speeds at level {} ({} runs)",
                       o.candidate_rpm.size(), built.level,
                       (2 * names.size() + 1) * static_cast<std::size_t>(po.replicates)));
  const auto proposals = cal::propose_conditions(*built.simulator, fit, po, *evaluator);
  nlohmann::json j;
  j["format"] = "damprig-proposals";
  j["version"] = 1;
  j["fit"] = o.propose;
  j["model_level"] = built.level;
  j["trials"] = po.trials;
  j["method"] = fmt::format(
      "linearised at the estimate: Fisher information of each candidate's features (gradients "
      "by +-{:g} prior widths, run-to-run sd from {} seeds) added to the fit's posterior",
      po.step, po.replicates);
  for (const auto& p : proposals) {
    nlohmann::json q{{"condition", p.condition},
                     {"mean_shrinkage", p.mean_shrinkage},
                     {"best_feature", p.best_feature},
                     {"failed_runs", p.failed_runs}};
    for (std::size_t k = 0; k < names.size(); ++k) q["shrinkage"][names[k]] = p.shrinkage[k];
    j["proposals"].push_back(std::move(q));
  }
  {
    std::ofstream f(o.output);
    f << j.dump(2) << "\n";
    if (!f) throw IoError(fmt::format("{}: cannot write the proposals", o.output));
  }
  if (global.json) {
    fmt::print("{}\n", j.dump());
    return;
  }
  if (global.quiet) return;
  fmt::print(
      "what to record next ({} trials each, level {}): expected shrinkage of the {:.0f} % "
      "intervals\n",
      po.trials, built.level, 100 * fit_json.value("ci_level", 0.9));
  std::string head = fmt::format("  {:<10}", "condition");
  for (const auto& n : names) head += fmt::format(" {:>15}", n);
  fmt::print("{}  {:>6}  most informative feature\n", head, "mean");
  for (const auto& p : proposals) {
    std::string line = fmt::format("  {:<10}", p.condition);
    for (double s : p.shrinkage) line += fmt::format(" {:>14.0f}%", 100 * s);
    fmt::print("{}  {:>5.0f}%  {}\n", line, 100 * p.mean_shrinkage, p.best_feature);
  }
  fmt::print("proposals: {}\n", o.output);
}

void run(const CalibrateOptions& o, const GlobalOptions& global) {
  const auto session = cal::mpi_init(nullptr, nullptr);
  const cal::MpiScope mpi_scope(session);
  if (!o.propose.empty()) {
    if (o.candidate_rpm.empty())
      throw ConfigError("calibrate --propose: --candidate-rpm lists the speeds to weigh");
    if (session.available)
      throw ConfigError(
          "calibrate --propose runs in one process (threads); start it without mpirun");
    run_propose(o, global);
    return;
  }
  if (o.low_level.empty() && !o.low_set.empty())
    throw ConfigError(
        "calibrate --low-set: applies to the cheap level of --low-level, which is not given "
        "(a scene's cheap_level takes its cheap_set)");
  {
    std::vector<fs::path> inputs{o.scene};
    for (const auto& m : o.measured) inputs.emplace_back(m);
    guard_output(o.output, OutputKind::kDocument, inputs, o.force || o.resume);
    if (!o.scene_out.empty()) guard_output(o.scene_out, OutputKind::kDocument, inputs, true);
  }

  const ConfigDocument scene = load_config_file(o.scene);
  cal::SceneSimulatorOptions so;
  so.scene_path = o.scene;
  if (!o.level.empty()) so.level = o.level;
  const auto params = cal::parse_parameters(o.fit, o.bounds);
  for (const auto& p : params) so.fitted.push_back(p.name);
  std::vector<std::string> names = so.fitted;
  const auto built = cal::make_scene_simulator(scene, so);
  const cal::Simulator& sim = *built.simulator;
  // Two levels: the cheap one runs the design, the expensive one (the selector's or --level)
  // a nested few of it; co-kriging joins them.
  std::optional<cal::SimulatorChoice> low;
  std::vector<const cal::Simulator*> levels{&sim};
  // The cheap level: --low-level, else the one the scene names when the fit runs at a DEM
  // level (a design of cheap runs under a few DEM ones is what a DEM fit costs minutes for,
  // not hours); --low-level none fits at one level.
  std::string low_level = o.low_level;
  std::vector<std::string> low_set = o.low_set;
  bool from_scene = false;
  if (low_level.empty() && !built.cheap_level.empty() &&
      (built.level == "dem2d" || built.level == "dem3d") && o.emit_truth.empty() &&
      o.propose.empty()) {
    low_level = built.cheap_level;
    low_set = built.cheap_set;
    from_scene = true;
  }
  if (low_level == "none") {
    if (!low_set.empty())
      throw ConfigError(
          "calibrate --low-set: --low-level none fits at one level, with no cheap level to set");
    low_level.clear();
  }
  if (!low_level.empty()) {
    auto lo = so;
    lo.level = low_level;
    lo.allow_unseen = true;
    lo.set = low_set;
    low = cal::make_scene_simulator(scene, lo);
    if (low->level == built.level && low_set.empty()) {
      throw ConfigError(
          fmt::format("{} {}: the expensive level is {} too; a two-level fit needs a cheaper "
                      "level below it, or --low-set to make the same level cheaper",
                      from_scene ? o.scene + ": calibration.cheap_level =" : "--low-level",
                      low_level, built.level));
    }
    levels = {low->simulator.get(), &sim};
    if (from_scene && !global.quiet && !global.json) {
      fmt::print(stderr,
                 "damprig: two levels: the scene's cheap level {}{} under {} (--low-level none "
                 "fits at {} alone)\n",
                 low_level,
                 low_set.empty() ? std::string() : fmt::format(" ({})", fmt::join(low_set, ", ")),
                 built.level, built.level);
    }
  }
  const std::string level_text = low ? low->level + " + " + built.level : built.level;

  // Synthetic twin: features of the scene's simulator at a known truth, as a measurement.
  if (!o.emit_truth.empty()) {
    if (session.rank != 0) return;
    auto data = cal::synthetic_measurement(sim, parse_truth(o.emit_truth), o.trials, o.seed);
    cal::write_measured_features(o.output, data);
    if (!global.quiet) {
      fmt::print(stderr, "damprig: {} trials of {} features at level {} written to {}\n", o.trials,
                 data.features.size(), built.level, o.output);
    }
    return;
  }
  if (o.measured.empty())
    throw ConfigError("calibrate: --measured is required (or --emit-measured)");

  if (session.available && session.rank != 0) {
    cal::mpi_worker_loop(levels, names);
    return;
  }

  const cal::MeasuredData measured = load_measured(o.measured, sim);
  cal::CalibrationOptions co;
  co.parameters = params;
  co.likelihood.discrepancy_fraction = o.discrepancy;
  co.likelihood.student_dof = o.student_dof;
  co.initial_points = o.initial_points;
  co.initial_replicates = o.replicates;
  co.batch_size = o.batch;
  co.max_evaluations = o.evaluations;
  co.seed = o.seed;
  co.resume = o.resume;
  co.stop_after_new = o.stop_after;
  if (low) {
    co.high_evaluations = o.high_evaluations;
    co.high_initial_points = o.high_initial_points;
    co.high_replicates = o.high_replicates;
    co.verify_spread = o.verify_spread;
  } else if (o.verify_spread > 0) {
    throw ConfigError(
        "calibrate --verify-spread: the spread check is part of a two-level fit's emulator "
        "check; this fit runs at one level (--low-level none, or a level with no cheap one)");
  }
  const std::string log_path = o.log.empty() ? o.output + ".evaluations.jsonl" : o.log;
  co.log_path = log_path;
  const bool show = stderr_is_terminal() && !global.quiet && !global.json;
  if (show) {
    co.progress = [&](const cal::CalibrationProgress& p) {
      std::string best = "-";
      if (!p.best_theta.empty()) {
        best =
            fmt::format("{:.1f} at ({:.3g})", p.best_log_likelihood, fmt::join(p.best_theta, ", "));
      }
      std::fprintf(stderr, "\r\033[Kcalibrate: %d/%d evaluations, stage %d, best log L %s, %s left",
                   p.done, p.planned, p.stage, best.c_str(),
                   format_duration(p.remaining_s).c_str());
      std::fflush(stderr);
    };
  }
  std::unique_ptr<cal::BatchEvaluator> evaluator;
  if (session.available) {
    evaluator = cal::make_mpi_evaluator(session);
  } else {
    const int threads = use_threads(o.threads);
    evaluator = cal::make_thread_pool_evaluator(levels, names, threads);
  }
  log_info(fmt::format("calibrating {} against {} measured features at level {} ({})", o.fit,
                       measured.features.size(), level_text, evaluator->describe()));
  const auto result = cal::calibrate(levels, measured, co, *evaluator);
  if (show) std::fprintf(stderr, "\n");
  if (!result.complete) {
    if (!global.quiet) {
      fmt::print(stderr,
                 "damprig: stopped after {} new evaluations (logged in {}); rerun with "
                 "--resume to continue\n",
                 result.evaluations_new, log_path);
    }
    return;
  }

  cal::ResultContext ctx;
  ctx.scene_path = o.scene;
  ctx.scene_sha256 = cal::sha256_file(o.scene);
  ctx.model_level = built.level;
  ctx.level_reasons = built.reasons;
  if (low) {
    for (const auto& r : low->reasons) ctx.level_reasons.push_back("cheap level: " + r);
  }
  ctx.evaluation_log = log_path;
  ctx.software_version = kVersion;
  ctx.git_hash = kGitHash;
  ctx.command_line = "damprig calibrate --scene " + o.scene + " --fit " + o.fit;
  if (low) {
    ctx.command_line += " --low-level " + low_level;
    for (const auto& s : low_set) ctx.command_line += " --low-set " + s;
    ctx.command_line += " --level " + built.level +
                        fmt::format(
                            " --high-evaluations {} --high-initial-points {} "
                            "--high-replicates {}",
                            o.high_evaluations, o.high_initial_points, o.high_replicates);
  }
  fs::path scene_out = o.scene_out;
  if (scene_out.empty()) {
    const std::string stem = fs::path(o.scene).stem().string() + "_calibrated.toml";
    scene_out = fs::is_directory("configs/calibrated") ? fs::path("configs/calibrated") / stem
                                                       : fs::path(o.output).parent_path() / stem;
  }
  ctx.calibrated_scene = scene_out.string();
  cal::write_calibrated_scene(
      scene, result, scene_out,
      fmt::format("scene {} (sha256 {}), {} measured features, level {}", o.scene, ctx.scene_sha256,
                  measured.features.size(), level_text));
  const std::string text = cal::result_to_json(result, co, measured, ctx);
  {
    std::ofstream f(o.output);
    f << text << "\n";
    if (!f) throw IoError(fmt::format("{}: cannot write the calibration result", o.output));
  }

  if (global.json) {
    nlohmann::json j;
    j["output"] = o.output;
    j["calibrated_scene"] = scene_out.string();
    j["model_level"] = built.level;
    j["evaluations"] = result.evaluations.size();
    for (const auto& l : result.levels) j["runs_per_level"][l.level] = l.runs;
    j["model_form_discrepancy"] = result.model_form.discrepancy;
    for (const auto& p : result.parameters) {
      j["parameters"].push_back({{"name", p.name},
                                 {"estimate", p.estimate},
                                 {"ci_low", p.ci_low},
                                 {"ci_high", p.ci_high},
                                 {"identifiable", p.identifiable}});
    }
    fmt::print("{}\n", j.dump());
  } else if (!global.quiet) {
    fmt::print("{} evaluations ({} reused, {} failed) at level {}, {}, {:.1f} s\n",
               result.evaluations.size(), result.evaluations_reused, result.evaluations_failed,
               level_text, result.evaluator, result.wall_time_s);
    if (result.levels.size() > 1) {
      for (const auto& l : result.levels) {
        fmt::print("  level {:<8} {} runs ({} failed), {:.1f} s of model time, {:.2f} s per run\n",
                   l.level, l.runs, l.failed, l.run_time_s,
                   l.runs > 0 ? l.run_time_s / l.runs : 0.0);
      }
    }
    for (const auto& p : result.parameters) {
      fmt::print("  {:<15} {:.4f}  {:.0f} % CI [{:.4f}, {:.4f}]  {}\n", p.name, p.estimate,
                 100 * co.credible_mass, p.ci_low, p.ci_high, p.verdict);
      if (!p.regimes.empty()) fmt::print("  {:<15} {}\n", "", p.regimes);
    }
    fmt::print("  features that carried the fit (share of the Fisher information at the MAP):\n");
    for (const auto& fi : result.information) {
      if (!fi.carried) continue;
      std::string per;
      for (std::size_t k = 0; k < fi.share.size(); ++k)
        per += fmt::format("{}{} {:.0f} %", k ? ", " : "", result.parameters[k].name,
                           100 * fi.share[k]);
      fmt::print("    {:<36} {}\n", fi.key.label(), per);
    }
    fmt::print("  {}\n", result.model_form.message);
    if (result.verification.checked) fmt::print("  {}\n", result.verification.message);
    for (const auto& c : result.conditions) {
      if (!c.informative) {
        fmt::print(
            "  condition {}: the features do not respond to the parameters (sensitivity "
            "{:.2f} sd): no information on them there\n",
            c.condition, c.sensitivity);
      }
    }
    fmt::print("result: {}\ncalibrated scene: {}\n", o.output, scene_out.string());
  }
}

void add_calibrate_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<CalibrateOptions>();
  auto* cmd = app.add_subcommand(
      "calibrate", "Fit bead restitution and friction to measured features (GP emulator)");
  cmd->add_option("--scene", o->scene, "Scene file (configs/scenes/*.toml, or a [synthetic] scene)")
      ->required()
      ->check(existing_input());
  cmd->add_option("--measured", o->measured,
                  "Measured data: campaign.json, recordings, or a damprig-features JSON");
  cmd->add_option("--fit", o->fit,
                  "Parameters to fit, comma-separated (1-4 of restitution_pw, "
                  "friction_pw, restitution_pp, friction_pp)");
  cmd->add_option("--bounds", o->bounds, "Prior range: name=lo:hi (repeatable)");
  cmd->add_option("--level", o->level, "Model level (overrides the fidelity selector)");
  cmd->add_option(
      "--low-level", o->low_level,
      "Cheap level of a two-level (multi-fidelity) fit, e.g. pendulum under "
      "--level dem2d: the design runs here, a nested few at the expensive level "
      "(default: the scene's calibration.cheap_level under a DEM level; none = one level)");
  cmd->add_option("--low-set", o->low_set,
                  "Override of the cheap level only (repeatable): key=value of the gear scene, "
                  "or dem:key=value of the damper file, e.g. "
                  "dem:damper.time_step.steps_per_contact=10 for a coarser DEM");
  cmd->add_option("--high-evaluations", o->high_evaluations,
                  "Budget of expensive runs of a two-level fit (--evaluations: the cheap ones)")
      ->check(CLI::Range(2, 100000));
  cmd->add_option("--high-initial-points", o->high_initial_points,
                  "Expensive design points of a two-level fit (0 = 2 per parameter + 2)")
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--high-replicates", o->high_replicates,
                  "Seeds per expensive design point (2: the run-to-run scatter is estimated, "
                  "not mistaken for structure)")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--verify-spread", o->verify_spread,
                  "Two-level fit: expensive runs that check the emulator across the posterior's "
                  "90 % region besides its MAP (one seed each, out of --high-evaluations; 0 = "
                  "the MAP alone)")
      ->check(CLI::Range(0, 32));
  cmd->add_option("--evaluations", o->evaluations, "Budget of model runs")
      ->check(CLI::Range(4, 100000));
  cmd->add_option("--threads", o->threads, "Threads running the model (default: all cores)")
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("--resume", o->resume, "Reuse every evaluation already in the log");
  cmd->add_option("--log", o->log,
                  "Evaluation log (JSON lines; default RESULT.json.evaluations.jsonl)");
  cmd->add_option("-o,--output", o->output,
                  "RESULT.json (or the features file with --emit-measured)")
      ->required();
  cmd->add_flag("-f,--force", o->force,
                "Replace an existing result (implied by --resume, which continues it)");
  cmd->add_option("--scene-out", o->scene_out,
                  "Calibrated scene file (default configs/calibrated/<scene>_calibrated.toml if "
                  "that folder exists here, else next to RESULT.json)");
  cmd->add_option("--seed", o->seed, "Seed of the design, the runs and the MCMC");
  cmd->add_option("--discrepancy", o->discrepancy, "Model discrepancy, fraction of each feature")
      ->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--student-dof", o->student_dof, "Student-t degrees of freedom (0 = Gaussian)")
      ->check(CLI::Range(0.0, 1000.0));
  cmd->add_option("--initial-points", o->initial_points,
                  "Latin-hypercube points (0 = 15 per parameter)")
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--replicates", o->replicates, "Seeds per initial point")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--batch", o->batch, "New points per refinement stage")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--stop-after", o->stop_after, "Stop after this many new runs (tests resume)")
      ->group("");
  cmd->add_option("--emit-measured", o->emit_truth,
                  "Write the scene simulator's features at name=value,... as measured data "
                  "(a synthetic twin) to -o instead of calibrating");
  cmd->add_option("--trials", o->trials,
                  "Trials for --emit-measured, or per condition of a --propose campaign")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--propose", o->propose,
                  "Instead of fitting: rank --candidate-rpm by how much a recording there would "
                  "shrink this RESULT.json's intervals; writes -o PROPOSALS.json")
      ->check(existing_input());
  cmd->add_option("--candidate-rpm", o->candidate_rpm, "Speeds --propose weighs (repeatable)")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  cmd->footer(
      "Exit codes: 3 bad scene/options/log, 4 unreadable files, 5 bad data, 7 model failure.");
  cmd->callback([o, &global] { run(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("55-calibrate", add_calibrate_command);
}  // namespace damprig::cli
