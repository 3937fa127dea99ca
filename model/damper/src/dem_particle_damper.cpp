#include "damprig/damper/dem_particle_damper.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/damper/dem_simulation.hpp"

namespace damprig::damper {
namespace {

using Vec3 = std::array<double, 3>;

// Gear frame quantities of one motion sample: rate, acceleration, (g - a_O) in gear frame.
struct FrameSample {
  double omega, alpha;
  Vec3 field;
};

FrameSample sample(const GearBodyMotion& m) {
  const Vec3 gi = {m.gravity_m_per_s2[0] - m.centre_accel_m_per_s2[0],
                   m.gravity_m_per_s2[1] - m.centre_accel_m_per_s2[1],
                   m.gravity_m_per_s2[2] - m.centre_accel_m_per_s2[2]};
  return {m.rate_rad_per_s, m.accel_rad_per_s2, inertial_to_gear(gi, m.angle_rad)};
}

DamperLoad make_load(const Vec3& fg, double torque, double angle) {
  DamperLoad l;
  l.force_gear_frame_n = fg;
  l.force_n = gear_to_inertial(fg, angle);
  l.torque_n_m = torque;
  return l;
}

DamperLoad average(const DamperLoad& a, const DamperLoad& b) {
  DamperLoad l;
  for (std::size_t k = 0; k < 3; ++k) {
    l.force_n[k] = 0.5 * (a.force_n[k] + b.force_n[k]);
    l.force_gear_frame_n[k] = 0.5 * (a.force_gear_frame_n[k] + b.force_gear_frame_n[k]);
  }
  l.torque_n_m = 0.5 * (a.torque_n_m + b.torque_n_m);
  return l;
}

// Positions from the gear axis, masses and inertias of the model's initial layout.
struct Layout {
  std::vector<double> positions, masses, inertias;
  int dim = 3;
};

Layout layout_of(const DamperModel& model) {
  Layout l;
  l.dim = model.dimension();
  const auto& init = model.initial_positions();
  for (const auto& c : model.cavities()) {
    for (int b = 0; b < c.bead_count; ++b) {
      const auto base = static_cast<std::size_t>((c.first_bead + b) * l.dim);
      l.positions.push_back(init[base] + c.centre_x);
      l.positions.push_back(init[base + 1] + c.centre_y);
      if (l.dim == 3) l.positions.push_back(init[base + 2]);
      l.masses.push_back(c.bead_mass);
      l.inertias.push_back(c.bead_inertia);
    }
  }
  return l;
}

// A rigid bed's load depends on its moments only, so its thousands of beads collapse into
// one point mass at the centroid with the remaining polar inertia: the same load to
// rounding, at O(1) instead of O(beads) per sub-step.
Layout collapsed(const LockedBedMoments& b, int dim) {
  Layout r;
  r.dim = dim;
  if (b.mass_kg <= 0) return r;
  const double xc = b.centroid_x_m, yc = b.centroid_y_m;
  r.positions = {xc, yc};
  if (dim == 3) r.positions.push_back(0.0);
  r.masses = {b.mass_kg};
  r.inertias = {b.polar_inertia_kg_m2 - b.mass_kg * (xc * xc + yc * yc)};
  return r;
}

// Each level is a kernel: its compiled constants, a State type (the alternative of
// DamperLevelState it runs on) and const start / substep / energy / policy functions.

// ---- P-none ---------------------------------------------------------------------------------
struct NoneKernel {
  using State = std::monostate;
  static constexpr DamperLevel kLevel = DamperLevel::kNone;
  double max_substep() const noexcept { return 1e300; }
  State initial() const { return {}; }
  void start(State&, const GearBodyMotion&) const noexcept {}
  DamperLoad substep(State&, const GearBodyMotion&, double) const noexcept { return {}; }
  DemEnergy energy(const State&) const noexcept { return {}; }
  Status policy(const State&) const noexcept { return {}; }
};

// ---- P0: locked bed -------------------------------------------------------------------------
struct LockedBedKernel {
  using State = LockedBedState;
  static constexpr DamperLevel kLevel = DamperLevel::kLockedBed;
  LockedBedKernel(const DamperModel& model, double scale = 1.0)
      : layout(collapsed(locked_bed_moments(model, scale), model.dimension())), dt(model.dt()) {}
  Layout layout;
  double dt;

  double max_substep() const noexcept { return dt; }
  State initial() const { return {}; }
  void start(State& st, const GearBodyMotion& m) const noexcept {
    st.last = locked_bed_load(layout.positions, layout.dim, layout.masses, layout.inertias, m);
    st.last_rate_rad_per_s = m.rate_rad_per_s;
    st.last_field_power_w = audit(st, m);
    st.energy.initial = st.energy.kinetic;
  }
  DamperLoad substep(State& st, const GearBodyMotion& end, double h) const noexcept {
    const DamperLoad now =
        locked_bed_load(layout.positions, layout.dim, layout.masses, layout.inertias, end);
    // The gear does work on the bed through the torque; nothing is dissipated.
    st.energy.work_walls +=
        -0.5 * h *
        (now.torque_n_m * end.rate_rad_per_s + st.last.torque_n_m * st.last_rate_rad_per_s);
    const double p = audit(st, end);
    st.energy.work_field += 0.5 * h * (p + st.last_field_power_w);
    st.last_field_power_w = p;
    const DamperLoad avg = average(st.last, now);
    st.last = now;
    st.last_rate_rad_per_s = end.rate_rad_per_s;
    return avg;
  }
  DemEnergy energy(const State& st) const noexcept { return st.energy; }
  Status policy(const State&) const noexcept { return {}; }

