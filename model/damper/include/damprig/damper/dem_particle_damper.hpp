#pragma once
// The fidelity ladder behind the coupling. Every level compiles into an immutable
// DamperKernel and runs on a copyable DamperState: advance() takes the gear-body motion at the
// start of a gear step, sub-steps the level's own dynamics inside that step (multi-rate, like
// an ADAMS-EDEM co-simulation) and returns the step-averaged load on the gear.
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "damprig/common/status.hpp"
#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_gear_body_motion.hpp"
#include "damprig/damper/dem_state.hpp"

namespace damprig::damper {

/// Fidelity levels, cheapest first (docs/particle-damper.md, "The ladder").
enum class DamperLevel {
  kNone,              ///< no damper: zero load
  kLockedBed,         ///< P0: bead mass rigidly attached (the "equivalent mass" baseline)
  kPlasticSlug,       ///< P1a: the bed as one mass in a circular clearance, plastic impacts
  kFrictionPendulum,  ///< P1b: the bed's centre of mass on a track, Coulomb friction, 1 DOF
  kEffectiveMass,     ///< P1c: effective mass + torsional loss factor
  kDem2d,             ///< P2: DEM of spheres confined to the gear plane
  kDem3d,             ///< P3: full 3D DEM
};

/// Config / report name: "none", "locked_bed", "slug", "pendulum", "effective_mass",
/// "dem2d", "dem3d".
const char* damper_level_name(DamperLevel level) noexcept;
/// Inverse of damper_level_name(); throws ConfigError naming `key` and the allowed names.
DamperLevel parse_damper_level(std::string_view name, std::string_view key);

// ---- Mutable state of each level ------------------------------------------------------------
// Public value types, so a run's whole damper state can be copied (snapshots, resumed runs)
// and later split by hole. Only advance() writes them. Gear frame, relative to the gear.

/// P0: the bed's load at the last sub-step end, for the trapezoid of the step average.
struct LockedBedState {
  DamperLoad last;
  double last_rate_rad_per_s = 0.0;
  double last_field_power_w = 0.0;
  DemEnergy energy;
};
/// P1a: one hole's slug, relative to the hole centre.
struct SlugHoleState {
  double x_m = 0, y_m = 0, vx_m_per_s = 0, vy_m_per_s = 0;
  bool riding = false;  ///< on the clearance circle (else in flight)
};
struct SlugState {
  std::vector<SlugHoleState> holes;
  double omega_prev_rad_per_s = 0.0;
  double field_power_prev_w = 0.0;
  DemEnergy energy;
};
/// P1b: one hole's bed centroid on its track.
struct PendulumHoleState {
  double psi_rad = 0, rate_rad_per_s = 0;
  double normal_n = 0, friction_n = 0;  ///< track forces of the last sub-step
};
struct PendulumState {
  std::vector<PendulumHoleState> holes;
  double walls_power_prev_w = 0.0;
  std::int64_t lift_steps = 0;  ///< sub-steps whose track force went negative (lift-off)
  DemEnergy energy;
};
/// P1c: the exponential mean of the rate the loss factor acts against.
struct EffectiveMassState {
  double mean_rate_rad_per_s = 0.0;
  DamperLoad last;
  DemEnergy energy;
};

/// One level's state; the alternative matches the kernel's level (none = monostate).
using DamperLevelState = std::variant<std::monostate, LockedBedState, SlugState, PendulumState,
                                      EffectiveMassState, DemState<2>, DemState<3>>;

/// Everything that changes while a damper runs. Copyable: a copy resumes bit for bit.
struct DamperState {
  bool started = false;  ///< the first advance() has run
  double time_s = 0.0;   ///< end of the last advance(), s
  /// Ok, or why the damper stopped (its anomaly policy, a non-finite load); from then on
  /// advance() returns zero load.
  Status status;
  DamperLevelState level;
};

/// A particle damper compiled at one fidelity level: the immutable part of every run. Cheap
/// to copy (shared), safe to share between threads.
class DamperKernel {
 public:
  DamperLevel level() const noexcept;
  /// Largest sub-step the level takes, s.
  double max_substep() const noexcept;
  /// The DEM model the level runs (for dem2d / dem3d the one of that dimension, compiled
  /// once here), or the model it was built from.
  const DamperModel& model() const noexcept;
  /// The state before the first advance(): beads at the model's initial layout.
  DamperState initial_state() const;

