#include "damprig/gear/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/thread_pool.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::gear {
namespace {

using Vec = std::array<double, kStateSize>;

// Dormand-Prince 5(4) tableau (Dormand & Prince 1980; Hairer, Norsett & Wanner, DOPRI5).
constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                 a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                 b6 = 11.0 / 84;
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;

bool finite(const Vec& y) noexcept {
  for (double v : y)
    if (!std::isfinite(v)) return false;
  return true;
}

double fixed_time(const Model& m, std::int64_t n) noexcept {
  return static_cast<double>(n) * m.grid_per_step / (m.grid_rate_hz * m.substeps);
}

void flag(State& s, Anomaly a, double value) noexcept {
  if (s.anomaly != Anomaly::kNone) return;
  s.anomaly = a;
  s.anomaly_time = s.t;
  s.anomaly_value = value;
}

// Bookkeeping after the state has moved to a new mode: the parametric energy of a
// stiffness jump 0.5 (k+ - k-) f^2 at the breakpoint, and the contact counters. `start` is
// the mesh at the beginning of a fixed step that straddled the jump: the deflection at the
// crossing is then interpolated along the step from the phase, which keeps the bookkeeping
// error at second order instead of first.
void switch_mode(const Model& m, State& s, const Mode& next, const MeshSample* start) noexcept {
  const Mode prev = s.mode;
  if (next.segment != prev.segment || next.cycle != prev.cycle) {
    MeshSample now;
    Vec scratch;
    derivatives(m, s, s.t, s.y.data(), &next, scratch.data(), &now);
    s.rhs_evaluations += 1;
    const auto& br = m.stiffness.breakpoints();
    const bool forward =
        next.cycle > prev.cycle || (next.cycle == prev.cycle && next.segment > prev.segment);
    const double pb =
        forward ? static_cast<double>(next.cycle) + br[static_cast<std::size_t>(next.segment)]
                : static_cast<double>(prev.cycle) + br[static_cast<std::size_t>(prev.segment)];
    double delta = now.deflection;
    if (start != nullptr && now.phase != start->phase) {
      const double w = std::clamp((pb - start->phase) / (now.phase - start->phase), 0.0, 1.0);
      delta = start->deflection + w * (now.deflection - start->deflection);
    }
    const double b = m.half_backlash;
    const int c = b == 0.0 ? 1 : (delta > b ? 1 : (delta < -b ? -1 : 0));
    const double f = c == 1 ? delta - b : (c == -1 ? delta + b : 0.0);
    const double k_before = m.stiffness.eval(prev.segment, pb - static_cast<double>(prev.cycle)).k;
    const double k_after = m.stiffness.eval(next.segment, pb - static_cast<double>(next.cycle)).k;
    s.y[2 * kNumDof + kWorkExcitation] += 0.5 * (k_after - k_before) * f * f;
    ++s.stiffness_switches;
  }
  if (next.contact != prev.contact) {
    ++s.contact_events;
    s.last_contact_event_t = s.t;
    if (prev.contact == 1) ++s.separations;
    if (next.contact == -1) ++s.back_contacts;
  }
  s.mode = next;
}

void post_step_checks(const Model& m, State& s) noexcept {
  if (!finite(s.y)) {
    flag(s, Anomaly::kNonFinite, 0.0);
    return;
  }
  if (std::abs(s.mesh.deflection) > m.max_deflection) {
    flag(s, Anomaly::kDeflection, s.mesh.deflection);
  }
}

void commit_load(State& s) noexcept {
  const double* v = s.y.data() + kNumDof;
  const double* a = s.dy.data() + kNumDof;
  for (const bool gear : {false, true}) {
    ExternalLoad* load = gear ? s.loads.gear : s.loads.pinion;
    if (load == nullptr) continue;
    const int th = gear ? kTheta2 : kTheta1, ix = gear ? kX2 : kX1, iy = gear ? kY2 : kY1;
    load->commit(s.t, {s.y[th], v[th], s.y[ix], s.y[iy], v[ix], v[iy], a[th], a[ix], a[iy]});
  }
}

void step_rk4(const Model& m, State& s) noexcept {
  const double h = m.dt, t0 = s.t;
  Vec& k1 = s.dy;
  Vec& k2 = s.k[1];
  Vec& k3 = s.k[2];
  Vec& k4 = s.k[3];
  Vec& yt = s.y_trial;
  for (int i = 0; i < kStateSize; ++i) yt[i] = s.y[i] + 0.5 * h * k1[i];
  derivatives(m, s, t0 + 0.5 * h, yt.data(), nullptr, k2.data());
  for (int i = 0; i < kStateSize; ++i) yt[i] = s.y[i] + 0.5 * h * k2[i];
  derivatives(m, s, t0 + 0.5 * h, yt.data(), nullptr, k3.data());
  for (int i = 0; i < kStateSize; ++i) yt[i] = s.y[i] + h * k3[i];
  derivatives(m, s, t0 + h, yt.data(), nullptr, k4.data());
  for (int i = 0; i < kStateSize; ++i) {
    s.y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  ++s.step_index;
  s.t = fixed_time(m, s.step_index);
  const MeshSample start = s.mesh;
  switch_mode(m, s, live_mode(m, s.t, s.y.data()), &start);
  derivatives(m, s, s.t, s.y.data(), nullptr, s.dy.data(), &s.mesh);
  s.rhs_evaluations += 4;
}

// Velocity Verlet (Newmark beta = 0, gamma = 1/2) kick-drift-kick; velocity-dependent forces
// use the half-step velocity, as in LIGGGHTS' nve/sphere. One evaluation per step; the
// energy integrals use the trapezoidal rule on the evaluated powers.
void step_verlet(const Model& m, State& s) noexcept {
  const double h = m.dt;
  double* q = s.y.data();
  double* v = q + kNumDof;
  const double* a = s.dy.data() + kNumDof;
  const double* p0 = s.dy.data() + 2 * kNumDof;
  std::array<double, kNumEnergy> power0;
  for (int i = 0; i < kNumEnergy; ++i) power0[static_cast<std::size_t>(i)] = p0[i];
  for (int i = 0; i < kNumDof; ++i) {
    v[i] += 0.5 * h * a[i];
    q[i] += h * v[i];
  }
  ++s.step_index;
  s.t = fixed_time(m, s.step_index);
  const MeshSample start = s.mesh;
  switch_mode(m, s, live_mode(m, s.t, s.y.data()), &start);
  derivatives(m, s, s.t, s.y.data(), nullptr, s.dy.data(), &s.mesh);
  for (int i = 0; i < kNumDof; ++i) {
    v[i] += 0.5 * h * s.dy[static_cast<std::size_t>(kNumDof + i)];
    s.dy[static_cast<std::size_t>(i)] = m.active[static_cast<std::size_t>(i)] ? v[i] : 0.0;
  }
  for (int i = 0; i < kNumEnergy; ++i) {
    q[2 * kNumDof + i] +=
        0.5 * h *
        (power0[static_cast<std::size_t>(i)] + s.dy[static_cast<std::size_t>(2 * kNumDof + i)]);
  }
  s.rhs_evaluations += 1;
}

// One Dormand-Prince trial from (t, y) with step h in the frozen mode; returns the error
// norm and leaves the 5th-order solution in y_trial and f(t + h, y_trial) in k[6].
double dp_trial(const Model& m, State& s, double h) noexcept {
  const double t = s.t;
  const Vec& y = s.y;
  const Vec& k1 = s.dy;
  auto& k = s.k;
  Vec& yt = s.y_trial;
  const Mode* md = &s.mode;
  for (int i = 0; i < kStateSize; ++i) yt[i] = y[i] + h * a21 * k1[i];
  derivatives(m, s, t + c2 * h, yt.data(), md, k[1].data());
  for (int i = 0; i < kStateSize; ++i) yt[i] = y[i] + h * (a31 * k1[i] + a32 * k[1][i]);
  derivatives(m, s, t + c3 * h, yt.data(), md, k[2].data());
  for (int i = 0; i < kStateSize; ++i)
    yt[i] = y[i] + h * (a41 * k1[i] + a42 * k[1][i] + a43 * k[2][i]);
  derivatives(m, s, t + c4 * h, yt.data(), md, k[3].data());
  for (int i = 0; i < kStateSize; ++i)
    yt[i] = y[i] + h * (a51 * k1[i] + a52 * k[1][i] + a53 * k[2][i] + a54 * k[3][i]);
  derivatives(m, s, t + c5 * h, yt.data(), md, k[4].data());
  for (int i = 0; i < kStateSize; ++i)
    yt[i] =
        y[i] + h * (a61 * k1[i] + a62 * k[1][i] + a63 * k[2][i] + a64 * k[3][i] + a65 * k[4][i]);
  derivatives(m, s, t + h, yt.data(), md, k[5].data());
  for (int i = 0; i < kStateSize; ++i)
    yt[i] = y[i] + h * (b1 * k1[i] + b3 * k[2][i] + b4 * k[3][i] + b5 * k[4][i] + b6 * k[5][i]);
  derivatives(m, s, t + h, yt.data(), md, k[6].data());
  s.rhs_evaluations += 6;

  // Error norm over positions and velocities. Angles get only an absolute tolerance
  // expressed along the line of action (a relative one would scale with the run length).
  const double w_ref = kTwoPi * std::max(m.modes.max_frequency_hz, 1.0);
  double err2 = 0;
  int n = 0;
  for (int i = 0; i < 2 * kNumDof; ++i) {
    const int dof = i % kNumDof;
    if (!m.active[static_cast<std::size_t>(dof)]) continue;
    const bool vel = i >= kNumDof;
    const bool angle = dof == kTheta1 || dof == kTheta2;
    const double r = dof == kTheta1 ? m.rb1 : (dof == kTheta2 ? m.rb2 : 1.0);
    const double sc =
        angle ? m.atol / r * (vel ? w_ref : 1.0)
              : m.atol * (vel ? w_ref : 1.0) + m.rtol * std::max(std::abs(y[i]), std::abs(yt[i]));
    const double ei =
        h * (e1 * k1[i] + e3 * k[2][i] + e4 * k[3][i] + e5 * k[4][i] + e6 * k[5][i] + e7 * k[6][i]);
    err2 += (ei / sc) * (ei / sc);
    ++n;
  }
  return std::sqrt(err2 / std::max(n, 1));
}

// Value of the event function that separates mode `from` and mode `to` at state y.
double event_value(const Model& m, const State& s, double t, const double* y, const Mode& from,
                   const Mode& to, bool contact_event) noexcept {
  MeshSample ms;
  Vec scratch;
  derivatives(m, s, t, y, &from, scratch.data(), &ms);
  if (contact_event) {
    const bool upper = from.contact == 1 || (from.contact == 0 && to.contact == 1);
    return ms.deflection - (upper ? m.half_backlash : -m.half_backlash);
  }
  const bool forward =
      to.cycle > from.cycle || (to.cycle == from.cycle && to.segment > from.segment);
  const double lo = static_cast<double>(from.cycle) +
                    m.stiffness.breakpoints()[static_cast<std::size_t>(from.segment)];
  const double hi = static_cast<double>(from.cycle) + m.stiffness.segment_end(from.segment);
  return ms.phase - (forward ? hi : lo);
}

// Earliest step size in (0, h] at which the frozen-mode trajectory crosses the event that
// leads from s.mode to `to`; Illinois false position on the step size, each trial a full
// Dormand-Prince step so the located state carries the integrator's accuracy.
double locate_event(const Model& m, State& s, double h, const Mode& to,
                    bool contact_event) noexcept {
  double lo = 0.0, hi = h;
  double g_lo = event_value(m, s, s.t, s.y.data(), s.mode, to, contact_event);
  dp_trial(m, s, h);
  double g_hi = event_value(m, s, s.t + h, s.y_trial.data(), s.mode, to, contact_event);
  s.rhs_evaluations += 2;
  if (g_lo * g_hi > 0.0) return h;  // not bracketed (grazing): take the whole step
  int side = 0;
  for (int it = 0; it < 60 && (hi - lo) > 1e-13 * h + 1e-300; ++it) {
    double x = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
    if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
    dp_trial(m, s, x);
    const double gx = event_value(m, s, s.t + x, s.y_trial.data(), s.mode, to, contact_event);
    s.rhs_evaluations += 1;
    if (gx == 0.0) {
      hi = x;
      break;
    }
    if (gx * g_hi < 0.0) {
      lo = x;
      g_lo = gx;
      if (side == -1) g_hi *= 0.5;
      side = -1;
    } else {
      hi = x;
      g_hi = gx;
      if (side == +1) g_lo *= 0.5;
      side = +1;
    }
  }
  return hi;
}

void step_dp45(const Model& m, State& s) noexcept {
  const double target = static_cast<double>(s.grid_index + 1) / m.grid_rate_hz;
  const double h_floor = 1e-14 * std::max(target, 1e-3);
  while (s.t < target && s.anomaly == Anomaly::kNone) {
    double h = std::min(s.dt_adaptive, target - s.t);
    const bool last = h >= target - s.t;
    const double err = dp_trial(m, s, h);
    if (!(err <= 1.0)) {
      ++s.rejected_steps;
      const double fac = std::isfinite(err) ? std::max(0.2, 0.9 * std::pow(err, -0.2)) : 0.2;
      s.dt_adaptive = h * fac;
      if (s.dt_adaptive < h_floor) flag(s, Anomaly::kStepUnderflow, s.dt_adaptive);
      continue;
    }
    const double fac = err > 0 ? std::min(5.0, std::max(0.2, 0.9 * std::pow(err, -0.2))) : 5.0;
    const double t_new = last ? target : s.t + h;
    Mode next = live_mode(m, t_new, s.y_trial.data());
    if (next == s.mode) {
      s.y = s.y_trial;
      s.dy = s.k[6];
      s.t = t_new;
      // A step cut short to land on the grid says little about the step that would pass.
      const double proposal = last ? std::max(s.dt_adaptive, h * fac) : h * fac;
      s.dt_adaptive = std::min(proposal, 1.0 / m.grid_rate_hz);
      ++s.accepted_steps;
      continue;
    }
    // The mode changed inside the step: find the earliest event and stop just past it.
    double h_ev = h;
    Mode first = next;
    if (next.contact != s.mode.contact) {
      Mode to = s.mode;
      to.contact = next.contact;
      h_ev = locate_event(m, s, h, to, true);
      first = to;
    }
    if (next.segment != s.mode.segment || next.cycle != s.mode.cycle) {
      Mode to = s.mode;
      to.segment = next.segment;
      to.cycle = next.cycle;
      const double h_seg = locate_event(m, s, h, to, false);
      if (h_seg < h_ev) {
        h_ev = h_seg;
        first = to;
      }
    }
    dp_trial(m, s, h_ev);
    s.y = s.y_trial;
    s.t = (h_ev >= target - s.t) ? target : s.t + h_ev;
    // Rounding can leave the landed state a hair short of the boundary: the located event
    // decides the new mode then, so the loop always makes progress.
    Mode landed = live_mode(m, s.t, s.y.data());
    if (landed == s.mode) landed = first;
    switch_mode(m, s, landed, nullptr);
    derivatives(m, s, s.t, s.y.data(), &s.mode, s.dy.data());
    s.rhs_evaluations += 1;
    ++s.accepted_steps;
    s.dt_adaptive = std::max(h - h_ev, 1e-3 * h);
  }
  derivatives(m, s, s.t, s.y.data(), &s.mode, s.dy.data(), &s.mesh);
  s.rhs_evaluations += 1;
}

}  // namespace

double thread_cpu_seconds() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  // Work this thread handed to the shared pool (a DEM's holes) is its cost too.
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec) +
         ThreadPool::delegated_cpu_seconds();
}

