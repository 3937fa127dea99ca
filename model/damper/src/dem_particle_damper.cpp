#include "damprig/damper/dem_particle_damper.hpp"

#include <algorithm>
#include <array>
#include <cmath>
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

// ---- P-none ---------------------------------------------------------------------------------
class NoDamper final : public ParticleDamper {
 public:
  DamperLevel level() const noexcept override { return DamperLevel::kNone; }
  DemEnergy energy() const override { return {}; }
  double max_substep() const noexcept override { return 1e300; }

 protected:
  void start(const GearBodyMotion&) override {}
  DamperLoad substep(const GearBodyMotion&, double) override { return {}; }
};

// ---- P0: locked bed -------------------------------------------------------------------------
class LockedBed final : public ParticleDamper {
 public:
  explicit LockedBed(const DamperModel& model, double scale = 1.0)
      : layout_(collapsed(locked_bed_moments(model, scale), model.dimension())), dt_(model.dt()) {}
  DamperLevel level() const noexcept override { return DamperLevel::kLockedBed; }
  DemEnergy energy() const override { return energy_; }
  double max_substep() const noexcept override { return dt_; }

 protected:
  void start(const GearBodyMotion& m) override {
    last_ = locked_bed_load(layout_.positions, layout_.dim, layout_.masses, layout_.inertias, m);
    last_rate_ = m.rate_rad_per_s;
    last_field_power_ = audit(m);
    energy_.initial = energy_.kinetic;
  }
  DamperLoad substep(const GearBodyMotion& end, double h) override {
    const DamperLoad now =
        locked_bed_load(layout_.positions, layout_.dim, layout_.masses, layout_.inertias, end);
    // The gear does work on the bed through the torque; nothing is dissipated.
    energy_.work_walls +=
        -0.5 * h * (now.torque_n_m * end.rate_rad_per_s + last_.torque_n_m * last_rate_);
    const double p = audit(end);
    energy_.work_field += 0.5 * h * (p + last_field_power_);
    last_field_power_ = p;
    const DamperLoad avg = average(last_, now);
    last_ = now;
    last_rate_ = end.rate_rad_per_s;
    return avg;
  }

 private:
  // Kinetic energy of the bed turning with the gear (about the axis, spins included) into
  // energy_; returns the power of the field (g - a_O) on it. The torque's work then closes
  // the audit.
  double audit(const GearBodyMotion& m) {
    const FrameSample f = sample(m);
    double t = 0.0, p = 0.0;
    const auto d = static_cast<std::size_t>(layout_.dim);
    for (std::size_t b = 0; b < layout_.masses.size(); ++b) {
      const double x = layout_.positions[b * d], y = layout_.positions[b * d + 1];
      t += 0.5 * (layout_.masses[b] * (x * x + y * y) + layout_.inertias[b]) * f.omega * f.omega;
      p += layout_.masses[b] * f.omega * (-y * f.field[0] + x * f.field[1]);
    }
    energy_.kinetic = t;
    return p;
  }

  Layout layout_;
  double dt_;
  DamperLoad last_;
  double last_rate_ = 0.0;
  double last_field_power_ = 0.0;
  DemEnergy energy_;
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
class PlasticSlug final : public ParticleDamper {
 public:
  explicit PlasticSlug(const DamperModel& model) : dt_(std::min(model.dt() * 10.0, 1e-5)) {
    for (const auto& c : model.cavities()) {
      Hole h;
      h.cx = c.centre_x;
      h.cy = c.centre_y;
      h.mass = c.bead_mass * c.bead_count;
      h.clearance = c.slug_clearance;
      h.restitution = c.slug_restitution;
      h.friction = model.pairs()[static_cast<std::size_t>(c.pair_bead_wall)].friction;
      // Start resting on the outermost point of the clearance circle.
      const double r = std::hypot(c.centre_x, c.centre_y);
      h.px = r > 0.0 ? h.clearance * c.centre_x / r : h.clearance;
      h.py = r > 0.0 ? h.clearance * c.centre_y / r : 0.0;
      h.riding = h.clearance > 0.0;
      holes_.push_back(h);
    }
  }
  DamperLevel level() const noexcept override { return DamperLevel::kPlasticSlug; }
  DemEnergy energy() const override { return energy_; }
  double max_substep() const noexcept override { return dt_; }

