#include "damprig/damper/dem_selector.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

namespace damprig::damper {
namespace {

int rank(DamperLevel l) {
  switch (l) {
    case DamperLevel::kNone:
      return 0;
    case DamperLevel::kLockedBed:
      return 1;
    case DamperLevel::kEffectiveMass:
      return 2;
    case DamperLevel::kFrictionPendulum:
      return 3;
    case DamperLevel::kPlasticSlug:
      return 3;
    case DamperLevel::kDem2d:
      return 5;
    case DamperLevel::kDem3d:
      return 6;
  }
  return 0;
}

}  // namespace

DamperSelection select_damper_level(const DamperModel& model, const DamperSelectorInput& in) {
  DamperSelection out;
  out.level = DamperLevel::kNone;
  out.steps_per_contact = model.steps_per_contact();
  const double omega = in.speed_rpm * 2.0 * std::numbers::pi / 60.0;
  const bool tight = in.tolerance < 0.05;
  const DamperLevel dem = tight ? DamperLevel::kDem3d : DamperLevel::kDem2d;
  auto raise = [&out](DamperLevel l) {
    if (rank(l) > rank(out.level)) out.level = l;
  };
  if (model.bead_count() == 0) out.reasons.push_back("no beads: none");

  // Scene-wide rules.
  if (in.mesh_period_s > 0.0 && model.longest_contact_time() > in.mesh_period_s / 20.0) {
    raise(DamperLevel::kDem3d);
    out.reasons.push_back(fmt::format(
        "longest contact {:.3g} s > T_m/20 = {:.3g} s (soft beads): impulsive models invalid, "
        "dem3d with the real modulus",
        model.longest_contact_time(), in.mesh_period_s / 20.0));
  }
  // A rattling pair is chaotic: a bead packing that differs by its jitter alone changes the
  // housing RMS by several percent at every level, the locked bed included. Measured on
  // chung2023 at 1200 rpm (open 87 % of the time), lead at 36 %, 0.3 s runs: the locked bed
  // 5.28-6.63 m/s^2 over five packings, 3D DEM 5.90-6.14 over three, their means 1.2 % apart.
  // A level changes nothing there, so this is a note, not a rule; judge such a scene by the
  // mean over packings (`model selector-check --packings`).
  if (in.mesh_separated_fraction > kRattleSeparatedFraction) {
    out.reasons.push_back(fmt::format(
        "the gear pair is open {:.1f} % of the time (rattle): single runs scatter by several "
        "percent between bead packings at any level; compare means over packings",
        100.0 * in.mesh_separated_fraction));
  }
  if (in.needs_restitution) {
    raise(DamperLevel::kDem3d);
    out.reasons.push_back("the result must depend on restitution (calibration): dem3d");
  }
  if (in.needs_bead_detail) {
    raise(dem);
    out.reasons.push_back(fmt::format("bead-level outputs requested: {}", damper_level_name(dem)));
  }

  // Per-hole regime.
  for (std::size_t h = 0; h < model.cavities().size(); ++h) {
    const auto& c = model.cavities()[h];
    const double rc = std::hypot(c.centre_x, c.centre_y);
    const double mu =
        std::max(model.pairs()[static_cast<std::size_t>(c.pair_bead_wall)].friction, 1e-6);
    const double w2 = omega * omega;
    const double s = w2 > 0.0
                         ? in.peak_angular_accel_rad_per_s2 / (mu * w2) +
                               (rc > 0.0 ? in.peak_centre_accel_m_per_s2 / (mu * w2 * rc) : 0.0)
                         : 1e300;
    const double l = (w2 > 0.0 && rc > 0.0)
                         ? (in.peak_centre_accel_m_per_s2 + in.gravity_m_per_s2) / (w2 * rc)
                         : 1e300;
    const double omega_g = rc > 0.0 ? std::sqrt(in.gravity_m_per_s2 / (mu * rc)) : 1e300;
    out.slip_number = std::max(out.slip_number, s);
    out.lift_number = std::max(out.lift_number, l);
    const std::string tag = fmt::format("hole {} (r_c = {:.4g} m, {} beads, fill {:.2f})", h, rc,
                                        c.bead_count, c.fill_ratio);
    if (!in.needs_damping) {
      raise(DamperLevel::kLockedBed);
      out.reasons.push_back(tag + ": damping not requested: locked_bed");
      continue;
    }
    if (s < 0.5 && l < 0.5 && omega > omega_g) {
      raise(DamperLevel::kLockedBed);
      out.reasons.push_back(
          fmt::format("{}: S = {:.3g} < 0.5, L = {:.3g} < 0.5, Omega = {:.4g} > sqrt(g/(mu r_c)) = "
                      "{:.4g} rad/s: "
                      "bed locked, locked_bed (no damping expected; e and mu unidentifiable)",
                      tag, s, l, omega, omega_g));
    } else if (l > 1.0 || omega <= omega_g) {
      const bool slug = c.fill_ratio >= 0.8 || c.bead_count >= 50;
      const DamperLevel lv = slug ? DamperLevel::kPlasticSlug : dem;
      raise(lv);
      out.reasons.push_back(
          fmt::format("{}: L = {:.3g}{} , Omega = {:.4g} vs sqrt(g/(mu r_c)) = {:.4g} rad/s: "
                      "lift-off or gravity "
                      "tumbling; {} -> {}",
                      tag, l, l > 1.0 ? " > 1" : "", omega, omega_g,
                      slug ? "bed moves as one mass (fill >= 0.8 or >= 50 beads)" : "few beads",
                      damper_level_name(lv)));
    } else if (s <= 2.0) {
      raise(DamperLevel::kFrictionPendulum);
      out.reasons.push_back(fmt::format(
          "{}: S = {:.3g} in [0.5, 2], L = {:.3g} < 1: intermittent slip, pendulum", tag, s, l));
    } else {
      raise(dem);
      out.reasons.push_back(
          fmt::format("{}: S = {:.3g} > 2: mixed regime, {}", tag, s, damper_level_name(dem)));
    }
  }
  if (in.override_level) {
    out.reasons.push_back(fmt::format("override: {} instead of {}",
                                      damper_level_name(*in.override_level),
                                      damper_level_name(out.level)));
    out.level = *in.override_level;
  }
  return out;
}

}  // namespace damprig::damper