double EnergyBalance::throughput() const noexcept {
  return std::abs(input_work) + std::abs(output_work) + std::abs(excitation_work) +
         std::abs(external_work) + dissipated;
}

double EnergyBalance::relative_residual() const noexcept {
  const double d = dissipated > 0 ? dissipated : throughput();
  return d > 0 ? std::abs(residual) / d : std::abs(residual);
}

EnergyBalance energy_balance(const Model& m, const State& s) {
  EnergyBalance e;
  const double* w = s.y.data() + 2 * kNumDof;
  e.input_work = w[kWorkIn];
  e.output_work = w[kWorkOut];
  e.excitation_work = w[kWorkExcitation];
  e.dissipated = w[kDissipated];
  e.external_work = w[kWorkExternal];
  e.stored_change = stored_energy(m, s) - s.stored_energy0;
  e.residual = e.input_work - e.output_work + e.excitation_work + e.external_work - e.dissipated -
               e.stored_change;
  return e;
}

void step(const Model& m, State& s) noexcept {
  if (s.anomaly != Anomaly::kNone) return;
  switch (m.integrator) {
    case Integrator::kRk4:
      step_rk4(m, s);
      ++s.accepted_steps;
      break;
    case Integrator::kVerlet:
      step_verlet(m, s);
      ++s.accepted_steps;
      break;
    case Integrator::kDp45:
      step_dp45(m, s);
      ++s.grid_index;
      break;
  }
  commit_load(s);
  post_step_checks(m, s);
}