 protected:
  void start(const GearBodyMotion& m) override {
    const FrameSample f = sample(m);
    omega_prev_ = f.omega;
    kinetic(f, true);
  }
  DamperLoad substep(const GearBodyMotion& end, double h) override {
    const FrameSample f = sample(end);
    Vec3 force{0.0, 0.0, 0.0};
    double torque = 0.0;
    for (auto& s : holes_) {
      if (s.riding && ride(s, f, h, force, torque)) continue;
      fly(s, f, h, force, torque);
    }
    omega_prev_ = f.omega;
    field_work_and_kinetic(f, h);
    return make_load(force, torque, end.angle_rad);
  }

 private:
  struct Hole {
    double cx = 0, cy = 0, mass = 0, clearance = 0, restitution = 0, friction = 0;
    double px = 0, py = 0, vx = 0, vy = 0;
    bool riding = false;
  };

  // Frame acceleration (centrifugal, Euler, field) at the slug's position, gear frame.
  static std::array<double, 2> frame_accel(const Hole& s, const FrameSample& f) {
    const double rx = s.cx + s.px, ry = s.cy + s.py;
    return {f.omega * f.omega * rx + f.alpha * ry + f.field[0],
            f.omega * f.omega * ry - f.alpha * rx + f.field[1]};
  }

  // One step on the clearance circle; false (and riding off) when the wall lets go.
  bool ride(Hole& s, const FrameSample& f, double h, Vec3& force, double& torque) {
    const double rho = s.clearance;
    const double ux = s.px / rho, uy = s.py / rho, tx = -uy, ty = ux;
    const auto a = frame_accel(s, f);
    const double v_t = s.vx * tx + s.vy * ty;
    const double n = s.mass * (a[0] * ux + a[1] * uy + v_t * v_t / rho + 2.0 * f.omega * v_t);
    if (n <= 0.0) {
      s.riding = false;
      return false;
    }
    const double a_t = a[0] * tx + a[1] * ty;
    const double v_free = v_t + h * a_t;
    const double dv_cap = h * s.friction * n / s.mass;
    double fric = 0.0, v_new = 0.0;
    if (std::abs(v_free) <= dv_cap) {
      fric = -s.mass * (v_t / h + a_t);  // sticks: friction removes the whole tangential motion
    } else {
      fric = -std::copysign(s.friction * n, v_free);
      v_new = v_free + fric * h / s.mass;
    }
    energy_.dissipated_tangential -= fric * 0.5 * (v_t + v_new) * h;
    // Wall on slug: -N u + F t; its power through the wall point's velocity Omega z x r.
    const double rx = s.cx + s.px, ry = s.cy + s.py;
    const double fx = -n * ux + fric * tx, fy = -n * uy + fric * ty;
    energy_.work_walls += h * f.omega * (rx * fy - ry * fx);
    force[0] -= fx;
    force[1] -= fy;
    torque -= rx * fy - ry * fx;
    // Rotate along the circle by the step's angle (a slug at rest stays bit-exactly put, so
    // rounding seeds no motion along a frictionless wall).
    const double dpsi = h * 0.5 * (v_t + v_new) / rho;
    const double c = std::cos(dpsi), sn = std::sin(dpsi);
    const double nux = c * ux + sn * tx, nuy = c * uy + sn * ty;
    s.px = rho * nux;
    s.py = rho * nuy;
    s.vx = -v_new * nuy;
    s.vy = v_new * nux;
    return true;
  }

