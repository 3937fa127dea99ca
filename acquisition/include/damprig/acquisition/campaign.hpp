#pragma once
// A bench campaign: conditions (speed, load, damper) times N trials of T seconds, recorded
// one file per trial with consistent names, and a manifest that analysis uses to group
// the trials. The manifest is rewritten after every trial, so a campaign that is stopped
// keeps an exact list of what it recorded.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "damprig/acquisition/recorder.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/driver.hpp"
#include "damprig/common/recording.hpp"

namespace damprig::acquisition {

/// One operating condition of the campaign.
struct CampaignCondition {
  std::string id;  ///< unique, used in file names: [A-Za-z0-9_.-]
  OperatingPoint operating_point;
  DamperConfig damper;
  bool baseline = false;  ///< the reference for reductions (the equivalent-mass run)
  std::map<std::string, std::string> source_overrides;  ///< extra {placeholders} for the source
};

/// A campaign file (configs/campaigns/*.toml), validated.
struct CampaignSpec {
  std::string name;
  std::string source;  ///< driver URI, may hold {rpm}, {load_n_m}, {trial}, {seed}, ...
  std::filesystem::path output_dir;
  int trials = 5;
  double trial_duration_s = 20.0;
  std::uint64_t seed = 1;  ///< base of {seed}: seed + 1000 * condition + trial
  std::string operator_name;
  std::string notes;
  std::string rig_id;
  GearTrain gears;
  AxisRoles axes;
  std::vector<CampaignCondition> conditions;
  std::string text;         ///< the campaign as loaded (overrides applied), kept in every recording
  std::string source_file;  ///< where it was read from
};

/// Loads and validates a campaign file strictly (unknown keys, ranges, duplicate condition
/// ids, unknown {placeholders} in `source`). Throws ConfigError / IoError.
CampaignSpec load_campaign(const std::filesystem::path& path,
                           const std::vector<std::string>& overrides = {});
CampaignSpec parse_campaign(const ConfigDocument& doc);

/// True if the source changes with the condition (it holds a condition placeholder), so a
/// campaign can run unattended; otherwise the operator sets each condition by hand.
bool source_sets_condition(const CampaignSpec& spec);
/// The source URI for one trial, placeholders filled.
std::string source_for(const CampaignSpec& spec, std::size_t condition, int trial);
/// File name of one trial: <name>_<condition>_trial<NN>.h5
std::string trial_file_name(const CampaignSpec& spec, std::size_t condition, int trial);

/// One recorded trial, as listed in the manifest.
struct ManifestTrial {
  std::string file;  ///< relative to the manifest
  std::string condition_id;
  int trial = 0;
  std::int64_t frames = 0;
  std::int64_t frames_lost = 0;
  std::string stop;  ///< RecorderStop as text
};

struct CampaignCallbacks {
  /// Called before each condition when the source cannot set it; return false to abort.
  std::function<bool(const CampaignCondition&)> confirm_condition;
  /// Called when a trial starts (condition index, trial from 1, total trials); trials
  /// recorded one at a time only (a parallel campaign says when each has finished).
  std::function<void(std::size_t, int, int)> on_trial;
  /// Live view during a trial (trials recorded one at a time only).
  std::function<void(const RecorderProgress&)> on_progress;
  /// Called when a trial of a parallel campaign has finished and is in the manifest
  /// (condition index, trial from 1, trials finished so far, total trials).
  std::function<void(std::size_t, int, int, int)> on_trial_done;
};

struct CampaignResult {
  std::filesystem::path manifest;
  std::vector<ManifestTrial> trials;
  bool interrupted = false;
};

/// Runs the campaign: opens the source for every trial through `registry`, records it,
/// and rewrites `<output_dir>/campaign.json` after every trial. Refuses (IoError) to
/// overwrite an existing trial file unless `overwrite`: recorded data is never replaced
/// by accident. A source that sets the condition and is not paced (a simulated rig, a
/// generator, a replay) records up to `threads` trials at once (0 = the shared pool's size);
/// each trial's file holds the same samples whatever the count, and the manifest lists the
/// trials in campaign order. on_trial_done is then called under a lock from the pool's
/// threads, and on_trial and on_progress are not called. A live device records one trial at a time.
CampaignResult run_campaign(const CampaignSpec& spec, const DriverRegistry& registry,
                            const RecorderOptions& recorder, const CampaignCallbacks& callbacks,
                            bool overwrite = false, std::size_t threads = 1);

/// A manifest read back: the campaign's conditions and the trial files (absolute paths).
struct Manifest {
  std::string name;
  std::vector<CampaignCondition> conditions;
  std::vector<ManifestTrial> trials;
  std::filesystem::path dir;
  /// Absolute paths of the trials' files.
  std::vector<std::filesystem::path> files() const;
  /// Condition ids marked as baseline.
  std::vector<std::string> baselines() const;
};
/// Throws IoError naming the file when it is not a damprig campaign manifest.
Manifest read_manifest(const std::filesystem::path& path);

}  // namespace damprig::acquisition