namespace {

// Where advance() writes the caller's chunk.
struct Outputs {
  std::array<double*, 3> accel{};
  double* force = nullptr;
  double* dte = nullptr;
  std::int64_t first = 0;  ///< recorded index of the chunk's first sample
};

void sample_now(const Model& m, const State& s, std::array<double, 4>& v) noexcept {
  if (m.structure == Structure::kGearbox) {
    // The point's acceleration (small rocking angles) in the box's own axes. A piezo sensor
    // does not see gravity's static part, but it does see gravity's component along its
    // horizontal axis change as the box rocks, g (phi - phi0).
    const double* a = s.dy.data() + kNumDof;
    const double phi = s.y[kPhib] - m.q0[kPhib];
    v[0] = a[kXb] - a[kPhib] * (m.sensor_y - m.box_cy) + m.gravity * phi;
    v[1] = a[kYb] + a[kPhib] * (m.sensor_x - m.box_cx);
  } else {
    const int hx = m.output_housing_is_gear ? kXh2 : kXh1;
    const int hy = m.output_housing_is_gear ? kYh2 : kYh1;
    v[0] = s.dy[static_cast<std::size_t>(kNumDof + hx)];
    v[1] = s.dy[static_cast<std::size_t>(kNumDof + hy)];
  }
  v[2] = s.mesh.force;
  v[3] = s.mesh.deflection;
}

void check_policy(const Model& m, RunState& r, std::int64_t g) noexcept {
  State& s = r.state;
  // The residual is judged against the energy the vibration exchanges (dissipation and
  // excitation), not against the motor-to-brake flow that passes straight through: an
  // unstable step that saturates in the backlash keeps the latter balanced while the
  // former doubles. A floor of 1e-6 of the through-flow avoids dividing by ~0 in undamped
  // scenes, and the first 64 output samples are skipped while D is still tiny.
  if (s.anomaly == Anomaly::kNone && g % m.grid_decimation == 0 && g / m.grid_decimation >= 64) {
    const EnergyBalance e = energy_balance(m, s);
    const double scale =
        e.dissipated + std::abs(e.excitation_work) + std::abs(e.external_work) +
        1e-6 * (std::abs(e.input_work) + std::abs(e.output_work) + std::abs(s.stored_energy0));
    if (!std::isfinite(e.residual)) {
      flag(s, Anomaly::kNonFinite, 0.0);
    } else if (std::abs(e.residual) > m.max_energy_residual * scale) {
      flag(s, Anomaly::kEnergyResidual, e.residual / scale);
    }
  }
  if (s.anomaly != Anomaly::kNone) {
    std::string detail;
    if (s.anomaly == Anomaly::kEnergyResidual) {
      detail = fmt::format(" ({:.3g} of the dissipated plus excitation energy, limit {:.3g})",
                           s.anomaly_value, m.max_energy_residual);
    } else if (s.anomaly == Anomaly::kDeflection) {
      detail = fmt::format(" ({:.3g} m, limit {:.3g} m)", s.anomaly_value, m.max_deflection);
    }
    r.status = Status::anomaly(
        to_string(s.anomaly), s.anomaly_time,
        fmt::format("simulation of scene '{}' stopped at t = {:.6f} s: {}{}; integrator {} with "
                    "step {:.4g} s (omega_max dt = {:.3f})",
                    m.spec.name, s.anomaly_time, to_string(s.anomaly), detail,
                    m.spec.numerics.integrator,
                    m.integrator == Integrator::kDp45 ? s.dt_adaptive : m.dt, m.stability_product));
  }
}

void emit(const Model& m, RunState& r, const Outputs& out, std::int64_t g,
          const std::array<double, 4>& v) noexcept {
  State& s = r.state;
  const std::int64_t R = m.grid_decimation;
  std::array<double, 4> f;
  for (std::size_t c = 0; c < 4; ++c) f[c] = s.filters[c].process(m.anti_alias, v[c]);
  const std::int64_t j = g / R - 1 - m.settle_samples;
  if (g % R == 0 && j >= 0) {
    // j counts recorded samples from the end of the settle; the caller's chunk starts at
    // out.first.
    const auto u = static_cast<std::size_t>(j - out.first);
    for (std::size_t c = 0; c < 3; ++c) {
      const int src = m.channel_source[c];
      const double x = src == 2 ? 0.0 : f[static_cast<std::size_t>(src)];
      out.accel[c][u] = x + (m.noise_rms > 0 ? m.noise_rms * s.rng.normal() : 0.0);
    }
    if (out.force != nullptr) out.force[u] = f[2];
    if (out.dte != nullptr) out.dte[u] = f[3];
  }
  if (g > m.settle_samples * R && s.mode.contact != 1) ++r.separated;
}

void run_grid_until(const Model& m, RunState& r, const Outputs& out, std::int64_t g_end) noexcept {
  State& s = r.state;
  std::int64_t& g = r.grid;
  while (g < g_end && r.status.ok()) {
    if (m.integrator == Integrator::kDp45 || m.grid_per_step == 1) {
      for (int k = 0; k < (m.integrator == Integrator::kDp45 ? 1 : m.substeps); ++k) step(m, s);
      ++g;
      sample_now(m, s, r.now);
      emit(m, r, out, g, r.now);
      check_policy(m, r, g);
    } else if (r.pending > 0) {
      // Grid points left over from a step that straddled the previous chunk's end.
      ++g;
      const double w = static_cast<double>(m.grid_per_step - r.pending + 1) / m.grid_per_step;
      std::array<double, 4> v;
      for (std::size_t c = 0; c < 4; ++c) v[c] = r.prev[c] + w * (r.now[c] - r.prev[c]);
      --r.pending;
      emit(m, r, out, g, v);
      check_policy(m, r, g);
    } else {
      // A step spans several grid intervals: interpolate the outputs linearly between its ends.
      r.prev = r.now;
      step(m, s);
      sample_now(m, s, r.now);
      r.pending = m.grid_per_step;
    }
  }
}

}  // namespace