  void fly(Hole& s, const FrameSample& f, double h, Vec3& force, double& torque) {
    const double om = 0.5 * (omega_prev_ + f.omega);
    const double cr = std::cos(-2.0 * om * h), sr = std::sin(-2.0 * om * h);
    // Kick (frame terms at the end of the step), Coriolis rotation, drift.
    const auto a = frame_accel(s, f);
    s.vx += h * a[0];
    s.vy += h * a[1];
    const double vx = cr * s.vx - sr * s.vy, vy = sr * s.vx + cr * s.vy;
    s.vx = vx;
    s.vy = vy;
    s.px += h * s.vx;
    s.py += h * s.vy;
    const double rho = std::hypot(s.px, s.py);
    if (rho <= s.clearance || rho <= 0.0) return;
    // Contact with the clearance circle: project, normal then friction impulse.
    const double nx = s.px / rho, ny = s.py / rho;
    s.px = s.clearance * nx;
    s.py = s.clearance * ny;
    const double vn = s.vx * nx + s.vy * ny;
    if (vn <= 0.0) return;
    const double ke0 = 0.5 * s.mass * (s.vx * s.vx + s.vy * s.vy);
    const double dvn = (1.0 + s.restitution) * vn;
    s.vx -= dvn * nx;
    s.vy -= dvn * ny;
    const double ke1 = 0.5 * s.mass * (s.vx * s.vx + s.vy * s.vy);
    const double tx = -ny, ty = nx;
    const double vt = s.vx * tx + s.vy * ty;
    const double dvt = std::copysign(std::min(std::abs(vt), s.friction * dvn), vt);
    s.vx -= dvt * tx;
    s.vy -= dvt * ty;
    const double ke2 = 0.5 * s.mass * (s.vx * s.vx + s.vy * s.vy);
    energy_.dissipated_normal += ke0 - ke1;
    energy_.dissipated_tangential += ke1 - ke2;
    // Impulse on the slug; its reaction, spread over the step, loads the gear.
    const double jx = -s.mass * (dvn * nx + dvt * tx), jy = -s.mass * (dvn * ny + dvt * ty);
    const double cx = s.cx + s.px, cy = s.cy + s.py;
    energy_.work_walls += f.omega * (cx * jy - cy * jx);  // J . (Omega z x r_c)
    force[0] -= jx / h;
    force[1] -= jy / h;
    torque -= (cx * jy - cy * jx) / h;
    // A rebound slower than what the frame forces add in one step cannot leave the wall: it
    // is absorbed into the ride, and its kinetic energy booked as collision loss.
    const auto a_end = frame_accel(s, f);
    const double a_n = a_end[0] * nx + a_end[1] * ny;
    if (s.restitution * vn <= h * std::max(a_n, 0.0)) {
      const double vr = s.vx * nx + s.vy * ny;  // -e vn
      s.vx -= vr * nx;
      s.vy -= vr * ny;
      energy_.dissipated_normal += 0.5 * s.mass * vr * vr;
      s.riding = true;
    }
  }

  double kinetic(const FrameSample& f, bool initial) {
    double t = 0.0, p = 0.0;
    for (const auto& s : holes_) {
      const double rx = s.cx + s.px, ry = s.cy + s.py;
      const double vx = s.vx - f.omega * ry, vy = s.vy + f.omega * rx;
      t += 0.5 * s.mass * (vx * vx + vy * vy);
      p += s.mass * (f.field[0] * vx + f.field[1] * vy);
    }
    energy_.kinetic = t;
    if (initial) energy_.initial = t;
    power_prev_ = initial ? p : power_prev_;
    return p;
  }
  void field_work_and_kinetic(const FrameSample& f, double h) {
    const double p = kinetic(f, false);
    energy_.work_field += 0.5 * h * (p + power_prev_);
    power_prev_ = p;
  }

