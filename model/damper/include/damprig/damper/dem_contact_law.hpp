#pragma once
// Contact laws of the particle-damper DEM. Each law is a params struct (chosen in the damper
// config by name), a compile step that derives the per-material-pair coefficients, and pure
// force functions. Per-contact history (tangential spring, rolling spring) lives in the DEM
// state and is passed in by reference.
//
// Conventions (docs/particle-damper.md):
//  * delta > 0 is the overlap (m); delta_dot > 0 while the bodies approach (m/s).
//  * The normal force is positive when repulsive.
//  * End of contact is declared per damper: tension allowed (force may be attractive until the
//    overlap returns to zero; the restitution then equals the input e exactly for both laws),
//    clamped at zero (physical, but restitution comes out higher than e), or clamped with the
//    Thornton, Cummins & Cleary (2013) damping that restores e within 0.003.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <variant>

#include "damprig/damper/dem_vec.hpp"

namespace damprig::damper {

/// Hertz–Mindlin (no-slip) with the EDEM/LIGGGHTS damping derived from restitution
/// (LIGGGHTS normal_model_hertz.h, tangential_model_history.h):
///   k_n = 4/3 E* sqrt(R* delta),  S_n = 2 E* sqrt(R* delta),  S_t = 8 G* sqrt(R* delta),
///   beta = ln e / sqrt(ln^2 e + pi^2),  gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*),
///   gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*),  F_n = k_n delta + gamma_n delta_dot.
/// Stiffness comes from the materials' Young's modulus and Poisson ratio.
struct HertzMindlinParams {};

/// Linear spring–dashpot parametrised by contact duration and restitution (MercuryDPM):
///   k_n = m* (pi^2 + ln^2 e) / t_c^2,  c_n = -2 m* ln e / t_c,  F_n = k_n delta + c_n delta_dot;
/// with tension allowed the rebound is exactly e after exactly t_c. Tangential spring
/// k_t = tangential_stiffness_ratio * k_n, damping c_t = tangential_stiffness_ratio * c_n.
struct LinearSpringDashpotParams {
  double contact_time_s = 1e-5;                   ///< t_c, s, > 0; the same for every pair
  double tangential_stiffness_ratio = 2.0 / 7.0;  ///< k_t/k_n, in (0, 1]
};

/// The contact law of a damper, named in config as "hertz_mindlin" or "linear".
using ContactLawParams = std::variant<HertzMindlinParams, LinearSpringDashpotParams>;

/// Config name of the law held by `p`.
std::string contact_law_name(const ContactLawParams& p);

/// How a contact ends (config: "tension", "clamp", "clamp_thornton").
enum class ContactEnd {
  kTensionAllowed,   ///< F_n may go negative until delta = 0 (LIGGGHTS limitForce off)
  kClamped,          ///< F_n = max(F_n, 0); restitution rises above e (e_clamp table)
  kClampedThornton,  ///< clamped, with Thornton's 2013 damping (Hertz law only)
};

/// Rolling resistance (config: "none", "epsd2").
enum class RollingModel {
  kNone,
  /// Elastic–plastic spring (LIGGGHTS epsd2): M_r += k_r w_rel dt, k_r = k_t R*^2,
  /// |M_r| <= mu_r R* |F_n|. Uses the spin relative to the partner (the wall co-rotates
  /// with the gear), so it is objective: a bead co-rotating with its hole feels no torque.
  kEpsd2,
};

/// Coefficients of one material pair, derived once by compile(). Immutable.
struct ContactPairCoefficients {
  bool hertz = true;  ///< Hertz–Mindlin (true) or linear (false)
  ContactEnd end = ContactEnd::kTensionAllowed;
  double restitution = 1.0;       ///< e, in [0.01, 1]
  double friction = 0.0;          ///< Coulomb mu, >= 0
  double rolling_friction = 0.0;  ///< mu_r (dimensionless, times R* gives a lever arm), >= 0
  double r_eff = 0.0;             ///< R*, m
  double m_eff = 0.0;             ///< m*, kg
  double e_star = 0.0;            ///< E*, Pa (Hertz)
  double g_star = 0.0;            ///< G*, Pa (Hertz)
  double beta = 0.0;              ///< ln e / sqrt(ln^2 e + pi^2), <= 0
  double thornton_gamma = 0.0;    ///< Thornton's gamma(e) (used with kClampedThornton)
  double k_n = 0.0;               ///< linear normal stiffness, N/m
  double c_n = 0.0;               ///< linear normal damping, N s/m
  double k_t = 0.0;               ///< linear tangential stiffness, N/m
  double c_t = 0.0;               ///< linear tangential damping, N s/m
  double contact_time_s = 0.0;    ///< elastic contact duration at the design impact speed, s
};

/// beta(e) = ln e / sqrt(ln^2 e + pi^2); 0 for e = 1. Precondition: 0 < e <= 1.
inline double restitution_beta(double e) noexcept {
  if (e >= 1.0) return 0.0;
  const double l = std::log(e);
  return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

/// Thornton, Cummins & Cleary (2013) damping factor for a clamped Hertz contact:
///   alpha(e) = e (h1 + e (h2 + ... + e h10)),  gamma = sqrt(1/(1 - (1+e)^2 exp(alpha)) - 1),
/// with the damping force 2 gamma sqrt(m* S_n) delta_dot. Fitted for 0.05 <= e <= 0.95; e = 1
/// returns 0 exactly. Precondition: 0 < e <= 1.
double thornton_gamma(double e) noexcept;

/// Hertz elastic contact duration of a head-on impact at speed v (m/s):
///   t_c = 2.8683 (m*^2 / (R* E*^2 v))^(1/5)  (s).
double hertz_contact_time(double m_eff, double r_eff, double e_star, double v) noexcept;
/// Hertz maximum overlap at impact speed v: delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) (m).
double hertz_max_overlap(double m_eff, double r_eff, double e_star, double v) noexcept;
/// Hertz peak force at impact speed v: F_max = 4/3 E* sqrt(R*) delta_max^(3/2) (N).
double hertz_peak_force(double m_eff, double r_eff, double e_star, double v) noexcept;

/// Restitution produced by a linear spring–dashpot (or the Tsuji–Hertz law, whose phase
/// plane maps onto it) of damping ratio zeta when the force is clamped at zero: the contact
/// ends when k x + c x' = 0 rather than at x = 0. Velocity-independent; e_clamp(1) = e^-2.
/// Precondition: 0 <= zeta <= 1.
double clamped_restitution(double zeta) noexcept;

/// Result of the normal-force law for one contact at one instant.
struct NormalForce {
  double force = 0.0;    ///< total normal force, N (> 0 repulsive)
  double elastic = 0.0;  ///< elastic part, N
  double energy = 0.0;  ///< elastic energy stored, J: (8/15) E* sqrt(R*) delta^(5/2) or k delta^2/2
  double k_t = 0.0;     ///< tangential stiffness at this overlap, N/m
  double c_t = 0.0;     ///< tangential damping at this overlap, N s/m
};

/// Normal force at overlap delta >= 0 (m) and approach rate delta_dot (m/s), per the law and
/// end-of-contact convention in `c`. Pure; never throws.
inline NormalForce normal_force(const ContactPairCoefficients& c, double delta,
                                double delta_dot) noexcept {
  NormalForce r;
  double damping;
  if (c.hertz) {
    const double sqrt_rd = std::sqrt(c.r_eff * delta);
    const double s_n = 2.0 * c.e_star * sqrt_rd;
    const double s_t = 8.0 * c.g_star * sqrt_rd;
    constexpr double kTsuji = 1.8257418583505538;  // 2 sqrt(5/6)
    r.elastic = (4.0 / 3.0) * c.e_star * sqrt_rd * delta;
    r.energy = 0.4 * r.elastic * delta;
    r.k_t = s_t;
    r.c_t = -kTsuji * c.beta * std::sqrt(s_t * c.m_eff);
    const double gamma_n = c.end == ContactEnd::kClampedThornton
                               ? 2.0 * c.thornton_gamma * std::sqrt(s_n * c.m_eff)
                               : -kTsuji * c.beta * std::sqrt(s_n * c.m_eff);
    damping = gamma_n * delta_dot;
  } else {
    r.elastic = c.k_n * delta;
    r.energy = 0.5 * r.elastic * delta;
    r.k_t = c.k_t;
    r.c_t = c.c_t;
    damping = c.c_n * delta_dot;
  }
  r.force = r.elastic + damping;
  if (c.end != ContactEnd::kTensionAllowed) r.force = std::max(r.force, 0.0);
  return r;
}

/// Tangential force with history (LIGGGHTS tangential_model_history): the stored spring
/// `xi` (m) is first projected onto the plane normal to `n` (not rescaled), then
/// xi += v_t dt and F_t = -k_t xi - c_t v_t. If |k_t xi| > mu |F_n| the force is capped at
/// mu |F_n| along -xi, the spring is reset to xi = -F_t/k_t and no tangential damping acts.
/// `v_t` is the tangential slip velocity of body i relative to j (m/s); the returned force
/// acts on i (N). Sets `sliding`. Pure apart from `xi`; never throws.
template <int D>
inline DemVec<D> tangential_force(const ContactPairCoefficients& c, const DemVec<D>& n,
                                  const DemVec<D>& v_t, double k_t, double c_t, double fn_abs,
                                  double dt, DemVec<D>& xi, bool& sliding) noexcept {
  xi -= dot(xi, n) * n;
  xi += v_t * dt;
  const DemVec<D> f_spring = -k_t * xi;
  const double cap = c.friction * fn_abs;
  // Squares decide (cap >= 0): most contacts stick, and their force needs no square root,
  // whose latency the decision would otherwise wait on.
  const double f_mag2 = dot(f_spring, f_spring);
  if (f_mag2 > cap * cap) {
    sliding = true;
    const double f_mag = std::sqrt(f_mag2);
    if (f_mag <= 0.0) return DemVec<D>{};
    const DemVec<D> f = f_spring * (cap / f_mag);
    xi = f * (-1.0 / k_t);
    return f;
  }
  sliding = false;
  return f_spring - c_t * v_t;
}

/// Rolling-resistance moment (epsd2) from the relative spin `w_rel` (rad/s, of i relative to
/// j or to the wall) with history `m_r` (N m): the part of w_rel about the normal `n` is
/// removed in 3D (torsion is not resisted), then M_r += k_r w_shear dt, capped at
/// mu_r R* |F_n|, k_r = k_t R*^2. Returns the moment on i, -M_r (N m). Never throws.
template <int D>
inline DemSpin<D> rolling_moment(const ContactPairCoefficients& c, const DemVec<D>& n,
                                 const DemSpin<D>& w_rel, double k_t, double fn_abs, double dt,
                                 DemSpin<D>& m_r) noexcept {
  DemSpin<D> w = w_rel;
  if constexpr (D == 3) {
    w -= dot(w, n) * n;
    m_r -= dot(m_r, n) * n;
  }
  const double k_r = k_t * c.r_eff * c.r_eff;
  m_r += w * (k_r * dt);
  const double cap = c.rolling_friction * c.r_eff * fn_abs;
  const double mag = norm(m_r);
  if (mag > cap) m_r *= (mag > 0.0 ? cap / mag : 0.0);
  return -m_r;
}

}  // namespace damprig::damper