RunState start_run(const Model& m, ExternalLoad* load, Body load_body) {
  return start_run(m, BodyLoads::on(load, load_body));
}

RunState start_run(const Model& m, const BodyLoads& loads) {
  const auto wall0 = std::chrono::steady_clock::now();
  RunState r;
  r.state = make_state(m);
  State& s = r.state;
  if (loads.any()) {
    s.loads = loads;
    derivatives(m, s, 0.0, s.y.data(), nullptr, s.dy.data());
    s.stored_energy0 = stored_energy(m, s);
  }
  derivatives(m, s, 0.0, s.y.data(), nullptr, s.dy.data(), &s.mesh);
  sample_now(m, s, r.now);
  for (std::size_t c = 0; c < 4; ++c) s.filters[c].settle_to(m.anti_alias, r.now[c]);
  s.loads = {};
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

Status advance(const Model& m, RunState& r, std::int64_t n, SignalBlock& accel,
               std::vector<double>* mesh_force_n, std::vector<double>* dte_m, ExternalLoad* load,
               Body load_body) noexcept {
  return advance(m, r, n, accel, mesh_force_n, dte_m, BodyLoads::on(load, load_body));
}

Status advance(const Model& m, RunState& r, std::int64_t n, SignalBlock& accel,
               std::vector<double>* mesh_force_n, std::vector<double>* dte_m,
               const BodyLoads& loads) noexcept {
  DAMPRIG_CHECK(n >= 0, "gear::advance: negative sample count");
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_seconds();
  accel = SignalBlock(m.channels, static_cast<std::size_t>(n), m.output_rate_hz,
                      m.settle_samples + r.recorded);
  if (mesh_force_n != nullptr) mesh_force_n->assign(static_cast<std::size_t>(n), 0.0);
  if (dte_m != nullptr) dte_m->assign(static_cast<std::size_t>(n), 0.0);
  Outputs out;
  out.accel = {accel.channel(0).data(), accel.channel(1).data(), accel.channel(2).data()};
  out.force = mesh_force_n != nullptr ? mesh_force_n->data() : nullptr;
  out.dte = dte_m != nullptr ? dte_m->data() : nullptr;
  out.first = r.recorded;
  // The loads are the caller's for this call only: a copied RunState must not point at them.
  r.state.loads = loads;
  // Sample j (0-based, after the settle) is emitted at grid point (settle + j + 1) R.
  run_grid_until(m, r, out, (m.settle_samples + r.recorded + n) * m.grid_decimation);
  r.state.loads = {};
  r.recorded += n;
  r.cpu_s += thread_cpu_seconds() - cpu0;
  r.wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r.status;
}

SimulationDiagnostics diagnostics(const Model& m, const RunState& r) noexcept {
  const State& s = r.state;
  SimulationDiagnostics d;
  d.accepted_steps = s.accepted_steps;
  d.rejected_steps = s.rejected_steps;
  d.rhs_evaluations = s.rhs_evaluations;
  d.contact_events = s.contact_events;
  d.separations = s.separations;
  d.back_contacts = s.back_contacts;
  d.stiffness_switches = s.stiffness_switches;
  const std::int64_t recorded_grid = r.recorded * m.grid_decimation;
  d.separated_fraction = recorded_grid > 0
                             ? static_cast<double>(r.separated) / static_cast<double>(recorded_grid)
                             : 0.0;
  d.simulated_s = static_cast<double>(r.grid) / (m.output_rate_hz * m.grid_decimation);
  d.dt_s = m.integrator == Integrator::kDp45
               ? d.simulated_s / std::max<std::int64_t>(1, s.accepted_steps)
               : m.dt;
  d.wall_time_s = r.wall_s;
  d.cpu_time_s = r.cpu_s;
  return d;
}

SimulationResult simulate(const Model& m, const SimulationOptions& opt) {
  const std::int64_t n_record =
      opt.duration_s >= 0
          ? std::max<std::int64_t>(1, std::llround(opt.duration_s * m.output_rate_hz))
          : m.record_samples;
  Simulation sim(m, opt);
  SimulationResult res;
  res.status = sim.advance(n_record, res.acceleration, &res.mesh_force_n, &res.dte_m);
  res.energy = sim.energy();
  res.diagnostics = sim.diagnostics();
  return res;
}

}  // namespace damprig::gear