  std::vector<Hole> holes_;
  double dt_;
  double omega_prev_ = 0.0;
  double power_prev_ = 0.0;
  DemEnergy energy_;
};

// ---- P1b: friction pendulum -----------------------------------------------------------------
// Each hole's bed as a point mass M on a circular track of radius rho about the hole centre
// (rho = distance of the initial bed centroid from the hole centre), angle psi in the gear
// frame. Normal force N = M (a . u + rho psi'^2 + 2 Omega rho psi'), tangential
// M rho psi'' = M a . t + F. Sliding: F = -mu N sign(psi'), stick when |M a . t| <= mu N.
// Rolling (a sphere rolling on the track): (7/5) rho psi'' = a . t + (2/5) R_b alpha, no loss.
class FrictionPendulum final : public ParticleDamper {
 public:
  explicit FrictionPendulum(const DamperModel& model)
      : rolling_(model.spec().reduced.pendulum_rolling), dt_(std::min(model.dt() * 10.0, 1e-5)) {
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
      h.psi = std::atan2(sy, sx);
      holes_.push_back(h);
    }
  }
  DamperLevel level() const noexcept override { return DamperLevel::kFrictionPendulum; }
  DemEnergy energy() const override { return energy_; }
  double max_substep() const noexcept override { return dt_; }
  /// Steps in which the track's normal force went negative (the bed would lift off).
  std::int64_t lift_steps() const noexcept { return lift_steps_; }

 protected:
  void start(const GearBodyMotion& m) override {
    power_prev_ = walls_power(sample(m), nullptr);
    energy_.initial = energy_.kinetic;
  }
  DamperLoad substep(const GearBodyMotion& end, double h) override {
    const FrameSample f = sample(end);
    for (auto& s : holes_) {
      const double ux = std::cos(s.psi), uy = std::sin(s.psi);
      const double tx = -uy, ty = ux;
      const double rx = s.cx + s.rho * ux, ry = s.cy + s.rho * uy;
      const double ax = f.omega * f.omega * rx + f.alpha * ry + f.field[0];
      const double ay = f.omega * f.omega * ry - f.alpha * rx + f.field[1];
      const double a_t = ax * tx + ay * ty;
      const double a_u = ax * ux + ay * uy;
      double n = s.mass * (a_u + s.rho * s.rate * s.rate + 2.0 * f.omega * s.rho * s.rate);
      if (n < 0.0) {
        ++lift_steps_;
        n = 0.0;
      }
      double fric = 0.0;
      if (rolling_) {
        const double acc = (a_t + 0.4 * s.bead_radius * f.alpha) / (1.4 * s.rho);
        s.rate += h * acc;
        // Friction that enforces rolling: F = M (rho psi'' - a_t).
        fric = s.mass * (s.rho * acc - a_t);
      } else {
        // Implicit Coulomb: friction opposes the velocity the step would reach without it and
        // stops the bed when it can remove all of it.
        const double cap = s.friction * n;
        const double v_free = s.rate + h * a_t / s.rho;
        const double dv_fric = h * cap / (s.mass * s.rho);
        const double old_rate = s.rate;
        if (std::abs(v_free) <= dv_fric) {
          s.rate = 0.0;
          fric = -s.mass * (s.rho * old_rate / h + a_t);
        } else {
          fric = -std::copysign(cap, v_free);
          s.rate = v_free + fric * h / (s.mass * s.rho);
        }
        // Friction power at the mean velocity of the step.
        energy_.dissipated_tangential -= fric * s.rho * 0.5 * (old_rate + s.rate) * h;
      }
      s.psi += h * s.rate;
      s.normal = n;
      s.fric = fric;
    }
    Vec3 force{0.0, 0.0, 0.0};
    double torque = 0.0;
    for (const auto& s : holes_) {
      const double ux = std::cos(s.psi), uy = std::sin(s.psi);
      const double tx = -uy, ty = ux;
      const double rx = s.cx + s.rho * ux, ry = s.cy + s.rho * uy;
      // Gear on bed: -N u + F t; the gear feels the opposite.
      const double fx = s.normal * ux - s.fric * tx, fy = s.normal * uy - s.fric * ty;
      force[0] += fx;
      force[1] += fy;
      torque += rx * fy - ry * fx;
    }
    const double p = walls_power(f, &torque);
    energy_.work_walls += 0.5 * h * (p + power_prev_);
    power_prev_ = p;
    return make_load(force, torque, end.angle_rad);
  }