  // Kinetic energy of the bed turning with the gear (about the axis, spins included) into
  // the audit; returns the power of the field (g - a_O) on it. The torque's work then closes
  // the audit.
  double audit(State& st, const GearBodyMotion& m) const noexcept {
    const FrameSample f = sample(m);
    double t = 0.0, p = 0.0;
    const auto d = static_cast<std::size_t>(layout.dim);
    for (std::size_t b = 0; b < layout.masses.size(); ++b) {
      const double x = layout.positions[b * d], y = layout.positions[b * d + 1];
      t += 0.5 * (layout.masses[b] * (x * x + y * y) + layout.inertias[b]) * f.omega * f.omega;
      p += layout.masses[b] * f.omega * (-y * f.field[0] + x * f.field[1]);
    }
    st.energy.kinetic = t;
    return p;
  }
};

// ---- P1a: plastic slug ----------------------------------------------------------------------
// Each hole's bed as one point mass in the gear plane, free inside a circle of radius
// slug_clearance about the hole centre. Two modes:
//  * flight: symplectic Euler with the Coriolis rotation; on reaching the circle it loses its
//    outward normal velocity (times 1 + e_slug) and Coulomb friction bounded by mu times the
//    normal impulse acts on the tangential velocity. Dissipation is the kinetic energy lost in
//    the impulses, relative to the wall point (at rest in the gear frame).
//  * riding the circle (after a landing it cannot rebound from within a step): the pendulum's
//    equations on the clearance circle, N = m (a . u + v_t^2/rho + 2 Omega v_t), implicit
//    Coulomb friction, lift-off when N falls below zero.
// The riding mode matters: a slug held against the wall by the frame forces and projected
// back each step would lose m (h a_n)^2 / 2 per step to the projection and book it as
// collision loss, an O(h) artefact that looked like damping in a pinned bed.
struct SlugKernel {
  using State = SlugState;
  static constexpr DamperLevel kLevel = DamperLevel::kPlasticSlug;
  struct Hole {
    double cx = 0, cy = 0, mass = 0, clearance = 0, restitution = 0, friction = 0;
  };
  std::vector<Hole> holes;
  double dt;

  explicit SlugKernel(const DamperModel& model) : dt(std::min(model.dt() * 10.0, 1e-5)) {
    for (const auto& c : model.cavities()) {
      Hole h;
      h.cx = c.centre_x;
      h.cy = c.centre_y;
      h.mass = c.bead_mass * c.bead_count;
      h.clearance = c.slug_clearance;
      h.restitution = c.slug_restitution;
      h.friction = model.pairs()[static_cast<std::size_t>(c.pair_bead_wall)].friction;
      holes.push_back(h);
    }
  }
  double max_substep() const noexcept { return dt; }
  State initial() const {
    State st;
    for (const auto& h : holes) {
      // Start resting on the outermost point of the clearance circle.
      SlugHoleState s;
      const double r = std::hypot(h.cx, h.cy);
      s.x_m = r > 0.0 ? h.clearance * h.cx / r : h.clearance;
      s.y_m = r > 0.0 ? h.clearance * h.cy / r : 0.0;
      s.riding = h.clearance > 0.0;
      st.holes.push_back(s);
    }
    return st;
  }
  void start(State& st, const GearBodyMotion& m) const noexcept {
    const FrameSample f = sample(m);
    st.omega_prev_rad_per_s = f.omega;
    kinetic(st, f, true);
  }
  DamperLoad substep(State& st, const GearBodyMotion& end, double h) const noexcept {
    const FrameSample f = sample(end);
    Vec3 force{0.0, 0.0, 0.0};
    double torque = 0.0;
    for (std::size_t i = 0; i < holes.size(); ++i) {
      if (st.holes[i].riding && ride(st, holes[i], st.holes[i], f, h, force, torque)) continue;
      fly(st, holes[i], st.holes[i], f, h, force, torque);
    }
    st.omega_prev_rad_per_s = f.omega;
    const double p = kinetic(st, f, false);
    st.energy.work_field += 0.5 * h * (p + st.field_power_prev_w);
    st.field_power_prev_w = p;
    return make_load(force, torque, end.angle_rad);
  }
  DemEnergy energy(const State& st) const noexcept { return st.energy; }
  Status policy(const State&) const noexcept { return {}; }

