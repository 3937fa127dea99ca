#pragma once
// "Model only what the scene needs": picks the cheapest damper level that the scene's slip
// and lift numbers, contact durations, requested outputs and tolerance allow, and says why.
#include <optional>
#include <string>
#include <vector>

#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_particle_damper.hpp"

namespace damprig::damper {

/// What the selector knows about the scene (from a P0 run of the gear model, or the drive).
struct DamperSelectorInput {
  double speed_rpm = 600.0;                    ///< gear speed, >= 0
  double peak_angular_accel_rad_per_s2 = 0.0;  ///< peak |dOmega/dt| of the vibration at the holes
  double peak_centre_accel_m_per_s2 = 0.0;     ///< peak |a_O| (gear-centre translation)
  double gravity_m_per_s2 = 9.81;              ///< |g| in the gear plane
  double mesh_period_s = 0.0;                  ///< T_m; 0 = unknown (skips the impulsive check)
  /// Fraction of the time the gear pair's drive flank is open (rattle), in [0, 1]; from the
  /// locked-bed probe in a scene, 0 when unknown.
  double mesh_separated_fraction = 0.0;
  bool needs_restitution = false;  ///< calibration of e, or a conclusion that depends on e
  bool needs_bead_detail = false;  ///< bead trajectories / per-bead outputs requested
  bool needs_damping = true;       ///< the damper's dissipation is an output (else P0 is enough)
  double tolerance = 0.05;         ///< allowed relative error of the requested outputs, > 0
  std::optional<DamperLevel> override_level;  ///< forces the level (reasons still reported)
};

/// Open-flank time fraction above which the selector notes that the gear pair rattles.
inline constexpr double kRattleSeparatedFraction = 0.01;

/// The selector's verdict for the scene, with its reasons in plain text.
struct DamperSelection {
  DamperLevel level = DamperLevel::kLockedBed;
  double slip_number = 0.0;  ///< max over holes of S = alpha/(mu Omega^2) + a_O/(mu Omega^2 r_c)
  double lift_number = 0.0;  ///< max over holes of L = (a_O + g)/(Omega^2 r_c)
  double steps_per_contact = 0.0;    ///< of the DEM time step over the shortest contact
  std::vector<std::string> reasons;  ///< one line per rule that fired, per hole
};

/// Applies the rules of docs/particle-damper.md ("Selector"), per hole, and keeps the highest
/// level any hole needs:
///  * no holes with beads -> none;
///  * a contact longer than T_m/20 (rubber) -> dem3d with the real modulus;
///  * needs_restitution -> dem3d; needs_bead_detail -> dem2d (dem3d if tolerance < 0.05);
///  * S < 0.5, L < 0.5 and Omega > sqrt(g/(mu r_c)) -> locked_bed ("no damping expected");
///  * L > 1 or Omega below sqrt(g/(mu r_c)) -> slug if fill >= 0.8 or >= 50 beads, else dem2d
///    (dem3d if tolerance < 0.05);
///  * 0.5 <= S <= 2 and L < 1 -> pendulum; S > 2 -> dem2d (dem3d if tolerance < 0.05);
///  * needs_damping false -> locked_bed whatever the regime.
/// A gear pair open more than 1 % of the time (rattle) adds a reason line that its runs scatter
/// between bead packings; it does not change the level. An override replaces the level and is
/// reported as a reason. Never throws.
DamperSelection select_damper_level(const DamperModel& model, const DamperSelectorInput& in);

}  // namespace damprig::damper