 private:
  struct Hole {
    double cx = 0, cy = 0, mass = 0, rho = 0, bead_radius = 0, friction = 0;
    double psi = 0, rate = 0, normal = 0, fric = 0;
  };
  // Updates the kinetic energy; returns the power of the gear on the beds (-Omega T).
  double walls_power(const FrameSample& f, const double* torque) {
    double t = 0.0;
    for (const auto& s : holes_) {
      const double ux = std::cos(s.psi), uy = std::sin(s.psi);
      const double rx = s.cx + s.rho * ux, ry = s.cy + s.rho * uy;
      const double vx = -s.rho * s.rate * uy - f.omega * ry;
      const double vy = s.rho * s.rate * ux + f.omega * rx;
      t += 0.5 * s.mass * (vx * vx + vy * vy);
      if (rolling_) {
        const double w = f.omega - s.rho * s.rate / s.bead_radius;
        t += 0.5 * 0.4 * s.mass * s.bead_radius * s.bead_radius * w * w;
      }
    }
    energy_.kinetic = t;
    return torque ? -f.omega * *torque : 0.0;
  }

  bool rolling_;
  double dt_;
  std::vector<Hole> holes_;
  double power_prev_ = 0.0;
  std::int64_t lift_steps_ = 0;
  DemEnergy energy_;
};

// ---- P1c: effective mass and torsional loss factor -------------------------------------------
// A fraction of the bed moves with the gear (locked-bed load scaled by effective_mass_ratio);
// the rest is represented by a torsional viscous damper on the angular vibration,
// T = -c (Omega - mean Omega), c = eta 2 pi f_ref J_bed, J_bed = sum m r^2 (the loss factor
// eta at f_ref of an equivalent Kelvin element); mean Omega is an exponential average.
class EffectiveMass final : public ParticleDamper {
 public:
  explicit EffectiveMass(const DamperModel& model)
      : locked_(collapsed(locked_bed_moments(model, model.spec().reduced.effective_mass_ratio),
                          model.dimension())),
        dt_(std::min(model.dt() * 10.0, 1e-5)) {
    const auto& r = model.spec().reduced;
    const auto full = layout_of(model);
    double j = 0.0;
    for (std::size_t b = 0; b < full.masses.size(); ++b) {
      const double x = full.positions[b * static_cast<std::size_t>(full.dim)];
      const double y = full.positions[b * static_cast<std::size_t>(full.dim) + 1];
      j += full.masses[b] * (x * x + y * y);
    }
    c_ = r.loss_factor * 2.0 * 3.141592653589793 * r.reference_hz * j;
    tau_ = r.mean_rate_time_constant_s;
  }
  DamperLevel level() const noexcept override { return DamperLevel::kEffectiveMass; }
  DemEnergy energy() const override { return energy_; }
  double max_substep() const noexcept override { return dt_; }

 protected:
  void start(const GearBodyMotion& m) override {
    mean_rate_ = m.rate_rad_per_s;
    last_ = load(m);
  }
  DamperLoad substep(const GearBodyMotion& end, double h) override {
    mean_rate_ += (end.rate_rad_per_s - mean_rate_) * (h / (tau_ + h));
    const DamperLoad now = load(end);
    const double w = end.rate_rad_per_s - mean_rate_;
    energy_.dissipated_tangential += c_ * w * w * h;
    const DamperLoad avg = average(last_, now);
    last_ = now;
    return avg;
  }

 private:
  DamperLoad load(const GearBodyMotion& m) const {
    DamperLoad l =
        locked_bed_load(locked_.positions, locked_.dim, locked_.masses, locked_.inertias, m);
    l.torque_n_m -= c_ * (m.rate_rad_per_s - mean_rate_);
    return l;
  }
  Layout locked_;
  double dt_;
  double c_ = 0.0, tau_ = 0.02, mean_rate_ = 0.0;
  DamperLoad last_;
  DemEnergy energy_;
};

