#pragma once
// The coupling interface the gear model calls, and the fidelity ladder behind it. Every level
// is a ParticleDamper: advance() takes the gear-body motion at the start of a gear step,
// sub-steps its own dynamics inside that step (multi-rate, like an ADAMS-EDEM co-simulation)
// and returns the step-averaged load on the gear.
#include <memory>
#include <string>
#include <string_view>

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

/// A particle damper at some fidelity level, coupled to one gear body.
class ParticleDamper {
 public:
  virtual ~ParticleDamper() = default;
  virtual DamperLevel level() const noexcept = 0;

  /// Advances the damper over one gear step of dt_gear seconds starting in state `motion`
  /// (angle, rate, angular acceleration, centre acceleration, gravity); inside the step the
  /// angular acceleration, centre acceleration and gravity are held and the angle and rate
  /// follow from them. Returns the load on the gear averaged over the step (impulse/dt_gear):
  /// force in inertial and gear-frame components (N) and torque about the gear axis (N m).
  /// `motion.time_s` is the step's start time (the caller's clock); the sub-steps are timed
  /// from it. When the damper's anomaly policy stops the run, or the load would be
  /// non-finite, status() says why and from then on the load is zero. Never throws.
  DamperLoad advance(const GearBodyMotion& motion, double dt_gear) noexcept;
  /// Ok, or why the damper stopped (cause, simulated time, numbers).
  const Status& status() const noexcept { return status_; }

  /// Energy audit since the first advance() (J); for the DEM levels the sum over holes.
  virtual DemEnergy energy() const = 0;
  /// Simulated time since the first advance(), s.
  double time_s() const noexcept { return time_s_; }
  /// Largest sub-step the level takes, s.
  virtual double max_substep() const noexcept = 0;

 protected:
  /// Called once, with the motion of the first advance().
  virtual void start(const GearBodyMotion& motion) = 0;
  /// Advances by h to the end state `end`; returns the load averaged over the sub-step.
  virtual DamperLoad substep(const GearBodyMotion& end, double h) = 0;
  /// The level's anomaly policy after a sub-step; the DEM levels override it.
  virtual Status policy_status() const noexcept { return {}; }

 private:
  bool started_ = false;
  double time_s_ = 0.0;
  Status status_;
};

/// Builds the damper of `level` from a compiled model. The DEM levels compile their own copy
/// of model.spec() with dimension 2 or 3 (so a model compiled in 3D can run as P2); the
/// reduced levels use its geometry, masses, initial layout and [damper.reduced] parameters.
/// Throws ConfigError when the level cannot be built from this spec.
std::unique_ptr<ParticleDamper> make_particle_damper(const DamperModel& model, DamperLevel level);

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

/// The DEM levels, exposed for tests and benchmarks that need the bead state.
template <int D>
class DemDamper final : public ParticleDamper {
 public:
  /// Precondition: model.dimension() == D.
  explicit DemDamper(DamperModel model);
  DamperLevel level() const noexcept override {
    return D == 2 ? DamperLevel::kDem2d : DamperLevel::kDem3d;
  }
  DemEnergy energy() const override { return total_energy(state_); }
  double max_substep() const noexcept override { return model_.dt(); }
  const DamperModel& model() const noexcept { return model_; }
  const DemState<D>& state() const noexcept { return state_; }

 protected:
  void start(const GearBodyMotion& motion) override;
  DamperLoad substep(const GearBodyMotion& end, double h) override;
  Status policy_status() const noexcept override;

 private:
  DamperModel model_;
  DemState<D> state_;
  double dt_ = 0.0;
};

}  // namespace damprig::damper