  struct Impl;
  explicit DamperKernel(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  const Impl& impl() const noexcept { return *impl_; }

 private:
  std::shared_ptr<const Impl> impl_;
};

/// Compiles the damper of `level` from a model. The DEM levels compile their own copy of
/// model.spec() with dimension 2 or 3 (so a model compiled in 3D can run as P2); the reduced
/// levels use its geometry, masses, initial layout and [damper.reduced] parameters. Throws
/// ConfigError when the level cannot be built from this spec.
DamperKernel compile_level(const DamperModel& model, DamperLevel level);
/// The same, sharing `model` (not null) instead of copying it: a scene compiles several
/// levels of one damper model.
DamperKernel compile_level(std::shared_ptr<const DamperModel> model, DamperLevel level);

/// Advances the damper over one gear step of dt_gear seconds starting in state `motion`
/// (angle, rate, angular acceleration, centre acceleration, gravity); inside the step the
/// angular acceleration, centre acceleration and gravity are held and the angle and rate
/// follow from them. Returns the load on the gear averaged over the step (impulse/dt_gear):
/// force in inertial and gear-frame components (N) and torque about the gear axis (N m).
/// `motion.time_s` is the step's start time (the caller's clock; NaN = the state's own); the
/// sub-steps are timed from it. When the level's anomaly policy stops the run, the load
/// would be non-finite or `state` is not of this kernel's level, state.status says why and
/// from then on the load is zero. Allocation-free, never throws.
DamperLoad advance(const DamperKernel& kernel, DamperState& state, const GearBodyMotion& motion,
                   double dt_gear) noexcept;
/// Energy audit since the first advance() (J); for the DEM levels the sum over holes.
DemEnergy damper_energy(const DamperKernel& kernel, const DamperState& state) noexcept;

/// A kernel with its own state, for stand-alone drives (tests, benchmarks): a value, so a
/// copy is a snapshot.
class ParticleDamper {
 public:
  explicit ParticleDamper(DamperKernel kernel)
      : kernel_(std::move(kernel)), state_(kernel_.initial_state()) {}
  DamperLevel level() const noexcept { return kernel_.level(); }
  DamperLoad advance(const GearBodyMotion& motion, double dt_gear) noexcept {
    return damper::advance(kernel_, state_, motion, dt_gear);
  }
  const Status& status() const noexcept { return state_.status; }
  DemEnergy energy() const noexcept { return damper_energy(kernel_, state_); }
  double time_s() const noexcept { return state_.time_s; }
  double max_substep() const noexcept { return kernel_.max_substep(); }
  const DamperKernel& kernel() const noexcept { return kernel_; }
  const DamperState& state() const noexcept { return state_; }
  /// The bead state of a DEM level. Precondition: level() is dem2d (D = 2) or dem3d (D = 3).
  template <int D>
  const DemState<D>& dem_state() const {
    return std::get<DemState<D>>(state_.level);
  }

 private:
  DamperKernel kernel_;
  DamperState state_;
};

/// compile_level() with a fresh state.
ParticleDamper make_particle_damper(const DamperModel& model, DamperLevel level);

/// The beds of a model locked in their initial layout, reduced to what their load depends on
/// (locked_bed_load is linear in m, m x, m y and m (x^2 + y^2) + I): total mass, centroid in
/// the gear frame and polar inertia about the gear axis including the beads' spin. `scale`
/// multiplies every bead's mass and inertia. Never throws.
struct LockedBedMoments {
  double mass_kg = 0.0;
  double centroid_x_m = 0.0, centroid_y_m = 0.0;  ///< 0 when mass_kg is 0
  double polar_inertia_kg_m2 = 0.0;
};
LockedBedMoments locked_bed_moments(const DamperModel& model, double scale = 1.0) noexcept;

/// Instantaneous load of a locked bed (point masses m_i at gear-frame positions r_i from the
/// axis, spin inertias I_i) under `motion`: F = sum m_i (Omega^2 r_i - alpha z x r_i + Rz(-theta)(g
/// - a_O)), T = -alpha sum (m_i |r_i,perp|^2 + I_i) + sum m_i (r_i x Rz(-theta)(g - a_O))_z.
/// Positions bead-major with `dim` components. Never throws.
DamperLoad locked_bed_load(const std::vector<double>& positions, int dim,
                           const std::vector<double>& masses, const std::vector<double>& inertias,
                           const GearBodyMotion& motion) noexcept;

}  // namespace damprig::damper
