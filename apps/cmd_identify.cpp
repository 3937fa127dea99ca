// damprig identify: fit a scene's structural and excitation unknowns to baseline recordings
// over several speeds, hold speeds out and predict them. Wiring only: the simulator is
// damprig::calibration::StructureSimulator, the search the calibration's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_measured.hpp"
#include "cli_outputs.hpp"
#include "cli_support.hpp"
#include "damprig/calibration/calibrator.hpp"
#include "damprig/calibration/evaluator.hpp"
#include "damprig/calibration/result_json.hpp"
#include "damprig/calibration/sha256.hpp"
#include "damprig/calibration/structure_simulator.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/version.hpp"
#include "damprig/gear/scene_spec.hpp"
#include "damprig/validation/validation.hpp"

namespace damprig::cli {
namespace {

namespace cal = damprig::calibration;
namespace fs = std::filesystem;

struct IdentifyOptions {
  std::string scene;
  std::vector<std::string> measured;
  std::vector<std::string> fit;
  std::vector<double> hold_out;
  std::vector<std::string> features;
  std::vector<std::string> rows;
  std::string frf;
  std::string frf_direction = "y";
  std::vector<double> frf_band = {20.0, 2000.0};
  int frf_points = 24;
  double frf_min_coherence = 0.8;
  double frf_record_s = 0.8;
  double duration_s = 2.0;
  std::string profile = "builtin:chung2023";
  std::vector<std::string> profile_set;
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
  int predict_runs = 3;
  double credible = 0.9;
  bool force = false;
};

// Mean over `runs` seeds of the held-out features at `values`; NaN where every run failed.
std::vector<double> predict(const cal::Simulator& sim, const cal::ParameterValues& values,
                            int runs, std::uint64_t seed, std::string& failure) {
  std::vector<double> sum;
  int ok = 0;
  for (int k = 0; k < runs; ++k) {
    const auto e = sim.evaluate(values, seed + 7919u * static_cast<std::uint64_t>(k + 1));
    if (!e.status.ok()) {
      failure = e.status.message();
      continue;
    }
    if (sum.empty()) sum.assign(e.features.size(), 0.0);
    for (std::size_t i = 0; i < e.features.size(); ++i) sum[i] += e.features[i];
    ++ok;
  }
  for (double& v : sum) v /= ok;
  return sum;
}

// The hammer test's features: |H| at up to `points` bins, log-spaced over the band, where
// the coherence (when known) reaches `min_coherence`. Per-hit estimates are the trials;
// a single estimate's scatter comes from its coherence and averages (Bendat and Piersol:
// the random error of |H| is sqrt(1 - g^2) / (|g| sqrt(2 n_d))).
std::vector<cal::MeasuredFeature> frf_features(const analysis::FrequencyResponse& r,
                                               const IdentifyOptions& o,
                                               std::vector<double>& frequencies) {
  const double lo = o.frf_band.at(0), hi = o.frf_band.at(1);
  if (!(hi > lo)) throw ConfigError(fmt::format("--frf-band {:g},{:g}: HI must exceed LO", lo, hi));
  const bool coherent = r.coherence.size() == r.h1.size();
  std::vector<std::size_t> bins;
  for (int i = 0; i < o.frf_points; ++i) {
    const double target =
        o.frf_points == 1 ? lo : lo * std::pow(hi / lo, static_cast<double>(i) / (o.frf_points - 1));
    std::size_t best = r.frequency_hz.size();
    for (std::size_t k = 0; k < r.frequency_hz.size(); ++k) {
      const double f = r.frequency_hz[k];
      if (f < lo || f > hi || !std::isfinite(std::abs(r.h1[k])) || std::abs(r.h1[k]) <= 0.0)
        continue;
      if (coherent && !(r.coherence[k] >= o.frf_min_coherence)) continue;
      if (best == r.frequency_hz.size() ||
          std::abs(std::log(f / target)) < std::abs(std::log(r.frequency_hz[best] / target)))
        best = k;
    }
    if (best < r.frequency_hz.size() && (bins.empty() || bins.back() != best)) bins.push_back(best);
  }
  if (bins.empty()) {
    throw DataError(fmt::format("{}: no FRF bin in {:g}-{:g} Hz{}", o.frf, lo, hi,
                                coherent ? fmt::format(" with coherence >= {:g}",
                                                       o.frf_min_coherence)
                                         : std::string()));
  }
  std::vector<cal::MeasuredFeature> out;
  for (std::size_t k : bins) {
    cal::MeasuredFeature f;
    f.key = {"frf", cal::frf_feature_name(o.frf_direction == "y", r.frequency_hz[k])};
    f.unit = "(m/s^2)/N";
    if (r.per_average.size() > 1) {
      for (const auto& h : r.per_average) f.trials.push_back(std::abs(h[k]));
    } else {
      f.trials.push_back(std::abs(r.h1[k]));
    }
    frequencies.push_back(r.frequency_hz[k]);
    out.push_back(std::move(f));
  }
  cal::MeasuredData d;
  d.features = out;
  cal::compute_statistics(d);
  for (std::size_t i = 0; i < bins.size(); ++i) {
    auto& f = d.features[i];
    const std::size_t k = bins[i];
    if (f.trials.size() == 1 && coherent && r.averages > 0 && r.coherence[k] > 0.0) {
      const double g = std::sqrt(r.coherence[k]);
      f.sd = std::sqrt(1.0 - r.coherence[k]) / (g * std::sqrt(2.0 * static_cast<double>(r.averages)));
      f.se = f.sd;
    }
  }
  return d.features;
}

void run_identify(const IdentifyOptions& o, const GlobalOptions& global) {
  const auto session = cal::mpi_init(nullptr, nullptr);
  const cal::MpiScope mpi_scope(session);
  const bool root = session.rank == 0;
  if (o.measured.empty() && o.frf.empty()) {
    throw ConfigError("identify: give baseline recordings (--measured), an FRF (--frf), or both");
  }
  {
    std::vector<fs::path> inputs{o.scene};
    for (const auto& m : o.measured) inputs.emplace_back(m);
    if (!o.frf.empty()) inputs.emplace_back(o.frf);
    guard_output(o.output, OutputKind::kDocument, inputs, o.force || o.resume);
    if (!o.scene_out.empty()) guard_output(o.scene_out, OutputKind::kDocument, inputs, true);
  }
  const ConfigDocument scene = load_config_file(o.scene);
  const gear::SceneSpec spec = gear::load_scene(scene);
  std::vector<std::string> fitted = o.fit;
  if (fitted.empty()) {
    for (const auto& u : spec.unknowns) fitted.push_back(u.name);
  }
  if (fitted.empty()) {
    throw ConfigError(fmt::format("{}: the scene marks no unknowns ([[identify.unknowns]])",
                                  o.scene));
  }

  // A validation file's baseline rows as the measurement: the paper's single numbers.
  const bool from_rows =
      o.measured.size() == 1 && fs::path(o.measured.front()).extension() == ".toml";
  if (!from_rows && !o.rows.empty()) {
    throw ConfigError("--rows: only with --measured VALIDATION.toml (a validation file)");
  }
  ConfigDocument scene_doc = scene;
  std::vector<std::string> row_ids;
  cal::MeasuredData rows_measured;
  std::vector<double> row_speeds;
  std::vector<std::string> row_metrics;
  std::string row_profile;
  std::vector<std::string> row_profile_set;
  if (from_rows) {
    if (!o.hold_out.empty()) {
      throw ConfigError("--hold-out: with a validation file, leave rows out with --rows instead; "
                        "`damprig validate --identified` predicts them");
    }
    const auto vspec = validation::load_validation_file(o.measured.front());
    std::vector<const validation::Row*> chosen;
    for (const auto& r : vspec.rows) {
      const bool asked = o.rows.empty()
                             ? !r.damper && r.quantity == validation::Quantity::kMetric
                             : std::find(o.rows.begin(), o.rows.end(), r.id) != o.rows.end();
      if (!asked) continue;
      if (r.damper) {
        throw ConfigError(fmt::format("{}: row {} measures the beads' effect (damper = true): "
                                      "identify fits baseline rows only",
                                      o.measured.front(), r.id));
      }
      if (r.quantity != validation::Quantity::kMetric || !r.condition.damper_set.empty()) {
        throw ConfigError(fmt::format("{}: row {} is not one metric of one baseline condition",
                                      o.measured.front(), r.id));
      }
      chosen.push_back(&r);
    }
    for (const auto& id : o.rows) {
      if (std::none_of(chosen.begin(), chosen.end(), [&](const auto* r) { return r->id == id; }))
        throw ConfigError(fmt::format("--rows {}: no such row in {}", id, o.measured.front()));
    }
    if (chosen.empty()) throw ConfigError(fmt::format("{}: no baseline row", o.measured.front()));
    for (const auto* r : chosen) {
      if (r->condition.scene_set != chosen.front()->condition.scene_set) {
        throw ConfigError(fmt::format(
            "{}: rows {} and {} run different conditions (their `set` differ): pick rows of "
            "one control with --rows",
            o.measured.front(), chosen.front()->id, r->id));
      }
    }
    for (const auto& a : chosen.front()->condition.scene_set) apply_override(scene_doc, a);
    for (const auto* r : chosen) {
      row_ids.push_back(r->id);
      cal::MeasuredFeature f;
      f.key = {fmt::format("rpm{:g}", r->condition.rpm), r->metric};
      f.unit = r->unit;
      f.trials = {r->paper};
      rows_measured.features.push_back(f);
      row_speeds.push_back(r->condition.rpm);
      if (std::find(row_metrics.begin(), row_metrics.end(), r->metric) == row_metrics.end())
        row_metrics.push_back(r->metric);
    }
    rows_measured.sources.push_back(
        {o.measured.front(), cal::sha256_file(o.measured.front())});
    cal::compute_statistics(rows_measured);
    row_profile = vspec.profile.empty() ? std::string() : vspec.profile.string();
    row_profile_set = vspec.profile_set;
  }

  const std::vector<double> speeds =
      from_rows ? cal::distinct_speeds(row_speeds)
      : o.measured.empty() ? std::vector<double>{}
                           : cal::distinct_speeds(measured_speeds(o.measured));
  std::vector<double> fit_speeds, held_speeds;
  for (double h : o.hold_out) {
    const bool known = std::any_of(speeds.begin(), speeds.end(),
                                   [&](double r) { return std::abs(r - h) < 0.5; });
    if (!known) {
      throw ConfigError(fmt::format("--hold-out {:g}: no recording at that speed (the campaign "
                                    "has {} rpm)",
                                    h, fmt::join(speeds, ", ")));
    }
  }
  for (double r : speeds) {
    const bool held = std::any_of(o.hold_out.begin(), o.hold_out.end(),
                                  [&](double h) { return std::abs(r - h) < 0.5; });
    (held ? held_speeds : fit_speeds).push_back(r);
  }
  if (fit_speeds.empty() && o.frf.empty()) {
    throw ConfigError("--hold-out leaves no speed to identify from");
  }

  // The FRF is read by every rank: its bins are part of the simulator's features.
  std::vector<cal::MeasuredFeature> frf_measured;
  std::vector<double> frf_bins;
  if (!o.frf.empty()) {
    FrfInput in;
    in.path = o.frf;
    in.record_s = o.frf_record_s;
    in.spec.method = "impacts";
    frf_measured = frf_features(load_frf(in), o, frf_bins);
  }

  cal::StructureSimulatorOptions so;
  so.fitted = fitted;
  so.features = o.features;
  so.duration_s = o.duration_s;
  so.profile = o.profile;
  so.profile_set = o.profile_set;
  cal::MeasuredData all;
  if (from_rows) {
    // The validation file's own analysis, so its rows and the fit read the same metric.
    if (o.features.empty()) so.features = row_metrics;
    if (!row_profile.empty() && o.profile == "builtin:chung2023") so.profile = row_profile;
    so.profile_set = row_profile_set;
    so.profile_set.insert(so.profile_set.end(), o.profile_set.begin(), o.profile_set.end());
    all = rows_measured;
  } else if (root && !speeds.empty()) {
    so.rpms = speeds;
    const cal::StructureSimulator reader(scene, so);  // reads every measured speed
    // Read (and refuse) the recordings before the simulators of the fit are built.
    all = load_measured(o.measured, reader, true);
  }
  if (!o.frf.empty()) all.sources.push_back({o.frf, cal::sha256_file(o.frf)});
  so.rpms = fit_speeds;
  so.frf_frequency_hz = frf_bins;
  so.frf_vertical = o.frf_direction == "y";
  const cal::StructureSimulator sim(scene_doc, so);
  if (session.available && !root) {
    cal::mpi_worker_loop(sim, fitted);
    return;
  }
  std::unique_ptr<cal::StructureSimulator> held_sim;
  if (!held_speeds.empty()) {
    so.rpms = held_speeds;
    so.frf_frequency_hz.clear();
    held_sim = std::make_unique<cal::StructureSimulator>(scene_doc, so);
  }

  cal::MeasuredData fit_data, held_data;
  fit_data.sources = held_data.sources = all.sources;
  for (const auto& f : all.features) {
    const bool fit = std::any_of(fit_speeds.begin(), fit_speeds.end(), [&](double r) {
      return f.key.condition == fmt::format("rpm{:g}", r);
    });
    (fit ? fit_data : held_data).features.push_back(f);
  }
  for (const auto& f : frf_measured) fit_data.features.push_back(f);

  cal::CalibrationOptions co;
  co.parameters = sim.parameters();
  co.likelihood.discrepancy_fraction = o.discrepancy;
  co.likelihood.student_dof = o.student_dof;
  co.initial_points = o.initial_points;
  co.initial_replicates = o.replicates;
  co.batch_size = o.batch;
  co.max_evaluations = o.evaluations;
  co.seed = o.seed;
  co.resume = o.resume;
  co.stop_after_new = o.stop_after;
  co.credible_mass = o.credible;
  const std::string log_path = o.log.empty() ? o.output + ".evaluations.jsonl" : o.log;
  co.log_path = log_path;
  const bool show = stderr_is_terminal() && !global.quiet && !global.json;
  if (show) {
    co.progress = [](const cal::CalibrationProgress& p) {
      std::fprintf(stderr, "\r\033[Kidentify: %d/%d evaluations, stage %d", p.done, p.planned,
                   p.stage);
      std::fflush(stderr);
    };
  }
  const int threads = use_threads(o.threads);
  std::unique_ptr<cal::BatchEvaluator> evaluator =
      session.available ? cal::make_mpi_evaluator(session)
                        : cal::make_thread_pool_evaluator(sim, fitted, threads);
  log_info(fmt::format("identifying {} from {} baseline features at {} rpm ({})",
                       fmt::join(fitted, ","), fit_data.features.size(),
                       fmt::join(fit_speeds, ", "), evaluator->describe()));
  co.model_form_overrides_verdicts = false;
  const auto result = cal::calibrate(sim, fit_data, co, *evaluator);
  if (show) std::fprintf(stderr, "\n");
  if (!result.complete) {
    if (!global.quiet) {
      fmt::print(stderr,
                 "damprig: stopped after {} new evaluations (logged in {}); rerun with --resume "
                 "to continue\n",
                 result.evaluations_new, log_path);
    }
    return;
  }

  // Held-out speeds: simulated at the estimates, never fitted; an unknown that was not
  // identified keeps the scene's value, as in the identified scene.
  cal::ParameterValues estimate;
  for (const auto& p : result.parameters) {
    if (p.identifiable) estimate.emplace_back(p.name, p.estimate);
  }
  nlohmann::json held = nlohmann::json::array();
  std::string failure;
  if (held_sim) {
    const auto keys = held_sim->features();
    const auto pred = predict(*held_sim, estimate, o.predict_runs, o.seed, failure);
    for (const auto& f : held_data.features) {
      const auto it = std::find(keys.begin(), keys.end(), f.key);
      if (it == keys.end()) continue;
      const auto i = static_cast<std::size_t>(it - keys.begin());
      double mean = 0;
      for (double t : f.trials) mean += t / static_cast<double>(f.trials.size());
      double var = 0;
      for (double t : f.trials) var += (t - mean) * (t - mean);
      const double sd =
          f.trials.size() > 1 ? std::sqrt(var / static_cast<double>(f.trials.size() - 1)) : 0.0;
      const double model = pred.empty() ? std::nan("") : pred[i];
      held.push_back({{"condition", f.key.condition},
                      {"feature", f.key.name},
                      {"unit", f.unit},
                      {"measured", mean},
                      {"measured_sd", sd},
                      {"model", model},
                      {"ratio", model / mean},
                      {"kind", "predicted"}});
    }
  }

  fs::path scene_out = o.scene_out;
  if (scene_out.empty()) {
    scene_out = fs::path(o.output).parent_path() /
                (fs::path(o.scene).stem().string() + "_identified.toml");
  }
  const std::string sha = cal::sha256_file(o.scene);
  cal::write_identified_scene(
      sim, result, scene_out,
      fmt::format("scene {} (sha256 {}), {} baseline features at {} rpm", o.scene, sha,
                  fit_data.features.size(), fmt::join(fit_speeds, ", ")));
  cal::ResultContext ctx;
  ctx.scene_path = o.scene;
  ctx.scene_sha256 = sha;
  ctx.model_level = sim.level();
  ctx.level_reasons = {"identify runs the gear model with the scene's baseline damper"};
  ctx.evaluation_log = log_path;
  ctx.software_version = kVersion;
  ctx.git_hash = kGitHash;
  ctx.command_line = "damprig identify --scene " + o.scene + " --fit " + fmt::format("{}", fmt::join(fitted, ","));
  ctx.calibrated_scene = scene_out.string();
  nlohmann::json j = nlohmann::json::parse(cal::result_to_json(result, co, fit_data, ctx));
  j["kind"] = "identify";
  j["identified_from_rpm"] = fit_speeds;
  j["held_out_rpm"] = held_speeds;
  if (from_rows) {
    j["validation_file"] = o.measured.front();
    j["identified_from_rows"] = row_ids;
  }
  if (!o.frf.empty()) {
    j["identified_from_frf"] = {{"file", o.frf}, {"direction", o.frf_direction},
                                {"frequency_hz", frf_bins}};
  }
  j["held_out"] = held;
  if (!failure.empty()) j["held_out_failure"] = failure;
  {
    std::ofstream f(o.output);
    f << j.dump(2) << "\n";
    if (!f) throw IoError(fmt::format("{}: cannot write the identification result", o.output));
  }

  if (global.json) {
    fmt::print("{}\n", j.dump());
    return;
  }
  if (global.quiet) return;
  fmt::print("{} evaluations ({} reused, {} failed), {}, {:.1f} s; identified from {} rpm\n",
             result.evaluations.size(), result.evaluations_reused, result.evaluations_failed,
             result.evaluator, result.wall_time_s, fmt::join(fit_speeds, ", "));
  for (const auto& p : result.parameters) {
    fmt::print("  {:<24} {:.5g}  {:.0f} % CI [{:.5g}, {:.5g}]  {}\n", p.name, p.estimate,
               100 * co.credible_mass, p.ci_low, p.ci_high, p.verdict);
  }
  fmt::print("fit at the estimate (identified speeds):\n");
  for (const auto& f : result.features) {
    fmt::print("  {:<34} measured {:.4g} {}  model {:.4g}  z {:+.2f}\n", f.key.label(), f.measured,
               f.unit, f.simulated, f.z);
  }
  fmt::print("  {}\n", result.model_form.message);
  if (!held.empty()) {
    fmt::print("held-out speeds, predicted at the estimate ({} runs each):\n", o.predict_runs);
    for (const auto& h : held) {
      fmt::print("  {:<34} measured {:.4g} +- {:.2g}  model {:.4g}  ratio {:.3f}\n",
                 h["condition"].get<std::string>() + "/" + h["feature"].get<std::string>(),
                 h["measured"].get<double>(), h["measured_sd"].get<double>(),
                 h["model"].get<double>(), h["ratio"].get<double>());
    }
  }
  fmt::print("result: {}\nidentified scene: {}\n", o.output, scene_out.string());
}

void add_identify_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<IdentifyOptions>();
  auto* cmd = app.add_subcommand(
      "identify",
      "Fit a scene's structural unknowns ([[identify.unknowns]]) to baseline recordings");
  cmd->add_option("--scene", o->scene, "Scene file with [[identify.unknowns]]")
      ->required()
      ->check(existing_input());
  cmd->add_option("--measured", o->measured,
                  "Baseline (equivalent-mass or empty) recordings, their campaign.json, or a validation file "
                  "(its baseline rows: the published numbers)");
  cmd->add_option("--rows", o->rows,
                  "With --measured VALIDATION.toml: the baseline rows to fit (default: every "
                  "baseline metric row)")
      ->delimiter(',');
  cmd->add_option("--frf", o->frf,
                  "Hammer test at the sensor point: an FRF file (.csv, as `damprig frf` writes) "
                  "or a recording with a force channel in N");
  cmd->add_option("--frf-direction", o->frf_direction, "Hammer and response direction: x or y")
      ->check(CLI::IsMember({"x", "y"}));
  cmd->add_option("--frf-band", o->frf_band, "FRF band fitted, LO,HI in Hz")
      ->delimiter(',')
      ->expected(2)
      ->check(CLI::PositiveNumber);
  cmd->add_option("--frf-points", o->frf_points, "FRF bins fitted, log-spaced over the band")
      ->check(CLI::Range(1, 400));
  cmd->add_option("--frf-min-coherence", o->frf_min_coherence,
                  "Bins with a lower coherence are not fitted")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--frf-record", o->frf_record_s, "Hammer recording: record per hit, s")
      ->check(CLI::Range(0.01, 100.0));
  cmd->add_option("--fit", o->fit, "Unknowns to fit, comma-separated (default: all the scene's)")
      ->delimiter(',');
  cmd->add_option("--hold-out", o->hold_out,
                  "Speeds (rpm) left out of the fit and predicted (repeatable)");
  cmd->add_option("--features", o->features,
                  "Analysis metrics to match, comma-separated (default radial_rms and "
                  "gmf.h1-h3.band_rms.radial)")
      ->delimiter(',');
  cmd->add_option("--duration", o->duration_s, "Simulated seconds per speed and run")
      ->check(CLI::Range(0.1, 100.0));
  cmd->add_option("--profile", o->profile, "Analysis profile (default: built-in chung2023)");
  cmd->add_option("--profile-set", o->profile_set, "Override a profile key (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--evaluations", o->evaluations, "Budget of model runs")
      ->check(CLI::Range(4, 100000));
  cmd->add_option("--threads", o->threads, "Threads running the model (default: all cores)")
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("--resume", o->resume, "Reuse every evaluation already in the log");
  cmd->add_option("--log", o->log, "Evaluation log (default RESULT.json.evaluations.jsonl)");
  cmd->add_option("-o,--output", o->output, "RESULT.json")->required();
  cmd->add_flag("-f,--force", o->force, "Replace an existing result");
  cmd->add_option("--scene-out", o->scene_out,
                  "Identified scene (default <scene>_identified.toml next to RESULT.json)");
  cmd->add_option("--seed", o->seed, "Seed of the design, the runs and the MCMC");
  cmd->add_option("--discrepancy", o->discrepancy, "Model discrepancy, fraction of each feature")
      ->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--student-dof", o->student_dof, "Student-t degrees of freedom (0 = Gaussian)")
      ->check(CLI::Range(0.0, 1000.0));
  cmd->add_option("--initial-points", o->initial_points,
                  "Latin-hypercube points (0 = 15 per unknown)")
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--replicates", o->replicates, "Seeds per initial point")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--batch", o->batch, "New points per refinement stage")
      ->check(CLI::Range(1, 10000));
  cmd->add_option("--credible", o->credible, "Mass of the reported credible intervals")
      ->check(CLI::Range(0.5, 0.999));
  cmd->add_option("--predict-runs", o->predict_runs, "Seeds per held-out prediction")
      ->check(CLI::Range(1, 100));
  cmd->add_option("--stop-after", o->stop_after, "Stop after this many new runs (tests resume)")
      ->group("");
  cmd->footer(
      "Exit codes: 3 bad scene/options/log, 4 unreadable files, 5 bad data (a damper "
      "recording), 7 model failure.");
  cmd->callback([o, &global] { run_identify(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("56-identify", add_identify_command);
}  // namespace damprig::cli