  // Frame acceleration (centrifugal, Euler, field) at the slug's position, gear frame.
  static std::array<double, 2> frame_accel(const Hole& c, const SlugHoleState& s,
                                           const FrameSample& f) noexcept {
    const double rx = c.cx + s.x_m, ry = c.cy + s.y_m;
    return {f.omega * f.omega * rx + f.alpha * ry + f.field[0],
            f.omega * f.omega * ry - f.alpha * rx + f.field[1]};
  }

  // One step on the clearance circle; false (and riding off) when the wall lets go.
  static bool ride(State& st, const Hole& c, SlugHoleState& s, const FrameSample& f, double h,
                   Vec3& force, double& torque) noexcept {
    const double rho = c.clearance;
    const double ux = s.x_m / rho, uy = s.y_m / rho, tx = -uy, ty = ux;
    const auto a = frame_accel(c, s, f);
    const double v_t = s.vx_m_per_s * tx + s.vy_m_per_s * ty;
    const double n = c.mass * (a[0] * ux + a[1] * uy + v_t * v_t / rho + 2.0 * f.omega * v_t);
    if (n <= 0.0) {
      s.riding = false;
      return false;
    }
    const double a_t = a[0] * tx + a[1] * ty;
    const double v_free = v_t + h * a_t;
    const double dv_cap = h * c.friction * n / c.mass;
    double fric = 0.0, v_new = 0.0;
    if (std::abs(v_free) <= dv_cap) {
      fric = -c.mass * (v_t / h + a_t);  // sticks: friction removes the whole tangential motion
    } else {
      fric = -std::copysign(c.friction * n, v_free);
      v_new = v_free + fric * h / c.mass;
    }
    st.energy.dissipated_tangential -= fric * 0.5 * (v_t + v_new) * h;
    // Wall on slug: -N u + F t; its power through the wall point's velocity Omega z x r.
    const double rx = c.cx + s.x_m, ry = c.cy + s.y_m;
    const double fx = -n * ux + fric * tx, fy = -n * uy + fric * ty;
    st.energy.work_walls += h * f.omega * (rx * fy - ry * fx);
    force[0] -= fx;
    force[1] -= fy;
    torque -= rx * fy - ry * fx;
    // Rotate along the circle by the step's angle (a slug at rest stays bit-exactly put, so
    // rounding seeds no motion along a frictionless wall).
    const double dpsi = h * 0.5 * (v_t + v_new) / rho;
    const double cs = std::cos(dpsi), sn = std::sin(dpsi);
    const double nux = cs * ux + sn * tx, nuy = cs * uy + sn * ty;
    s.x_m = rho * nux;
    s.y_m = rho * nuy;
    s.vx_m_per_s = -v_new * nuy;
    s.vy_m_per_s = v_new * nux;
    return true;
  }

  void fly(State& st, const Hole& c, SlugHoleState& s, const FrameSample& f, double h, Vec3& force,
           double& torque) const noexcept {
    const double om = 0.5 * (st.omega_prev_rad_per_s + f.omega);
    const double cr = std::cos(-2.0 * om * h), sr = std::sin(-2.0 * om * h);
    // Kick (frame terms at the end of the step), Coriolis rotation, drift.
    const auto a = frame_accel(c, s, f);
    s.vx_m_per_s += h * a[0];
    s.vy_m_per_s += h * a[1];
    const double vx = cr * s.vx_m_per_s - sr * s.vy_m_per_s;
    const double vy = sr * s.vx_m_per_s + cr * s.vy_m_per_s;
    s.vx_m_per_s = vx;
    s.vy_m_per_s = vy;
    s.x_m += h * s.vx_m_per_s;
    s.y_m += h * s.vy_m_per_s;
    const double rho = std::hypot(s.x_m, s.y_m);
    if (rho <= c.clearance || rho <= 0.0) return;
    // Contact with the clearance circle: project, normal then friction impulse.
    const double nx = s.x_m / rho, ny = s.y_m / rho;
    s.x_m = c.clearance * nx;
    s.y_m = c.clearance * ny;
    const double vn = s.vx_m_per_s * nx + s.vy_m_per_s * ny;
    if (vn <= 0.0) return;
    const auto ke = [&] {
      return 0.5 * c.mass * (s.vx_m_per_s * s.vx_m_per_s + s.vy_m_per_s * s.vy_m_per_s);
    };
    const double ke0 = ke();
    const double dvn = (1.0 + c.restitution) * vn;
    s.vx_m_per_s -= dvn * nx;
    s.vy_m_per_s -= dvn * ny;
    const double ke1 = ke();
    const double tx = -ny, ty = nx;
    const double vt = s.vx_m_per_s * tx + s.vy_m_per_s * ty;
    const double dvt = std::copysign(std::min(std::abs(vt), c.friction * dvn), vt);
    s.vx_m_per_s -= dvt * tx;
    s.vy_m_per_s -= dvt * ty;
    const double ke2 = ke();
    st.energy.dissipated_normal += ke0 - ke1;
    st.energy.dissipated_tangential += ke1 - ke2;
    // Impulse on the slug; its reaction, spread over the step, loads the gear.
    const double jx = -c.mass * (dvn * nx + dvt * tx), jy = -c.mass * (dvn * ny + dvt * ty);
    const double px = c.cx + s.x_m, py = c.cy + s.y_m;
    st.energy.work_walls += f.omega * (px * jy - py * jx);  // J . (Omega z x r_c)
    force[0] -= jx / h;
    force[1] -= jy / h;
    torque -= (px * jy - py * jx) / h;
    // A rebound slower than what the frame forces add in one step cannot leave the wall: it
    // is absorbed into the ride, and its kinetic energy booked as collision loss.
    const auto a_end = frame_accel(c, s, f);
    const double a_n = a_end[0] * nx + a_end[1] * ny;
    if (c.restitution * vn <= h * std::max(a_n, 0.0)) {
      const double vr = s.vx_m_per_s * nx + s.vy_m_per_s * ny;  // -e vn
      s.vx_m_per_s -= vr * nx;
      s.vy_m_per_s -= vr * ny;
      st.energy.dissipated_normal += 0.5 * c.mass * vr * vr;
      s.riding = true;
    }
  }