// The same damper in another dimension: bead counts become fill ratios (volume in 3D, area in
// 2D), so a 3D bed of fill phi is represented by a 2D bed of area fraction phi. A 2D bed of
// fill phi holds far fewer beads (9 discs for 81 spheres of 5 mm in a 25 x 30 mm hole), so the
// 2D beads get the 3D bed's mass per hole through their density: with sphere masses the 2D
// bed was 9x too light, and a coupled run saw a nearly empty hole (housing RMS 2.6 % off the
// 3D reference, as far off as no beads at all).
DamperModel recompile(const DamperModel& model, int dim) {
  if (model.dimension() == dim) return model;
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

DamperLoad ParticleDamper::advance(const GearBodyMotion& motion, double dt_gear) noexcept {
  DAMPRIG_CHECK(dt_gear > 0.0, "advance() needs a positive gear step");
  if (!status_.ok()) return {};
  // The caller's clock when it has one, else the damper's own (stand-alone drives in tests).
  const double t0 = std::isnan(motion.time_s) ? time_s_ : motion.time_s;
  if (!started_) {
    start(motion);
    started_ = true;
  }
  const double max_h = max_substep();
  const auto n = static_cast<long>(std::max(1.0, std::ceil(dt_gear / max_h - 1e-9)));
  const double h = dt_gear / static_cast<double>(n);
  DamperLoad sum;
  for (long k = 1; k <= n; ++k) {
    // Inside the gear step the angular and centre accelerations are held.
    const double tau = static_cast<double>(k) * h;
    GearBodyMotion m = motion;
    m.time_s = t0 + tau;
    m.rate_rad_per_s = motion.rate_rad_per_s + motion.accel_rad_per_s2 * tau;
    m.angle_rad =
        motion.angle_rad + motion.rate_rad_per_s * tau + 0.5 * motion.accel_rad_per_s2 * tau * tau;
    const DamperLoad l = substep(m, h);
    if (Status st = policy_status(); !st.ok()) {
      status_ = std::move(st);
      time_s_ = m.time_s;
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
  time_s_ = t0 + dt_gear;
  if (!finite) {
    status_ = Status::anomaly(
        "non_finite", time_s_,
        fmt::format("particle damper ({}) produced a non-finite load at t = {:.6g} s",
                    damper_level_name(level()), time_s_));
    return {};
  }
  return sum;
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

template <int D>
DemDamper<D>::DemDamper(DamperModel model) : model_(std::move(model)), state_(model_) {}

template <int D>
void DemDamper<D>::start(const GearBodyMotion& motion) {
  dem_initialize(model_, state_, motion);
}

template <int D>
DamperLoad DemDamper<D>::substep(const GearBodyMotion& end, double h) {
  const DamperLoad before = dem_instant_load(state_);
  dem_step(model_, state_, end, h);
  // Velocity Verlet's impulse over the step is the trapezoid of the end forces.
  return average(before, dem_instant_load(state_));
}

template <int D>
Status DemDamper<D>::policy_status() const noexcept {
  return dem_policy_status(model_, state_);
}

template class DemDamper<2>;
template class DemDamper<3>;

std::unique_ptr<ParticleDamper> make_particle_damper(const DamperModel& model, DamperLevel level) {
  switch (level) {
    case DamperLevel::kNone:
      return std::make_unique<NoDamper>();
    case DamperLevel::kLockedBed:
      return std::make_unique<LockedBed>(model);
    case DamperLevel::kPlasticSlug:
      return std::make_unique<PlasticSlug>(model);
    case DamperLevel::kFrictionPendulum:
      return std::make_unique<FrictionPendulum>(model);
    case DamperLevel::kEffectiveMass:
      return std::make_unique<EffectiveMass>(model);
    case DamperLevel::kDem2d:
      return std::make_unique<DemDamper<2>>(recompile(model, 2));
    case DamperLevel::kDem3d:
      return std::make_unique<DemDamper<3>>(recompile(model, 3));
  }
  return nullptr;
}

}  // namespace damprig::damper
