#pragma once
// A scene with its particle damper coupled two-way to the gear model: the one way every
// caller (simulate, the rig:// driver, calibration) runs a scene, so a scene whose
// damper.kind is "particles" gets the beads of its DEM damper file at the level the selector
// picks, and every other scene runs the plain gear model at no extra cost.
//
// Immutable part: SceneModel (gear Model + DamperModel + the chosen level's kernel and why).
// Mutable part: SceneState (gear run state, damper state, the coupling between them), a
// value; step(model, state) advances it.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "damprig/common/config.hpp"
#include "damprig/common/recording.hpp"
#include "damprig/common/signal_block.hpp"
#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_damper_spec.hpp"
#include "damprig/damper/dem_gear_body_motion.hpp"
#include "damprig/damper/dem_particle_damper.hpp"
#include "damprig/damper/dem_selector.hpp"
#include "damprig/damper/dem_state.hpp"
#include "damprig/gear/external_load.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/gear/scene_spec.hpp"
#include "damprig/gear/simulation.hpp"

namespace damprig::scene {

// Names of the libraries this one builds on, used unqualified below.
using damper::compile;
using damper::damper_level_name;
using damper::DamperKernel;
using damper::DamperLevel;
using damper::DamperModel;
using damper::DamperSelection;
using damper::DamperSelectorInput;
using damper::DamperSpec;
using damper::DemEnergy;
using damper::GearBodyMotion;
using damper::load_damper_scene;
using damper::locked_bed_moments;
using damper::LockedBedMoments;
using damper::parse_damper_level;
using damper::select_damper_level;
using gear::Body;
using gear::BodyKinematics;
using gear::BodyWrench;
using gear::CavitySetSpec;
using gear::compile;
using gear::EnergyBalance;
using gear::ExternalLoad;
using gear::Model;
using gear::SceneSpec;
using gear::SimulationDiagnostics;
using gear::SimulationOptions;
using gear::SimulationResult;
using gear::to_toml_text;

/// Sets a contact coefficient of the damper by its calibration name: restitution_pw /
/// friction_pw (every bead-wall interaction: one material is the gear's), restitution_pp /
/// friction_pp (every bead-bead interaction). Throws ConfigError naming the damper file when
/// the name is unknown or no interaction of that kind exists.
void set_contact_parameter(DamperSpec& damper, const std::string& name, double value);

/// The scene's DEM damper as its runs see it: damper.dem loaded, `dem_overrides` (`key=value`
/// on the damper file, as --set) applied to it, then the scene's contact overrides
/// (damper.friction_pw etc.). Throws IoError / ConfigError naming the file.
DamperSpec scene_damper_spec(const SceneSpec& spec,
                             const std::vector<std::string>& dem_overrides = {});

/// Speed (rpm) of the body the beads ride on (damper.body) when the input shaft turns at
/// `input_rpm`.
double damper_body_rpm(const SceneSpec& spec, double input_rpm) noexcept;

/// How to build a scene's damper.
struct CoupledSceneOptions {
  /// Replaces the scene's damper.level ("auto" = the selector).
  std::optional<DamperLevel> level;
  /// The DEM damper to use instead of the scene's damper.dem file (calibration edits the
  /// contact coefficients of one spec for each candidate).
  std::optional<DamperSpec> damper;
  bool needs_restitution = false;  ///< the output depends on restitution (calibrating it)
  bool needs_bead_detail = false;  ///< per-bead outputs requested
  /// Simulated seconds of the locked-bed probe run that gives the selector its slip and lift
  /// numbers (after the scene's settle).
  double probe_duration_s = 0.2;
};

/// A scene compiled once: the gear model, for particles the DEM damper model and the kernel
/// of the chosen level (plus the locked bed whose mass the gear model carries), and the level
/// and why. Immutable after construction and safe to share between threads; copies share the
/// compiled parts.
class SceneModel {
 public:
  /// Compiles the gear model; for damper.kind = "particles" also loads and compiles the DEM
  /// damper file, checks that its holes are holes of the scene on damper.body, picks the
  /// level (a probe run at locked bed when it is "auto") and compiles that level's kernel.
  /// Setup, not a kernel: throws ConfigError naming the file and key, SimulationError if the
  /// selector's probe run stops.
  explicit SceneModel(const SceneSpec& spec, const CoupledSceneOptions& options = {});