  // Kinetic energy into the audit; returns the field's power on the slugs.
  double kinetic(State& st, const FrameSample& f, bool initial_energy) const noexcept {
    double t = 0.0, p = 0.0;
    for (std::size_t i = 0; i < holes.size(); ++i) {
      const auto& c = holes[i];
      const auto& s = st.holes[i];
      const double rx = c.cx + s.x_m, ry = c.cy + s.y_m;
      const double vx = s.vx_m_per_s - f.omega * ry, vy = s.vy_m_per_s + f.omega * rx;
      t += 0.5 * c.mass * (vx * vx + vy * vy);
      p += c.mass * (f.field[0] * vx + f.field[1] * vy);
    }
    st.energy.kinetic = t;
    if (initial_energy) {
      st.energy.initial = t;
      st.field_power_prev_w = p;
    }
    return p;
  }
};

// ---- P1b: friction pendulum -----------------------------------------------------------------
// Each hole's bed as a point mass M on a circular track of radius rho about the hole centre
// (rho = distance of the initial bed centroid from the hole centre), angle psi in the gear
// frame. Normal force N = M (a . u + rho psi'^2 + 2 Omega rho psi'), tangential
// M rho psi'' = M a . t + F. Sliding: F = -mu N sign(psi'), stick when |M a . t| <= mu N.
// Rolling (a sphere rolling on the track): (7/5) rho psi'' = a . t + (2/5) R_b alpha, no loss.
struct PendulumKernel {
  using State = PendulumState;
  static constexpr DamperLevel kLevel = DamperLevel::kFrictionPendulum;
  struct Hole {
    double cx = 0, cy = 0, mass = 0, rho = 0, bead_radius = 0, friction = 0;
    double psi0 = 0;  ///< initial track angle, rad
  };
  bool rolling;
  double dt;
  std::vector<Hole> holes;

