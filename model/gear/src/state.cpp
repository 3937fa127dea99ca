#include "damprig/gear/state.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include "damprig/common/numbers.hpp"

namespace damprig::gear {
namespace {

struct PhaseKin {
  double p, p_dot;    // mesh phase and rate
  double a1, a1_dot;  // angles the eccentricities follow
  double a2, a2_dot;
};

PhaseKin phase_kinematics(const Model& m, double t, const double* y) noexcept {
  PhaseKin k;
  const double ratio = m.rb1 / m.rb2;
  if (m.phase_source == PhaseSource::kNominal) {
    const double phi = m.profile.angle(t), w = m.profile.omega(t);
    k.a1 = phi;
    k.a1_dot = w;
    k.a2 = phi * ratio;
    k.a2_dot = w * ratio;
  } else {
    k.a1 = y[kTheta1];
    k.a1_dot = y[kNumDof + kTheta1];
    k.a2 = y[kTheta2];
    k.a2_dot = y[kNumDof + kTheta2];
  }
  k.p = m.z1 * k.a1 / kTwoPi;
  k.p_dot = m.z1 * k.a1_dot / kTwoPi;
  return k;
}

// Transmission error e and its rate along the line of action.
void transmission_error(const Model& m, const PhaseKin& k, double& e, double& e_dot) noexcept {
  e = 0;
  e_dot = 0;
  if (m.te_count > 0) {
    // sin/cos of h x by the angle-addition recurrence: one sincos for all harmonics.
    const double x = kTwoPi * k.p;
    const double s1 = std::sin(x), c1 = std::cos(x);
    double sh = s1, ch = c1;
    for (int h = 0; h < m.te_count; ++h) {
      const auto u = static_cast<std::size_t>(h);
      const double sa = sh * m.te_cos[u] + ch * m.te_sin[u];  // sin(h x + phi_h)
      const double ca = ch * m.te_cos[u] - sh * m.te_sin[u];  // cos(h x + phi_h)
      e += m.te_amp[u] * sa;
      e_dot += m.te_amp[u] * kTwoPi * (h + 1) * k.p_dot * ca;
      const double sn = sh * c1 + ch * s1;
      ch = ch * c1 - sh * s1;
      sh = sn;
    }
  }
  if (m.ecc1 != 0.0) {
    e += m.ecc1 * std::sin(k.a1 + m.ecc_phase);
    e_dot += m.ecc1 * k.a1_dot * std::cos(k.a1 + m.ecc_phase);
  }
  if (m.ecc2 != 0.0) {
    e += m.ecc2 * std::sin(k.a2 + m.ecc_phase);
    e_dot += m.ecc2 * k.a2_dot * std::cos(k.a2 + m.ecc_phase);
  }
}

int contact_of(const Model& m, double delta) noexcept {
  if (m.half_backlash == 0.0) return 1;  // no backlash: one linear spring for both flanks
  return delta > m.half_backlash ? 1 : (delta < -m.half_backlash ? -1 : 0);
}

double mesh_deflection(const Model& m, const double* y, double e) noexcept {
  return m.rb1 * y[kTheta1] - m.rb2 * y[kTheta2] + m.nx * (y[kX1] - y[kX2]) +
         m.ny * (y[kY1] - y[kY2]) - e;
}

// Displacement and velocity of shaft i's bearing seat.
struct Seat {
  double ux, uy, vx, vy;
  double rx, ry;  // gearbox: seat position relative to the centre of mass
};

Seat seat_motion(const Model& m, int i, const double* y, const double* v) noexcept {
  Seat s{};
  if (m.structure == Structure::kHousings) {
    const int h = i == 0 ? kXh1 : kXh2;
    s.ux = y[h];
    s.uy = y[h + 1];
    s.vx = v[h];
    s.vy = v[h + 1];
    return s;
  }
  const auto& b = m.support[static_cast<std::size_t>(i)];
  s.rx = b.seat_x - m.box_cx;
  s.ry = b.seat_y - m.box_cy;
  s.ux = y[kXb] - y[kPhib] * s.ry;
  s.uy = y[kYb] + y[kPhib] * s.rx;
  s.vx = v[kXb] - v[kPhib] * s.ry;
  s.vy = v[kYb] + v[kPhib] * s.rx;
  return s;
}

int inner_dof(const Model& m, int i) noexcept {
  if (m.support[static_cast<std::size_t>(i)].journal) return i == 0 ? kXj1 : kXj2;
  return i == 0 ? kX1 : kX2;
}

// Generalised forces of shaft i's support (bearing, shaft, seat) added to F; its viscous
// dissipation and the explicit work of the rolling balls added to the power integrands.
void support_forces(const Model& m, int i, const double* y, const double* v, double* F,
                    double& dissipated, double& excitation) noexcept {
  const auto& b = m.support[static_cast<std::size_t>(i)];
  const int jx = inner_dof(m, i);
  const Seat st = seat_motion(m, i, y, v);
  const double dx = y[jx] - st.ux, dy = y[jx + 1] - st.uy;
  const double dvx = v[jx] - st.vx, dvy = v[jx + 1] - st.vy;
  double fx, fy;
  if (b.ball) {
    const int th = i == 0 ? kTheta1 : kTheta2;
    double dv_dpsi = 0.0;
    ball_bearing_force(b, dx, dy, b.cage_ratio * y[th], fx, fy, nullptr, &dv_dpsi);
    excitation += dv_dpsi * b.cage_ratio * v[th];
  } else {
    fx = b.k_linear * dx;
    fy = b.k_linear * dy;
  }
  fx += b.damping * dvx;
  fy += b.damping * dvy;
  dissipated += b.damping * (dvx * dvx + dvy * dvy);
  F[jx] -= fx;
  F[jx + 1] -= fy;
  if (b.journal) {
    const int cx = i == 0 ? kX1 : kX2;
    const double sx = b.k_shaft * (y[cx] - y[jx]), sy = b.k_shaft * (y[cx + 1] - y[jx + 1]);
    F[cx] -= sx;
    F[cx + 1] -= sy;
    F[jx] += sx;
    F[jx + 1] += sy;
  }
  if (m.structure == Structure::kHousings) {
    const int h = i == 0 ? kXh1 : kXh2;
    F[h] += fx;
    F[h + 1] += fy;
  } else {
    F[kXb] += fx;
    F[kYb] += fy;
    F[kPhib] += st.rx * fy - st.ry * fx;
  }
}

// Elastic energy of shaft i's support.
double support_energy(const Model& m, int i, const double* y) noexcept {
  const auto& b = m.support[static_cast<std::size_t>(i)];
  const int jx = inner_dof(m, i);
  const Seat st = seat_motion(m, i, y, y + kNumDof);
  const double dx = y[jx] - st.ux, dy = y[jx + 1] - st.uy;
  double E = 0.0;
  if (b.ball) {
    double fx, fy, e = 0.0;
    ball_bearing_force(b, dx, dy, b.cage_ratio * y[i == 0 ? kTheta1 : kTheta2], fx, fy,
                       nullptr, nullptr, &e);
    E += e;
  } else {
    E += 0.5 * b.k_linear * (dx * dx + dy * dy);
  }
  if (b.journal) {
    const int cx = i == 0 ? kX1 : kX2;
    const double sx = y[cx] - y[jx], sy = y[cx + 1] - y[jx + 1];
    E += 0.5 * b.k_shaft * (sx * sx + sy * sy);
  }
  return E;
}

// Coulomb friction on the drive flanks of the pairs in contact at mesh phase fraction u
// (held inside [u_lo, u_hi], the frozen stiffness segment, while a jump is located). The
// generalized forces are the virtual power of f_j = mu W_j tanh(v_s / v0) on both flanks, so
// their work is exactly -sum f_j v_s, booked as dissipation.
void tooth_friction(const Model& m, double W, double u, double u_lo, double u_hi, const double* v,
                    double* F, double& dissipated) noexcept {
  const double uc = std::clamp(u, u_lo, u_hi);
  // Which pairs touch is decided inside the segment, not at its ends where they change.
  const double u_count = m.pairs_follow_segments ? 0.5 * (u_lo + u_hi) : uc;
  const auto& tab = m.pair_share_table;
  const double span = m.path_end - m.path_start;
  const auto stiffness_at = [&](double rho1) {
    const double x = std::clamp((rho1 - m.path_start) / span, 0.0, 1.0) *
                     static_cast<double>(tab.size() - 1);
    const auto i = std::min(static_cast<std::size_t>(x), tab.size() - 2);
    const double w = x - static_cast<double>(i);
    return tab[i] * (1.0 - w) + tab[i + 1] * w;
  };
  std::array<double, 3> rho{}, k{};
  int n = 0;
  double k_sum = 0.0;
  for (int j = 0; j < 3; ++j) {
    if (m.path_start + (u_count + j) * m.base_pitch > m.path_end) break;
    rho[static_cast<std::size_t>(j)] = m.path_start + (uc + j) * m.base_pitch;
    k[static_cast<std::size_t>(j)] = stiffness_at(rho[static_cast<std::size_t>(j)]);
    k_sum += k[static_cast<std::size_t>(j)];
    ++n;
  }
  const double v_rel = m.tx * (v[kX1] - v[kX2]) + m.ty * (v[kY1] - v[kY2]);
  for (int j = 0; j < n; ++j) {
    const double r1 = rho[static_cast<std::size_t>(j)], r2 = m.action_line - r1;
    const double vs = -v[kTheta1] * r1 + v[kTheta2] * r2 + v_rel;
    const double f =
        m.tooth_mu * W * k[static_cast<std::size_t>(j)] / k_sum * std::tanh(vs / m.tooth_slip_v0);
    F[kTheta1] += f * r1;
    F[kTheta2] -= f * r2;
    F[kX1] -= f * m.tx;
    F[kY1] -= f * m.ty;
    F[kX2] += f * m.tx;
    F[kY2] += f * m.ty;
    dissipated += f * vs;
  }
}

}  // namespace

int ball_bearing_force(const ShaftSupport& b, double dx, double dy, double psi, double& fx,
                       double& fy, double* tangent, double* dv_dpsi, double* energy) noexcept {
  fx = 0.0;
  fy = 0.0;
  if (tangent != nullptr) tangent[0] = tangent[1] = tangent[2] = 0.0;
  double dv = 0.0, e = 0.0;
  int loaded = 0;
  double c = std::cos(psi), s = std::sin(psi);
  for (int j = 0; j < b.balls; ++j) {
    const double d = dx * c + dy * s - b.clearance;
    if (d > 0.0) {
      const double root = std::sqrt(d);
      const double f = b.hertz_k * d * root;
      fx += f * c;
      fy += f * s;
      dv += f * (-dx * s + dy * c);
      e += 0.4 * f * d;
      if (tangent != nullptr) {
        const double kt = 1.5 * b.hertz_k * root;
        tangent[0] += kt * c * c;
        tangent[1] += kt * c * s;
        tangent[2] += kt * s * s;
      }
      ++loaded;
    }
    const double cn = c * b.ball_step_cos - s * b.ball_step_sin;
    s = s * b.ball_step_cos + c * b.ball_step_sin;
    c = cn;
  }
  if (dv_dpsi != nullptr) *dv_dpsi = dv;
  if (energy != nullptr) *energy = e;
  return loaded;
}

const char* to_string(Anomaly a) noexcept {
  switch (a) {
    case Anomaly::kNone:
      return "none";
    case Anomaly::kNonFinite:
      return "non-finite state (NaN or Inf)";
    case Anomaly::kEnergyResidual:
      return "energy-balance residual beyond the policy limit";
    case Anomaly::kDeflection:
      return "mesh deflection beyond the policy limit";
    case Anomaly::kStepUnderflow:
      return "adaptive step size underflow";
  }
  return "unknown";
}

Mode live_mode(const Model& m, double t, const double* y) noexcept {
  const PhaseKin k = phase_kinematics(m, t, y);
  double e, e_dot;
  transmission_error(m, k, e, e_dot);
  Mode mode;
  mode.contact = contact_of(m, mesh_deflection(m, y, e));
  const double c = std::floor(k.p);
  mode.cycle = static_cast<std::int64_t>(c);
  mode.segment = m.stiffness.segment_of(k.p - c);
  return mode;
}

void derivatives(const Model& m, const State& s, double t, const double* y, const Mode* frozen,
                 double* dy, MeshSample* mesh) noexcept {
  const double* v = y + kNumDof;
  double* a = dy + kNumDof;
  double* pw = dy + 2 * kNumDof;

  // Mesh: phase, stiffness, transmission error, deflection and force.
  const PhaseKin pk = phase_kinematics(m, t, y);
  double e, e_dot;
  transmission_error(m, pk, e, e_dot);
  const double delta = mesh_deflection(m, y, e);
  const double delta_dot = m.rb1 * v[kTheta1] - m.rb2 * v[kTheta2] + m.nx * (v[kX1] - v[kX2]) +
                           m.ny * (v[kY1] - v[kY2]) - e_dot;
  int contact;
  StiffnessSample ks;
  if (frozen != nullptr) {
    contact = m.half_backlash == 0.0 ? 1 : frozen->contact;
    ks = m.stiffness.eval(frozen->segment, pk.p - static_cast<double>(frozen->cycle));
  } else {
    contact = contact_of(m, delta);
    const double c = std::floor(pk.p);
    const double u = pk.p - c;
    ks = m.stiffness.eval(m.stiffness.segment_of(u), u);
  }
  const double f =
      contact == 1 ? delta - m.half_backlash : (contact == -1 ? delta + m.half_backlash : 0.0);
  const double W = contact != 0 ? ks.k * f + m.mesh_damping * delta_dot : 0.0;
  double dissipated = contact != 0 ? m.mesh_damping * delta_dot * delta_dot : 0.0;
  double excitation = contact != 0 ? 0.5 * ks.dk_dp * pk.p_dot * f * f - W * e_dot : 0.0;

  // Drive and load.
  double T_drive, P_in;
  if (m.drive == DriveKind::kSpeed) {
    const double phi = m.profile.angle(t), w = m.profile.omega(t);
    const double tw_dot = w - v[kTheta1];
    T_drive = m.k_coupling * (phi - y[kTheta1]) + m.c_coupling * tw_dot;
    P_in = T_drive * w;
    dissipated += m.c_coupling * tw_dot * tw_dot;
  } else {
    T_drive = m.load_torque_at(t) * m.rb1 / m.rb2;
    P_in = T_drive * v[kTheta1];
  }
  const double T_load = m.load_torque_at(t);

  // External loads on the gear bodies (the beads in their holes).
  std::array<double, kNumDof> F{};
  double P_ext = 0.0;
  for (const bool gear : {false, true}) {
    const ExternalLoad* load = gear ? s.loads.gear : s.loads.pinion;
    if (load == nullptr) continue;
    const int th = gear ? kTheta2 : kTheta1, ix = gear ? kX2 : kX1, iy = gear ? kY2 : kY1;
    const BodyKinematics kin{y[th], v[th], y[ix], y[iy], v[ix], v[iy], 0.0, 0.0, 0.0};
    const BodyWrench w = load->wrench(t, kin);
    P_ext += w.fx * v[ix] + w.fy * v[iy] + w.torque * v[th];
    F[static_cast<std::size_t>(th)] += w.torque;
    F[static_cast<std::size_t>(ix)] += w.fx;
    F[static_cast<std::size_t>(iy)] += w.fy;
  }
  F[kTheta1] += T_drive - m.rb1 * W;
  F[kTheta2] += m.rb2 * W - T_load;
  F[kX1] += -W * m.nx;
  F[kY1] += -W * m.ny;
  F[kX2] += W * m.nx;
  F[kY2] += W * m.ny;
  if (m.tooth_mu > 0.0 && contact == 1 && W > 0.0) {
    double u_lo = 0.0, u_hi = 1.0, u;
    if (frozen != nullptr) {
      u = pk.p - static_cast<double>(frozen->cycle);
      u_lo = m.stiffness.breakpoints()[static_cast<std::size_t>(frozen->segment)];
      u_hi = m.stiffness.segment_end(frozen->segment);
    } else {
      u = pk.p - std::floor(pk.p);
      const int seg = m.stiffness.segment_of(u);
      u_lo = m.stiffness.breakpoints()[static_cast<std::size_t>(seg)];
      u_hi = m.stiffness.segment_end(seg);
    }
    tooth_friction(m, W, u, u_lo, u_hi, v, F.data(), dissipated);
  }
  if (m.active[kX1]) {
    support_forces(m, 0, y, v, F.data(), dissipated, excitation);
    support_forces(m, 1, y, v, F.data(), dissipated, excitation);
    if (m.structure == Structure::kHousings) {
      for (int h : {kXh1, kYh1, kXh2, kYh2}) {
        F[static_cast<std::size_t>(h)] -= m.k_mount * y[h] + m.c_mount * v[h];
        dissipated += m.c_mount * v[h] * v[h];
      }
    } else {
      F[kXb] -= m.k_iso_x * y[kXb] + m.c_iso_x * v[kXb];
      F[kYb] -= m.k_iso_y * y[kYb] + m.c_iso_y * v[kYb];
      F[kPhib] -= m.k_iso_phi * y[kPhib] + m.c_iso_phi * v[kPhib];
      dissipated += m.c_iso_x * v[kXb] * v[kXb] + m.c_iso_y * v[kYb] * v[kYb] +
                    m.c_iso_phi * v[kPhib] * v[kPhib];
    }
    if (m.gravity != 0.0) {
      for (int d : kVerticalDofs) {
        const auto u = static_cast<std::size_t>(d);
        F[u] -= m.mass[u] * m.gravity;
      }
    }
  }
  for (int i = 0; i < kNumDof; ++i) {
    const auto u = static_cast<std::size_t>(i);
    a[i] = F[u] * m.inv_mass[u];
  }
  for (int i = 0; i < kNumDof; ++i) dy[i] = m.active[static_cast<std::size_t>(i)] ? v[i] : 0.0;

  pw[kWorkIn] = P_in;
  pw[kWorkOut] = T_load * v[kTheta2];
  pw[kWorkExcitation] = excitation;
  pw[kDissipated] = dissipated;
  pw[kWorkExternal] = P_ext;
  if (mesh != nullptr) {
    mesh->phase = pk.p;
    mesh->deflection = delta;
    mesh->force = W;
    mesh->stiffness = ks.k;
  }
}

double stored_energy(const Model& m, const State& s) {
  const double* y = s.y.data();
  const double* v = y + kNumDof;
  double E = 0;
  for (int i = 0; i < kNumDof; ++i) {
    if (m.active[static_cast<std::size_t>(i)])
      E += 0.5 * m.mass[static_cast<std::size_t>(i)] * v[i] * v[i];
  }
  if (m.drive == DriveKind::kSpeed) {
    const double tw = m.profile.angle(s.t) - y[kTheta1];
    E += 0.5 * m.k_coupling * tw * tw;
  }
  if (m.active[kX1]) {
    E += support_energy(m, 0, y) + support_energy(m, 1, y);
    if (m.structure == Structure::kHousings) {
      for (int h : {kXh1, kYh1, kXh2, kYh2}) E += 0.5 * m.k_mount * y[h] * y[h];
    } else {
      E += 0.5 * (m.k_iso_x * y[kXb] * y[kXb] + m.k_iso_y * y[kYb] * y[kYb] +
                  m.k_iso_phi * y[kPhib] * y[kPhib]);
    }
    if (m.gravity != 0.0) {
      for (int d : kVerticalDofs) {
        const auto u = static_cast<std::size_t>(d);
        if (m.active[u]) E += m.mass[u] * m.gravity * y[d];
      }
    }
  }
  // Mesh spring energy in the state's current mode (the mode's stiffness segment).
  MeshSample ms;
  std::array<double, kStateSize> scratch{};
  derivatives(m, s, s.t, y, &s.mode, scratch.data(), &ms);
  const double b = m.half_backlash;
  const int c = b == 0.0 ? 1 : s.mode.contact;
  const double f = c == 1 ? ms.deflection - b : (c == -1 ? ms.deflection + b : 0.0);
  E += 0.5 * ms.stiffness * f * f;
  if (s.loads.pinion != nullptr) E += s.loads.pinion->stored_energy();
  if (s.loads.gear != nullptr) E += s.loads.gear->stored_energy();
  return E;
}

State make_state(const Model& m) {
  State s;
  for (int i = 0; i < kNumDof; ++i) {
    s.y[static_cast<std::size_t>(i)] = m.q0[static_cast<std::size_t>(i)];
    s.y[static_cast<std::size_t>(kNumDof + i)] = m.v0[static_cast<std::size_t>(i)];
  }
  s.t = 0;
  s.mode = live_mode(m, 0.0, s.y.data());
  s.dt_adaptive = 0.25 / m.grid_rate_hz;
  s.rng = Rng(m.noise_seed);
  derivatives(m, s, 0.0, s.y.data(), nullptr, s.dy.data(), &s.mesh);
  s.rhs_evaluations = 1;
  s.stored_energy0 = stored_energy(m, s);
  return s;
}

}  // namespace damprig::gear