  const SceneSpec& spec() const noexcept { return spec_; }
  /// The gear model. With particles it carries the locked bed's mass and inertia (for the
  /// level none, it does not).
  const Model& model() const noexcept { return *model_; }
  bool has_particles() const noexcept { return damper_ != nullptr; }
  const DamperModel& damper() const;  ///< throws std::logic_error without particles
  /// The chosen level's kernel, and the locked bed's (null when the gear model carries no
  /// bead mass). Null without particles.
  const DamperKernel* kernel() const noexcept { return kernel_ ? &*kernel_ : nullptr; }
  const DamperKernel* locked_kernel() const noexcept { return locked_ ? &*locked_ : nullptr; }
  /// damper.body = "both": the pinion's beads, at the same level (the members above are then
  /// the gear's). Null otherwise.
  const DamperModel* pinion_damper() const noexcept { return pinion_ ? pinion_->damper.get() : nullptr; }
  const DamperKernel* pinion_kernel() const noexcept {
    return pinion_ && pinion_->kernel ? &*pinion_->kernel : nullptr;
  }
  const DamperKernel* pinion_locked_kernel() const noexcept {
    return pinion_ && pinion_->locked ? &*pinion_->locked : nullptr;
  }
  /// Beads in every body's holes.
  int bead_count() const;
  DamperLevel level() const noexcept { return level_; }
  Body body() const noexcept { return body_; }
  /// The selector's reasons (or the override), one line each; empty without particles.
  const std::vector<std::string>& level_reasons() const noexcept { return reasons_; }
  double slip_number() const noexcept { return slip_; }
  double lift_number() const noexcept { return lift_; }

  /// The same scene at another level (the selector's probes, the escalation check): the gear
  /// and damper models shared, that level's kernel compiled. Throws std::logic_error without
  /// particles, ConfigError when the level cannot be built from the damper file.
  SceneModel at_level(DamperLevel level) const;

 private:
  void compile_kernels();  // the level's kernels and the locked beds, for each body with beads
  SceneSpec spec_;
  std::shared_ptr<const Model> model_;
  std::shared_ptr<const DamperModel> damper_;
  std::optional<DamperKernel> kernel_, locked_;
  struct PinionBeads {
    std::shared_ptr<const DamperModel> damper;
    std::optional<DamperKernel> kernel, locked;
  };
  std::optional<PinionBeads> pinion_;
  DamperLevel level_ = DamperLevel::kNone;
  Body body_ = Body::kGear;
  std::vector<std::string> reasons_;
  double slip_ = 0.0, lift_ = 0.0;
};

/// The coupling's own state. Explicit co-simulation of the damper with the gear model: the
/// damper advances over each accepted gear step from the step's start motion (its angular
/// and centre accelerations held, as damper::advance expects) and its step-averaged load
/// acts on the gear during the next step. A one-step lag on the whole load would act on the
/// beads' inertia, a phase error of 2 pi f dt (0.3 rad at the highest mode): measured, 0.2 %
/// on housing RMS against the exact equivalent mass. So the gear model carries the locked
/// bed's mass and inertia itself (SceneDamperSpec::carried_*) and the coupling passes only
/// the load beyond the locked bed (damper minus locked bed on the same motion), which is
/// what the beads' relative motion adds: zero for a locked bed, small and slow for the others.
struct CouplingState {
  BodyWrench wrench;    ///< acting on the gear body during the current step
  BodyKinematics last;  ///< the body at the last accepted step's end
  double last_time_s = 0.0;
  bool started = false;
  /// Ok, or why the damper stopped (its anomaly policy); from then on it passes no load.
  Status status;
  double peak_angular_accel_rad_per_s2 = 0.0;  ///< of the body, over the run
  double peak_centre_accel_m_per_s2 = 0.0;
};

/// Everything that changes during a run of a SceneModel: the gear model's run state, the
/// damper's state at the model's level, the locked-bed twin's and the coupling's. A value:
/// a copy is a snapshot that resumes bit for bit.
struct SceneState {
  gear::RunState gear;
  damper::DamperState damper;  ///< empty (monostate) without particles
  damper::DamperState locked;  ///< the carried locked bed whose load is taken off
  CouplingState coupling;
  /// damper.body = "both": the same three for the pinion's beads (the ones above: the gear's).
  damper::DamperState pinion_damper, pinion_locked;
  CouplingState pinion_coupling;
  /// The beds' run-up before t = 0 (damper.bed_settle_s, run_up_s): its energy audit, which
  /// damper_energy() leaves out, and its CPU cost.
  DemEnergy run_up_energy;
  double run_up_cpu_s = 0.0;
};

/// The state at t = 0 (before the settle).
SceneState start_state(const SceneModel& model);

/// The one kernel every command runs a scene through: the next n recorded samples into
/// `accel` (and, if given, the mesh force in N and the dynamic transmission error in m), the
/// damper coupled two-way. step(a) then step(b) gives exactly the samples of step(a + b).
/// Returns ok, or why the gear model's divergence policy or the damper's anomaly policy
/// stopped the run (cause, simulated time, the scene and level named); the run is then
/// finished and every later call returns the same status. Never throws.
Status step(const SceneModel& model, SceneState& state, std::int64_t n, SignalBlock& accel,
            std::vector<double>* mesh_force_n = nullptr,
            std::vector<double>* dte_m = nullptr) noexcept;

/// A SceneModel with its state, for callers that run one scene from start to end. Copyable:
/// a copy is a snapshot of the run.
class SceneRun {
 public:
  explicit SceneRun(SceneModel model) : model_(std::move(model)), state_(start_state(model_)) {}