  explicit PendulumKernel(const DamperModel& model)
      : rolling(model.spec().reduced.pendulum_rolling), dt(std::min(model.dt() * 10.0, 1e-5)) {
    const auto& init = model.initial_positions();
    const int dim = model.dimension();
    for (const auto& c : model.cavities()) {
      Hole h;
      h.cx = c.centre_x;
      h.cy = c.centre_y;
      h.mass = c.bead_mass * c.bead_count;
      h.bead_radius = c.bead_radius;
      h.friction = model.pairs()[static_cast<std::size_t>(c.pair_bead_wall)].friction;
      double sx = 0.0, sy = 0.0;
      for (int b = 0; b < c.bead_count; ++b) {
        const auto base = static_cast<std::size_t>((c.first_bead + b) * dim);
        sx += init[base];
        sy += init[base + 1];
      }
      sx /= c.bead_count;
      sy /= c.bead_count;
      h.rho = std::hypot(sx, sy);
      if (h.rho <= 0.0) h.rho = c.hole_radius - c.bead_radius;
      h.psi0 = std::atan2(sy, sx);
      holes.push_back(h);
    }
  }
  double max_substep() const noexcept { return dt; }
  State initial() const {
    State st;
    for (const auto& h : holes) st.holes.push_back({h.psi0, 0.0, 0.0, 0.0});
    return st;
  }
  void start(State& st, const GearBodyMotion& m) const noexcept {
    st.walls_power_prev_w = walls_power(st, sample(m), nullptr);
    st.energy.initial = st.energy.kinetic;
  }
  DamperLoad substep(State& st, const GearBodyMotion& end, double h) const noexcept {
    const FrameSample f = sample(end);
    for (std::size_t i = 0; i < holes.size(); ++i) {
      const Hole& c = holes[i];
      PendulumHoleState& s = st.holes[i];
      const double ux = std::cos(s.psi_rad), uy = std::sin(s.psi_rad);
      const double tx = -uy, ty = ux;
      const double rx = c.cx + c.rho * ux, ry = c.cy + c.rho * uy;
      const double ax = f.omega * f.omega * rx + f.alpha * ry + f.field[0];
      const double ay = f.omega * f.omega * ry - f.alpha * rx + f.field[1];
      const double a_t = ax * tx + ay * ty;
      const double a_u = ax * ux + ay * uy;
      double n = c.mass * (a_u + c.rho * s.rate_rad_per_s * s.rate_rad_per_s +
                           2.0 * f.omega * c.rho * s.rate_rad_per_s);
      if (n < 0.0) {
        ++st.lift_steps;
        n = 0.0;
      }
      double fric = 0.0;
      if (rolling) {
        const double acc = (a_t + 0.4 * c.bead_radius * f.alpha) / (1.4 * c.rho);
        s.rate_rad_per_s += h * acc;
        // Friction that enforces rolling: F = M (rho psi'' - a_t).
        fric = c.mass * (c.rho * acc - a_t);
      } else {
        // Implicit Coulomb: friction opposes the velocity the step would reach without it and
        // stops the bed when it can remove all of it.
        const double cap = c.friction * n;
        const double v_free = s.rate_rad_per_s + h * a_t / c.rho;
        const double dv_fric = h * cap / (c.mass * c.rho);
        const double old_rate = s.rate_rad_per_s;
        if (std::abs(v_free) <= dv_fric) {
          s.rate_rad_per_s = 0.0;
          fric = -c.mass * (c.rho * old_rate / h + a_t);
        } else {
          fric = -std::copysign(cap, v_free);
          s.rate_rad_per_s = v_free + fric * h / (c.mass * c.rho);
        }
        // Friction power at the mean velocity of the step.
        st.energy.dissipated_tangential -= fric * c.rho * 0.5 * (old_rate + s.rate_rad_per_s) * h;
      }
      s.psi_rad += h * s.rate_rad_per_s;
      s.normal_n = n;
      s.friction_n = fric;
    }
    Vec3 force{0.0, 0.0, 0.0};
    double torque = 0.0;
    for (std::size_t i = 0; i < holes.size(); ++i) {
      const Hole& c = holes[i];
      const PendulumHoleState& s = st.holes[i];
      const double ux = std::cos(s.psi_rad), uy = std::sin(s.psi_rad);
      const double tx = -uy, ty = ux;
      const double rx = c.cx + c.rho * ux, ry = c.cy + c.rho * uy;
      // Gear on bed: -N u + F t; the gear feels the opposite.
      const double fx = s.normal_n * ux - s.friction_n * tx;
      const double fy = s.normal_n * uy - s.friction_n * ty;
      force[0] += fx;
      force[1] += fy;
      torque += rx * fy - ry * fx;
    }
    const double p = walls_power(st, f, &torque);
    st.energy.work_walls += 0.5 * h * (p + st.walls_power_prev_w);
    st.walls_power_prev_w = p;
    return make_load(force, torque, end.angle_rad);
  }
  DemEnergy energy(const State& st) const noexcept { return st.energy; }
  Status policy(const State&) const noexcept { return {}; }

  // Updates the kinetic energy; returns the power of the gear on the beds (-Omega T).
  double walls_power(State& st, const FrameSample& f, const double* torque) const noexcept {
    double t = 0.0;
    for (std::size_t i = 0; i < holes.size(); ++i) {
      const Hole& c = holes[i];
      const PendulumHoleState& s = st.holes[i];
      const double ux = std::cos(s.psi_rad), uy = std::sin(s.psi_rad);
      const double rx = c.cx + c.rho * ux, ry = c.cy + c.rho * uy;
      const double vx = -c.rho * s.rate_rad_per_s * uy - f.omega * ry;
      const double vy = c.rho * s.rate_rad_per_s * ux + f.omega * rx;
      t += 0.5 * c.mass * (vx * vx + vy * vy);
      if (rolling) {
        const double w = f.omega - c.rho * s.rate_rad_per_s / c.bead_radius;
        t += 0.5 * 0.4 * c.mass * c.bead_radius * c.bead_radius * w * w;
      }
    }
    st.energy.kinetic = t;
    return torque ? -f.omega * *torque : 0.0;
  }
};

// ---- P1c: effective mass and torsional loss factor -------------------------------------------
// A fraction of the bed moves with the gear (locked-bed load scaled by effective_mass_ratio);
// the rest is represented by a torsional viscous damper on the angular vibration,
// T = -c (Omega - mean Omega), c = eta 2 pi f_ref J_bed, J_bed = sum m r^2 (the loss factor
// eta at f_ref of an equivalent Kelvin element); mean Omega is an exponential average.
struct EffectiveMassKernel {
  using State = EffectiveMassState;
  static constexpr DamperLevel kLevel = DamperLevel::kEffectiveMass;
  Layout locked;
  double dt;
  double c = 0.0, tau = 0.02;

