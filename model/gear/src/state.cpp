#include "damprig/gear/state.hpp"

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

}  // namespace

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
  const double excitation = contact != 0 ? 0.5 * ks.dk_dp * pk.p_dot * f * f - W * e_dot : 0.0;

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

  // External load on one gear body.
  BodyWrench ext;
  double P_ext = 0.0;
  if (s.load != nullptr) {
    const bool gear = s.load_body == Body::kGear;
    const int th = gear ? kTheta2 : kTheta1, ix = gear ? kX2 : kX1, iy = gear ? kY2 : kY1;
    const BodyKinematics kin{y[th], v[th], y[ix], y[iy], v[ix], v[iy], 0.0, 0.0, 0.0};
    ext = s.load->wrench(t, kin);
    P_ext = ext.fx * v[ix] + ext.fy * v[iy] + ext.torque * v[th];
  }
  const bool ext_gear = s.load_body == Body::kGear;

  a[kTheta1] = (T_drive - m.rb1 * W + (ext_gear ? 0.0 : ext.torque)) * m.inv_mass[kTheta1];
  a[kTheta2] = (m.rb2 * W - T_load + (ext_gear ? ext.torque : 0.0)) * m.inv_mass[kTheta2];

  // Bearings between each gear centre and its housing, mounts from housing to ground.
  const double fb1x = m.k_bearing1 * (y[kX1] - y[kXh1]) + m.c_bearing1 * (v[kX1] - v[kXh1]);
  const double fb1y = m.k_bearing1 * (y[kY1] - y[kYh1]) + m.c_bearing1 * (v[kY1] - v[kYh1]);
  const double fb2x = m.k_bearing2 * (y[kX2] - y[kXh2]) + m.c_bearing2 * (v[kX2] - v[kXh2]);
  const double fb2y = m.k_bearing2 * (y[kY2] - y[kYh2]) + m.c_bearing2 * (v[kY2] - v[kYh2]);
  const double fm1x = m.k_mount * y[kXh1] + m.c_mount * v[kXh1];
  const double fm1y = m.k_mount * y[kYh1] + m.c_mount * v[kYh1];
  const double fm2x = m.k_mount * y[kXh2] + m.c_mount * v[kXh2];
  const double fm2y = m.k_mount * y[kYh2] + m.c_mount * v[kYh2];
  a[kX1] = (-W * m.nx - fb1x + (ext_gear ? 0.0 : ext.fx)) * m.inv_mass[kX1];
  a[kY1] = (-W * m.ny - fb1y + (ext_gear ? 0.0 : ext.fy)) * m.inv_mass[kY1];
  a[kX2] = (W * m.nx - fb2x + (ext_gear ? ext.fx : 0.0)) * m.inv_mass[kX2];
  a[kY2] = (W * m.ny - fb2y + (ext_gear ? ext.fy : 0.0)) * m.inv_mass[kY2];
  a[kXh1] = (fb1x - fm1x) * m.inv_mass[kXh1];
  a[kYh1] = (fb1y - fm1y) * m.inv_mass[kYh1];
  a[kXh2] = (fb2x - fm2x) * m.inv_mass[kXh2];
  a[kYh2] = (fb2y - fm2y) * m.inv_mass[kYh2];
  if (m.active[kX1]) {
    const double d1x = v[kX1] - v[kXh1], d1y = v[kY1] - v[kYh1];
    const double d2x = v[kX2] - v[kXh2], d2y = v[kY2] - v[kYh2];
    dissipated +=
        m.c_bearing1 * (d1x * d1x + d1y * d1y) + m.c_bearing2 * (d2x * d2x + d2y * d2y) +
        m.c_mount * (v[kXh1] * v[kXh1] + v[kYh1] * v[kYh1] + v[kXh2] * v[kXh2] + v[kYh2] * v[kYh2]);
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
    auto sq = [](double a, double b) { return a * a + b * b; };
    E += 0.5 * m.k_bearing1 * sq(y[kX1] - y[kXh1], y[kY1] - y[kYh1]);
    E += 0.5 * m.k_bearing2 * sq(y[kX2] - y[kXh2], y[kY2] - y[kYh2]);
    E += 0.5 * m.k_mount * (sq(y[kXh1], y[kYh1]) + sq(y[kXh2], y[kYh2]));
  }
  // Mesh spring energy in the state's current mode (the mode's stiffness segment).
  MeshSample ms;
  std::array<double, kStateSize> scratch{};
  derivatives(m, s, s.t, y, &s.mode, scratch.data(), &ms);
  const double b = m.half_backlash;
  const int c = b == 0.0 ? 1 : s.mode.contact;
  const double f = c == 1 ? ms.deflection - b : (c == -1 ? ms.deflection + b : 0.0);
  E += 0.5 * ms.stiffness * f * f;
  if (s.load != nullptr) E += s.load->stored_energy();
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
