#pragma once
// Validation against a published rig: a file of the paper's measured numbers, each row tied to
// the operating condition of its experiment, run through the scene and the paper's analysis
// procedure, and printed as paper, model, ratio and kind. The rules (validation.md in docs):
// structure is identified from baseline rows only, damper rows are predicted with the measured
// contact values, and what comes out is reported, never tuned to. File format: docs/validation.md.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "damprig/common/numbers.hpp"
#include "damprig/common/status.hpp"

namespace damprig::validation {

/// One run of the rig model: the scene at a constant input speed with overrides.
struct Condition {
  double rpm = 0.0;
  std::vector<std::string> scene_set;   ///< `key=value` overrides of the scene file
  std::vector<std::string> damper_set;  ///< overrides of the scene's DEM damper file
  /// The output depends on restitution (a restitution sweep): the selector then picks a
  /// level that models impacts.
  bool needs_restitution = false;
  /// A person's name for the run (a campaign's condition id); not part of its identity.
  std::string label;
  /// Identity of the run: equal conditions are simulated once and shared between rows.
  std::string key() const;
};

/// What a row compares.
enum class Quantity {
  kMetric,     ///< an analysis metric of the condition (metric = "radial_rms", ...)
  kReduction,  ///< 100 (1 - metric(condition) / metric(control)), in %
  kRatio,      ///< (metric(condition) / metric(control))^exponent
  kArgmin,     ///< the swept value at which the metric is lowest (an optimum the paper reports)
};

/// A parameter swept over the condition (Quantity::kArgmin).
struct Sweep {
  std::string key;            ///< key path in the damper file (or the scene, `in_scene`)
  bool in_scene = false;
  std::vector<double> values;
};

/// One published number and the experiment behind it.
struct Row {
  std::string id;
  Quantity quantity = Quantity::kMetric;
  std::string metric = "radial_rms";  ///< name of an analysis scalar metric
  double exponent = 1.0;              ///< kRatio: 2 compares energies of amplitudes
  std::string unit;
  double paper = 0.0;
  std::string source;  ///< section, figure or table, and the sentence
  Condition condition;
  std::optional<Condition> control;     ///< kReduction and kRatio
  std::optional<Sweep> sweep;           ///< kArgmin
  std::vector<std::string> model_gaps;  ///< what the scene cannot represent of the experiment
  bool damper = false;                  ///< the row measures the beads' effect (never identified)
};

/// A validation file, checked and with its paths resolved.
struct ValidationSpec {
  std::string source;  ///< the file, for messages
  std::string name;
  std::string description;
  std::filesystem::path scene;    ///< resolved against the file's folder
  std::filesystem::path profile;  ///< analysis profile; empty = the built-in chung2023
  std::vector<std::string> profile_set;  ///< overrides of the profile (a shorter segment)
  double duration_s = 0.0;  ///< simulated record per condition, after the scene's settle
  std::uint64_t seed = 1;   ///< sensor-noise seed of every run
  std::vector<Row> rows;
  /// What the `paper` numbers are: "paper" for a published rig, "measured" for a lab's campaign.
  std::string reference = "paper";
};

/// Loads and checks a validation file. Throws IoError or ConfigError naming the file, the key
/// and the allowed values.
ValidationSpec load_validation_file(const std::filesystem::path& path);

/// A lab's own campaign against the model: every condition of a recorded campaign simulated at
/// its operating point.
struct CampaignValidationOptions {
  std::filesystem::path scene;     ///< the rig's scene
  std::filesystem::path campaign;  ///< a damprig-campaign manifest (campaign.json)
  std::filesystem::path profile;   ///< analysis profile; empty = the built-in chung2023
  std::vector<std::string> profile_set;
  std::vector<std::string> metrics = {"radial_rms", "gmf.h1.band_rms.radial",
                                      "gmf.h2.band_rms.radial", "gmf.h3.band_rms.radial"};
  double duration_s = 0.0;  ///< simulated per condition; 0 = the campaign's trial duration
};

/// Builds the validation of a campaign: per condition one row per metric (the trial mean of
/// the measured recordings through the profile as the reference), and per damper condition its
/// reduction against the baseline condition at the same speed. Each condition runs the scene
/// at the condition's rpm with its damper kind (and, for the locked kinds, its fill and bead
/// size); what the scene takes from elsewhere is listed as a model gap. Throws IoError,
/// ConfigError (an unknown damper kind, a metric the profile does not produce) or DataError (a
/// recording the profile cannot analyse, naming it).
ValidationSpec campaign_validation(const CampaignValidationOptions& options);

/// One simulated condition and what the analysis made of it.
struct ConditionResult {
  Condition condition;
  Status status;                ///< ok, or why the run stopped (then metrics is empty)
  std::string damper_kind;      ///< the scene's damper.kind after overrides
  std::string level;            ///< particle-damper level ("" without particles)
  std::vector<std::string> level_reasons;
  double slip_number = 0.0;     ///< of the selector's locked-bed probe (particles only)
  double lift_number = 0.0;
  double bead_mass_kg = 0.0;    ///< particles or equivalent mass
  double damper_dissipated_j = 0.0;     ///< by the beads over the run (their energy audit)
  double structure_dissipated_j = 0.0;  ///< viscous: mesh, bearings, mounts, coupling
  double wall_time_s = 0.0;
  /// The simulated recording, when RunOptions::runs_dir asked for it ("" otherwise).
  std::filesystem::path run_file;
  std::vector<std::pair<std::string, double>> metrics;
  /// The named metric, or NaN when the run stopped or the metric is unknown.
  double metric(const std::string& name) const;
};

/// One row compared.
struct RowResult {
  std::string id;
  std::size_t row = 0;  ///< index into ValidationSpec::rows
  double model = 0.0;  ///< NaN when a run behind the row stopped
  double ratio = 0.0;  ///< model / paper
  std::string kind;    ///< "identified" or "predicted"
  std::string note;    ///< why model is NaN, when it is
  /// Damper rows: beads' over the structure's dissipation in the condition's run, r, and the
  /// reduction it could give at most if the response were one resonant mode whose damping the
  /// beads raise by r: 100 r / (1 + r) %. An estimate, not a proof: a mode the beads act on
  /// alone could get more; off resonance, damping lowers the response less.
  double dissipation_ratio = kNaN;
  double mechanism_bound_pct = kNaN;
  /// "model-form discrepancy" when the paper's reduction exceeds mechanism_bound_pct (the
  /// modelled friction and impacts cannot reach it at the vibration the model predicts);
  /// "flat" for a sweep whose metric barely changes.
  std::string verdict;
  std::size_t condition = 0;                ///< index into ValidationResult::conditions
  std::optional<std::size_t> control;       ///< the same for the control run
  std::vector<std::size_t> sweep;           ///< kArgmin: the run of each swept value
  /// kArgmin: (max - min) / min of the metric over the sweep; below 0.5 % the optimum is
  /// flat (verdict "flat").
  double sweep_spread = kNaN;
};

struct ValidationResult {
  std::vector<RowResult> rows;
  std::vector<ConditionResult> conditions;
  /// Rows whose numbers identified the scene's structure (none until a scene is identified).
  std::vector<std::string> identified_from;
  double wall_time_s = 0.0;
};

struct RunOptions {
  unsigned threads = 1;             ///< conditions simulated at once
  std::vector<std::string> only;    ///< row ids to run (empty: every row)
  std::vector<std::string> identified_from;  ///< rows the scene was identified from
  /// When set, each condition's simulated recording is written there as
  /// <name>_model.h5 (its condition_id <name>_model: the campaign's condition id, else the
  /// first row that uses it), so that a report overlays it on the measured trials. Existing
  /// files are replaced; the folder is created.
  std::filesystem::path runs_dir;
  /// Called after each condition, from the worker that ran it (serialised).
  std::function<void(const ConditionResult&, std::size_t done, std::size_t total)> progress;
};

/// Runs every distinct condition behind the rows once and compares. Throws ConfigError for a
/// scene or override that does not load, or a metric the profile does not produce; a run that
/// stops (divergence, damper anomaly) is reported in its rows, not thrown.
ValidationResult run_validation(const ValidationSpec& spec, const RunOptions& options = {});

/// `{"validation", "scene", "rows": [{"id", "quantity", "unit", "paper", "model", "ratio",
/// "kind", "source", ...}], "conditions": [...], "identified_from": [...]}`; NaN as null.
std::string to_json(const ValidationSpec& spec, const ValidationResult& result, int indent = 2);
/// The terminal table: id, quantity, unit, paper, model, ratio, kind; then the damper rows'
/// slip and lift numbers and every row's model gaps.
std::string to_table(const ValidationSpec& spec, const ValidationResult& result);

std::string quantity_name(Quantity q);

/// The file name run_validation writes a condition's simulated recording under (RunOptions::
/// runs_dir): `name` (a condition id or row id) with characters other than letters, digits,
/// '.', '-' and '_' replaced by '_', then "_model.h5".
std::string model_run_file_name(const std::string& name);

}  // namespace damprig::validation
