#pragma once
// A scene with its particle damper coupled two-way to the gear model: the one way every
// caller (simulate, the rig:// driver, calibration) runs a scene, so a scene whose
// damper.kind is "particles" gets the beads of its DEM damper file at the level the selector
// picks, and every other scene runs the plain gear model at no extra cost.
//
// Immutable part: CompiledScene (gear Model + DamperModel + the chosen level and why).
// Mutable part: SceneRun (gear state, damper state, the coupling between them).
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
using damper::make_particle_damper;
using damper::parse_damper_level;
using damper::ParticleDamper;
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
using gear::Simulation;
using gear::SimulationDiagnostics;
using gear::SimulationOptions;
using gear::SimulationResult;
using gear::to_toml_text;

/// Explicit co-simulation of the damper with the gear model. The damper advances over each
/// accepted gear step from the step's start motion (its angular and centre accelerations
/// held, as ParticleDamper::advance expects) and its step-averaged load acts on the gear
/// during the next step. A one-step lag on the whole load would act on the beads' inertia,
/// a phase error of 2 pi f dt (0.3 rad at the highest mode): measured, 0.2 % on housing RMS
/// against the exact equivalent mass. So the gear model carries the locked bed's mass and
/// inertia itself (SceneDamperSpec::carried_*) and the coupling passes only the load beyond
/// the locked bed (damper minus locked bed on the same motion), which is what the beads'
/// relative motion adds: zero for a locked bed, small and slow for the others.
class DamperCoupling final : public ExternalLoad {
 public:
  /// `locked` is the locked-bed level of the same damper model, or null when the gear model
  /// carries no bead mass (then the whole load is passed).
  DamperCoupling(ParticleDamper& damper, ParticleDamper* locked)
      : damper_(damper), locked_(locked) {}
  BodyWrench wrench(double t, const BodyKinematics& k) const noexcept override;
  void commit(double t, const BodyKinematics& k) noexcept override;
  /// Ok, or why the damper stopped (its anomaly policy); from then on it passes no load.
  const Status& status() const noexcept { return status_; }
  /// Peak |angular acceleration| (rad/s^2) and |centre acceleration| (m/s^2) of the body.
  double peak_angular_accel() const noexcept { return peak_alpha_; }
  double peak_centre_accel() const noexcept { return peak_centre_; }

 private:
  ParticleDamper& damper_;
  ParticleDamper* locked_;
  BodyWrench wrench_{};
  BodyKinematics last_{};
  double t_last_ = 0.0;
  bool started_ = false;
  Status status_;
  double peak_alpha_ = 0.0, peak_centre_ = 0.0;
};

/// Sets a contact coefficient of the damper by its calibration name: restitution_pw /
/// friction_pw (every bead-wall interaction: one material is the gear's), restitution_pp /
/// friction_pp (every bead-bead interaction). Throws ConfigError naming the damper file when
/// the name is unknown or no interaction of that kind exists.
void set_contact_parameter(DamperSpec& damper, const std::string& name, double value);

/// The scene's DEM damper as its runs see it: damper.dem loaded, with the scene's contact
/// overrides (damper.friction_pw etc.) applied. Throws IoError / ConfigError naming the file.
DamperSpec scene_damper_spec(const SceneSpec& spec);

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

/// A scene ready to run. Immutable after construction and safe to share between threads.
class CompiledScene {
 public:
  /// Compiles the gear model; for damper.kind = "particles" also loads and compiles the DEM
  /// damper file, checks that its holes are holes of the scene on damper.body, and picks the
  /// level (a probe run at locked bed when it is "auto"). Throws ConfigError naming the file
  /// and key, SimulationError if the probe diverges.
  explicit CompiledScene(const SceneSpec& spec, const CoupledSceneOptions& options = {});

  const SceneSpec& spec() const noexcept { return spec_; }
  /// The gear model. With particles it carries the locked bed's mass and inertia (for the
  /// level none, it does not).
  const Model& model() const noexcept { return *model_; }
  bool has_particles() const noexcept { return damper_ != nullptr; }
  const DamperModel& damper() const;  ///< throws std::logic_error without particles
  DamperLevel level() const noexcept { return level_; }
  Body body() const noexcept { return body_; }
  /// The selector's reasons (or the override), one line each; empty without particles.
  const std::vector<std::string>& level_reasons() const noexcept { return reasons_; }
  double slip_number() const noexcept { return slip_; }
  double lift_number() const noexcept { return lift_; }

 private:
  SceneSpec spec_;
  std::shared_ptr<const Model> model_;
  std::shared_ptr<const DamperModel> damper_;
  DamperLevel level_ = DamperLevel::kNone;
  Body body_ = Body::kGear;
  std::vector<std::string> reasons_;
  double slip_ = 0.0, lift_ = 0.0;
};

/// One run of a compiled scene: the gear state and, with particles, the damper's state and
/// the coupling. The scene must outlive the run.
class SceneRun {
 public:
  /// `level` overrides the scene's level for this run (the selector's probe uses it).
  explicit SceneRun(const CompiledScene& scene, std::optional<DamperLevel> level = {});
  ~SceneRun();
  SceneRun(const SceneRun&) = delete;
  SceneRun& operator=(const SceneRun&) = delete;

  /// The next n recorded samples (Simulation::advance). Returns ok, or why the gear model's
  /// divergence policy or the damper's anomaly policy stopped the run (cause, simulated time,
  /// the scene and level named); the run is then finished.
  Status advance(std::int64_t n, SignalBlock& accel, std::vector<double>* mesh_force_n = nullptr,
                 std::vector<double>* dte_m = nullptr);
  /// settle + duration (< 0: the scene's run.duration_s) in one piece; the result's status
  /// is advance()'s.
  SimulationResult run(double duration_s = -1);

  EnergyBalance energy() const { return sim_->energy(); }
  SimulationDiagnostics diagnostics() const { return sim_->diagnostics(); }
  /// The damper's own energy audit (J); zero without particles.
  DemEnergy damper_energy() const;
  DamperLevel level() const noexcept { return level_; }
  const DamperCoupling* coupling() const noexcept { return coupling_.get(); }

 private:
  const CompiledScene& scene_;
  DamperLevel level_ = DamperLevel::kNone;
  std::unique_ptr<ParticleDamper> damper_;
  std::unique_ptr<ParticleDamper> locked_;
  std::unique_ptr<DamperCoupling> coupling_;
  std::unique_ptr<Simulation> sim_;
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
EscalationCheck escalation_check(const CompiledScene& scene, const SimulationResult& done);

/// What a recording of this scene says about itself, as a measured one would: rig, operating
/// point at the start of the record, damper (from the DEM file for particles), gear train,
/// sensor axes, software, and under `extra` the model's integrator, step and damper level.
/// `doc` is the scene document after overrides; its text becomes config_toml. The caller
/// sets the start time, trial, campaign fields and the run's diagnostics.
RecordingMeta scene_recording_meta(const CompiledScene& scene, const ConfigDocument& doc);

}  // namespace damprig::scene