  /// step() on this run's state.
  Status advance(std::int64_t n, SignalBlock& accel, std::vector<double>* mesh_force_n = nullptr,
                 std::vector<double>* dte_m = nullptr) noexcept {
    return step(model_, state_, n, accel, mesh_force_n, dte_m);
  }
  /// settle + duration (< 0: the scene's run.duration_s) in one piece; the result's status
  /// is advance()'s.
  SimulationResult run(double duration_s = -1);

  EnergyBalance energy() const { return gear::energy_balance(model_.model(), state_.gear.state); }
  SimulationDiagnostics diagnostics() const {
    return gear::diagnostics(model_.model(), state_.gear);
  }
  /// The damper's own energy audit (J), both bodies' beads summed; zero without particles.
  DemEnergy damper_energy() const;
  DamperLevel level() const noexcept { return model_.level(); }
  const SceneModel& model() const noexcept { return model_; }
  const SceneState& state() const noexcept { return state_; }

 private:
  SceneModel model_;
  SceneState state_;
};

/// The level an escalation check compares against: locked bed -> pendulum, the reduced
/// levels (slug, pendulum, effective mass) -> dem2d, dem2d -> dem3d, none -> locked bed;
/// dem3d has none (returns dem3d).
DamperLevel escalation_level(DamperLevel level) noexcept;

/// "Run the next level once and compare": the scene's chosen level against the next one on
/// the same seed, by the housing's radial RMS (horizontal and vertical sensor axes).
struct EscalationCheck {
  DamperLevel level = DamperLevel::kNone, next = DamperLevel::kNone;
  double radial_rms = 0, radial_rms_next = 0;  ///< m/s^2
  double relative_difference = 0;              ///< |next - level| / next
  double tolerance = 0;                        ///< the scene's damper.tolerance
  double cpu_s = 0, cpu_s_next = 0;            ///< CPU time of each run
  Status status;                               ///< of the next level's run
  bool within() const noexcept { return status.ok() && relative_difference <= tolerance; }
};
/// Runs the next level for the same duration and compares it with `done` (the scene's run
/// at its level, `cpu_s` its CPU time). Throws std::logic_error without particles; when the
/// next level's run stops, `status` says why and the comparison is not made.
EscalationCheck escalation_check(const SceneModel& scene, const SimulationResult& done);

/// What a recording of this scene says about itself, as a measured one would: rig, operating
/// point at the start of the record, damper (from the DEM file for particles), gear train,
/// sensor axes, software, and under `extra` the model's integrator, step and damper level.
/// `doc` is the scene document after overrides; its text becomes config_toml. The caller
/// sets the start time, trial, campaign fields and the run's diagnostics.
RecordingMeta scene_recording_meta(const SceneModel& scene, const ConfigDocument& doc);

}  // namespace damprig::scene