  explicit EffectiveMassKernel(const DamperModel& model)
      : locked(collapsed(locked_bed_moments(model, model.spec().reduced.effective_mass_ratio),
                         model.dimension())),
        dt(std::min(model.dt() * 10.0, 1e-5)) {
    const auto& r = model.spec().reduced;
    const auto full = layout_of(model);
    double j = 0.0;
    for (std::size_t b = 0; b < full.masses.size(); ++b) {
      const double x = full.positions[b * static_cast<std::size_t>(full.dim)];
      const double y = full.positions[b * static_cast<std::size_t>(full.dim) + 1];
      j += full.masses[b] * (x * x + y * y);
    }
    c = r.loss_factor * 2.0 * 3.141592653589793 * r.reference_hz * j;
    tau = r.mean_rate_time_constant_s;
  }
  double max_substep() const noexcept { return dt; }
  State initial() const { return {}; }
  void start(State& st, const GearBodyMotion& m) const noexcept {
    st.mean_rate_rad_per_s = m.rate_rad_per_s;
    st.last = load(st, m);
  }
  DamperLoad substep(State& st, const GearBodyMotion& end, double h) const noexcept {
    st.mean_rate_rad_per_s += (end.rate_rad_per_s - st.mean_rate_rad_per_s) * (h / (tau + h));
    const DamperLoad now = load(st, end);
    const double w = end.rate_rad_per_s - st.mean_rate_rad_per_s;
    st.energy.dissipated_tangential += c * w * w * h;
    const DamperLoad avg = average(st.last, now);
    st.last = now;
    return avg;
  }
  DemEnergy energy(const State& st) const noexcept { return st.energy; }
  Status policy(const State&) const noexcept { return {}; }

  DamperLoad load(const State& st, const GearBodyMotion& m) const noexcept {
    DamperLoad l = locked_bed_load(locked.positions, locked.dim, locked.masses, locked.inertias, m);
    l.torque_n_m -= c * (m.rate_rad_per_s - st.mean_rate_rad_per_s);
    return l;
  }
};

// ---- P2 / P3: DEM ---------------------------------------------------------------------------
template <int D>
struct DemKernel {
  using State = DemState<D>;
  static constexpr DamperLevel kLevel = D == 2 ? DamperLevel::kDem2d : DamperLevel::kDem3d;
  std::shared_ptr<const DamperModel> model;  ///< of dimension D

  double max_substep() const noexcept { return model->dt(); }
  State initial() const { return State(*model); }
  void start(State& st, const GearBodyMotion& motion) const noexcept {
    dem_initialize(*model, st, motion);
  }
  DamperLoad substep(State& st, const GearBodyMotion& end, double h) const noexcept {
    const DamperLoad before = dem_instant_load(st);
    dem_step(*model, st, end, h);
    // Velocity Verlet's impulse over the step is the trapezoid of the end forces.
    return average(before, dem_instant_load(st));
  }
  DemEnergy energy(const State& st) const noexcept { return total_energy(st); }
  Status policy(const State& st) const noexcept { return dem_policy_status(*model, st); }
};

// The same damper in another dimension: bead counts become fill ratios (volume in 3D, area in
// 2D), so a 3D bed of fill phi is represented by a 2D bed of area fraction phi. A 2D bed of
// fill phi holds far fewer beads (9 discs for 81 spheres of 5 mm in a 25 x 30 mm hole), so the
// 2D beads get the 3D bed's mass per hole through their density: with sphere masses the 2D
// bed was 9x too light, and a coupled run saw a nearly empty hole (housing RMS 2.6 % off the
// 3D reference, as far off as no beads at all).
// Precondition: dim differs from model.dimension() (the same dimension shares the model).
DamperModel recompile(const DamperModel& model, int dim) {
  DamperSpec s = model.spec();
  s.dimension = dim;
  for (std::size_t i = 0; i < s.cavities.size(); ++i) {
    auto& c = s.cavities[i];
    if (!c.bead_count) continue;
    for (const auto& hole : model.cavities()) {
      if (hole.spec_index == static_cast<int>(i)) {
        c.fill_ratio = std::max(hole.fill_ratio, 1e-6);
        break;
      }
    }
    c.bead_count.reset();
  }
  const DamperModel plain = compile(s);
  // Per cavity set: a copy of its bead material, density scaled to the source bed's mass.
  for (std::size_t i = 0; i < s.cavities.size(); ++i) {
    double m_src = 0.0, m_new = 0.0;
    for (const auto& h : model.cavities()) {
      if (h.spec_index == static_cast<int>(i)) m_src += h.bead_mass * h.bead_count;
    }
    for (const auto& h : plain.cavities()) {
      if (h.spec_index == static_cast<int>(i)) m_new += h.bead_mass * h.bead_count;
    }
    if (m_new <= 0.0 || m_src <= 0.0) continue;
    auto& c = s.cavities[i];
    const std::string base = c.material;
    const double k = m_src / m_new;
    const std::string name = fmt::format("{} ({}D, mass x{:.3g})", base, dim, k);
    auto mat = std::find_if(s.materials.begin(), s.materials.end(),
                            [&](const DemMaterialSpec& m) { return m.name == base; });
    DemMaterialSpec scaled = *mat;
    scaled.name = name;
    scaled.density_kg_per_m3 *= k;
    s.materials.push_back(scaled);
    std::vector<DemInteractionSpec> added;
    for (const auto& in : s.interactions) {
      const bool a = in.material_a == base, b = in.material_b == base;
      if (!a && !b) continue;
      DemInteractionSpec copy = in;
      if (a) copy.material_a = name;
      if (b) copy.material_b = name;
      added.push_back(copy);
      if (a && b && s.gear_material == base) {  // beads of the gear's own material: the wall
        copy.material_b = base;
        added.push_back(copy);
      }
    }
    s.interactions.insert(s.interactions.end(), added.begin(), added.end());
    c.material = name;
  }
  return compile(s);
}

}  // namespace

const char* damper_level_name(DamperLevel level) noexcept {
  switch (level) {
    case DamperLevel::kNone:
      return "none";
    case DamperLevel::kLockedBed:
      return "locked_bed";
    case DamperLevel::kPlasticSlug:
      return "slug";
    case DamperLevel::kFrictionPendulum:
      return "pendulum";
    case DamperLevel::kEffectiveMass:
      return "effective_mass";
    case DamperLevel::kDem2d:
      return "dem2d";
    case DamperLevel::kDem3d:
      return "dem3d";
  }
  return "unknown";
}

DamperLevel parse_damper_level(std::string_view name, std::string_view key) {
  for (auto l : {DamperLevel::kNone, DamperLevel::kLockedBed, DamperLevel::kPlasticSlug,
                 DamperLevel::kFrictionPendulum, DamperLevel::kEffectiveMass, DamperLevel::kDem2d,
                 DamperLevel::kDem3d}) {
    if (name == damper_level_name(l)) return l;
  }
  throw ConfigError(fmt::format(
      "{} = \"{}\": must be one of none, locked_bed, slug, pendulum, effective_mass, dem2d, dem3d",
      key, name));
}

struct DamperKernel::Impl {
  std::variant<NoneKernel, LockedBedKernel, SlugKernel, PendulumKernel, EffectiveMassKernel,
               DemKernel<2>, DemKernel<3>>
      kernel;
  std::shared_ptr<const DamperModel> source;  ///< the model the kernel was compiled from
};

namespace {

template <class K>
DamperLoad advance_level(const K& k, DamperState& ds, const GearBodyMotion& motion,
                         double dt_gear) noexcept {
  auto* st = std::get_if<typename K::State>(&ds.level);
  if (st == nullptr) {
    ds.status = Status::anomaly("state_mismatch", ds.time_s,
                                fmt::format("particle damper ({}): the state is not of this level",
                                            damper_level_name(K::kLevel)));
    return {};
  }
  // The caller's clock when it has one, else the damper's own (stand-alone drives in tests).
  const double t0 = std::isnan(motion.time_s) ? ds.time_s : motion.time_s;
  if (!ds.started) {
    k.start(*st, motion);
    ds.started = true;
  }
  const double max_h = k.max_substep();
  const auto n = static_cast<long>(std::max(1.0, std::ceil(dt_gear / max_h - 1e-9)));
  const double h = dt_gear / static_cast<double>(n);
  DamperLoad sum;
  for (long j = 1; j <= n; ++j) {
    // Inside the gear step the angular and centre accelerations are held.
    const double tau = static_cast<double>(j) * h;
    GearBodyMotion m = motion;
    m.time_s = t0 + tau;
    m.rate_rad_per_s = motion.rate_rad_per_s + motion.accel_rad_per_s2 * tau;
    m.angle_rad =
        motion.angle_rad + motion.rate_rad_per_s * tau + 0.5 * motion.accel_rad_per_s2 * tau * tau;
    const DamperLoad l = k.substep(*st, m, h);
    if (Status p = k.policy(*st); !p.ok()) {
      ds.status = std::move(p);
      ds.time_s = m.time_s;
      return {};
    }
    for (std::size_t c = 0; c < 3; ++c) {
      sum.force_n[c] += l.force_n[c];
      sum.force_gear_frame_n[c] += l.force_gear_frame_n[c];
    }
    sum.torque_n_m += l.torque_n_m;
  }
  const double inv = 1.0 / static_cast<double>(n);
  bool finite = std::isfinite(sum.torque_n_m);
  for (std::size_t c = 0; c < 3; ++c) {
    sum.force_n[c] *= inv;
    sum.force_gear_frame_n[c] *= inv;
    finite = finite && std::isfinite(sum.force_n[c]);
  }
  sum.torque_n_m *= inv;
  ds.time_s = t0 + dt_gear;
  if (!finite) {
    ds.status = Status::anomaly(
        "non_finite", ds.time_s,
        fmt::format("particle damper ({}) produced a non-finite load at t = {:.6g} s",
                    damper_level_name(K::kLevel), ds.time_s));
    return {};
  }
  return sum;
}

}  // namespace

DamperLevel DamperKernel::level() const noexcept {
  return std::visit([](const auto& k) { return std::decay_t<decltype(k)>::kLevel; }, impl_->kernel);
}

double DamperKernel::max_substep() const noexcept {
  return std::visit([](const auto& k) { return k.max_substep(); }, impl_->kernel);
}

const DamperModel& DamperKernel::model() const noexcept {
  if (const auto* d = std::get_if<DemKernel<2>>(&impl_->kernel)) return *d->model;
  if (const auto* d = std::get_if<DemKernel<3>>(&impl_->kernel)) return *d->model;
  return *impl_->source;
}

DamperState DamperKernel::initial_state() const {
  DamperState s;
  std::visit([&](const auto& k) { s.level = k.initial(); }, impl_->kernel);
  return s;
}

DamperLoad advance(const DamperKernel& kernel, DamperState& state, const GearBodyMotion& motion,
                   double dt_gear) noexcept {
  DAMPRIG_CHECK(dt_gear > 0.0, "advance() needs a positive gear step");
  if (!state.status.ok()) return {};
  return std::visit([&](const auto& k) { return advance_level(k, state, motion, dt_gear); },
                    kernel.impl().kernel);
}

DemEnergy damper_energy(const DamperKernel& kernel, const DamperState& state) noexcept {
  return std::visit(
      [&](const auto& k) -> DemEnergy {
        const auto* st = std::get_if<typename std::decay_t<decltype(k)>::State>(&state.level);
        return st != nullptr ? k.energy(*st) : DemEnergy{};
      },
      kernel.impl().kernel);
}

LockedBedMoments locked_bed_moments(const DamperModel& model, double scale) noexcept {
  const int dim = model.dimension();
  const auto& init = model.initial_positions();
  double m = 0, mx = 0, my = 0, j = 0;
  for (const auto& c : model.cavities()) {
    for (int b = 0; b < c.bead_count; ++b) {
      const auto i = static_cast<std::size_t>((c.first_bead + b) * dim);
      const double x = init[i] + c.centre_x, y = init[i + 1] + c.centre_y;
      const double mb = scale * c.bead_mass;
      m += mb;
      mx += mb * x;
      my += mb * y;
      j += mb * (x * x + y * y) + scale * c.bead_inertia;
    }
  }
  LockedBedMoments out;
  out.mass_kg = m;
  out.polar_inertia_kg_m2 = j;
  if (m > 0) {
    out.centroid_x_m = mx / m;
    out.centroid_y_m = my / m;
  }
  return out;
}

DamperLoad locked_bed_load(const std::vector<double>& positions, int dim,
                           const std::vector<double>& masses, const std::vector<double>& inertias,
                           const GearBodyMotion& motion) noexcept {
  const FrameSample f = sample(motion);
  Vec3 force{0.0, 0.0, 0.0};
  double torque = 0.0;
  const auto d = static_cast<std::size_t>(dim);
  for (std::size_t b = 0; b < masses.size(); ++b) {
    const double x = positions[b * d], y = positions[b * d + 1];
    const double m = masses[b];
    const double fx = m * (f.omega * f.omega * x + f.alpha * y + f.field[0]);
    const double fy = m * (f.omega * f.omega * y - f.alpha * x + f.field[1]);
    force[0] += fx;
    force[1] += fy;
    if (dim == 3) force[2] += m * f.field[2];
    torque += x * fy - y * fx - inertias[b] * f.alpha;
  }
  return make_load(force, torque, motion.angle_rad);
}

DamperKernel compile_level(std::shared_ptr<const DamperModel> model, DamperLevel level) {
  DAMPRIG_CHECK(model != nullptr, "compile_level needs a model");
  auto impl = std::make_shared<DamperKernel::Impl>();
  impl->source = std::move(model);
  const DamperModel& m = *impl->source;
  // A DEM level of the model's own dimension shares it; another dimension compiles its own.
  const auto dem_model = [&](int dim) {
    return m.dimension() == dim ? impl->source
                                : std::make_shared<const DamperModel>(recompile(m, dim));
  };
  switch (level) {
    case DamperLevel::kNone:
      impl->kernel.emplace<NoneKernel>();
      break;
    case DamperLevel::kLockedBed:
      impl->kernel.emplace<LockedBedKernel>(m);
      break;
    case DamperLevel::kPlasticSlug:
      impl->kernel.emplace<SlugKernel>(m);
      break;
    case DamperLevel::kFrictionPendulum:
      impl->kernel.emplace<PendulumKernel>(m);
      break;
    case DamperLevel::kEffectiveMass:
      impl->kernel.emplace<EffectiveMassKernel>(m);
      break;
    case DamperLevel::kDem2d:
      impl->kernel.emplace<DemKernel<2>>(DemKernel<2>{dem_model(2)});
      break;
    case DamperLevel::kDem3d:
      impl->kernel.emplace<DemKernel<3>>(DemKernel<3>{dem_model(3)});
      break;
  }
  return DamperKernel(std::move(impl));
}

DamperKernel compile_level(const DamperModel& model, DamperLevel level) {
  return compile_level(std::make_shared<const DamperModel>(model), level);
}

ParticleDamper make_particle_damper(const DamperModel& model, DamperLevel level) {
  return ParticleDamper(compile_level(model, level));
}

}  // namespace damprig::damper
