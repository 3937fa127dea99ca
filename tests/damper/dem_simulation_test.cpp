// Physics invariants of the full DEM path (compile -> state -> rotating-frame integration):
// impacts against the walls, frames, energy, pendulum order, the time-step limit.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <vector>
#include <numbers>

#include "damprig/common/errors.hpp"
#include "damprig/common/status.hpp"
#include "damprig/common/thread_pool.hpp"
#include "damprig/damper/dem_contact_law.hpp"
#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_simulation.hpp"
#include "damprig/damper/dem_state.hpp"
#include "dem_test_support.hpp"
#include "test_support.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig;
using namespace damprig::damper;
using Catch::Matchers::Contains;

namespace {

DemDriveSpec still(double rpm = 0.0, std::array<double, 3> g = {0.0, 0.0, 0.0}) {
  DemDriveSpec d;
  d.speed_rpm = rpm;
  d.gravity_m_per_s2 = g;
  return d;
}

// One steel bead (R = 1.5 mm) in a hole of radius 10 mm, 20 mm long, on the gear axis.
DamperSpec one_bead(double e, double mu, double steps = 300.0, double v_design = 0.5) {
  auto s = demtest::steel_spec(3, 0.0, 0.01, 0.02, 0.003, 1, e, mu);
  s.time_step.steps_per_contact = steps;
  s.time_step.design_impact_speed_m_per_s = v_design;
  return s;
}

// Bead just touching the z- end wall, moving at (vt, 0, -vn); returns the state after the
// bounce (3 contact times, no field).
DemState<3> bounce(const DamperModel& m, double vn, double vt) {
  DemState<3> s(m);
  const auto& c = m.cavities()[0];
  s.position[0] = DemVec<3>{{0.0, 0.0, -(0.5 * c.length - c.bead_radius) + 1e-12}};
  s.velocity[0] = DemVec<3>{{vt, 0.0, -vn}};
  const double tc = hertz_contact_time(
      c.bead_mass, c.bead_radius, m.pairs()[static_cast<std::size_t>(c.pair_bead_end)].e_star, vn);
  REQUIRE(dem_run(m, s, still(), 3.0 * tc).ok());
  return s;
}

// Hertz overlap under a static normal force N: delta = (3 N / (4 E* sqrt(R*)))^(2/3).
double static_overlap(const ContactPairCoefficients& p, double n) {
  return std::pow(3.0 * n / (4.0 * p.e_star * std::sqrt(p.r_eff)), 2.0 / 3.0);
}

}  // namespace

TEST_CASE("DEM wall impact returns the input restitution for each law (T2 via the DEM)",
          "[damper][dem]") {
  for (double e : {0.01, 0.05, 0.2, 0.5, 0.9, 1.0}) {
    CAPTURE(e);
    auto spec = one_bead(e, 0.3);
    DemState<3> hz = bounce(compile(spec), 0.5, 0.0);
    // 300 steps per contact: the damped Hertz law's first-order error is below 2e-3 there
    // (contact-law test: 5e-4 at 1000 steps).
    CHECK(hz.velocity[0][2] / 0.5 == Approx(e).margin(2e-3));
    spec.law = LinearSpringDashpotParams{2e-5, 2.0 / 7.0};
    DemState<3> ln = bounce(compile(spec), 0.5, 0.0);
    CHECK(ln.velocity[0][2] / 0.5 == Approx(e).margin(2e-3));  // same first-order bound
    // Head-on: no tangential force, no spin, all loss in normal damping.
    CHECK(ln.spin[0][1] == 0.0);
    const DemEnergy en = total_energy(ln);
    CHECK(en.dissipated_tangential == Approx(0.0).margin(1e-15));
    const double ke0 = 0.5 * compile(spec).cavities()[0].bead_mass * 0.25;
    const double e_out = ln.velocity[0][2] / 0.5;
    CHECK(en.dissipated_normal == Approx(ke0 * (1.0 - e_out * e_out)).margin(1e-4 * ke0));
    // The audit balances: residual below 1e-3 of the impact energy.
    CHECK(std::abs(en.residual()) < 1e-3 * ke0);
  }
}

TEST_CASE("Clamped end of contact raises restitution, Thornton restores it", "[damper][dem]") {
  auto spec = one_bead(0.5, 0.3);
  spec.contact_end = ContactEnd::kClamped;
  // e_clamp(0.5) = 0.5503 (model research T2b), velocity-independent.
  CHECK(bounce(compile(spec), 0.5, 0.0).velocity[0][2] / 0.5 == Approx(0.5503).margin(2e-3));
  CHECK(bounce(compile(spec), 0.05, 0.0).velocity[0][2] / 0.05 == Approx(0.5503).margin(2e-3));
  spec.contact_end = ContactEnd::kClampedThornton;
  // Thornton's fit is quoted at +-0.003; 2e-3 more for 300 steps per contact.
  CHECK(bounce(compile(spec), 0.5, 0.0).velocity[0][2] / 0.5 == Approx(0.5).margin(5e-3));
}

TEST_CASE("Oblique impact in the sliding branch (T3)", "[damper][dem]") {
  // e = 1 keeps F_n >= 0 so the friction impulse is exactly mu (1 + e) m v_n. v_t/v_n = 4 >=
  // (7/2) mu (1 + e) = 2.1: sliding throughout. v_t' = v_t - mu (1+e) v_n, w R = 5/2 mu (1+e) v_n.
  const double mu = 0.3, vn = 0.5, vt = 2.0;
  const DamperModel m = compile(one_bead(1.0, mu));
  const DemState<3> s = bounce(m, vn, vt);
  const double r = m.cavities()[0].bead_radius;
  // 1e-3: the spring's build-up at touch is a few steps of the 300 per contact.
  CHECK(s.velocity[0][0] == Approx(vt - mu * 2.0 * vn).epsilon(1e-3));
  CHECK(s.velocity[0][2] == Approx(vn).epsilon(1e-3));
  // Contact at -z: spin about y, w_y R = -(5/2) mu (1+e) v_n for motion along +x.
  CHECK(std::abs(s.spin[0][1]) * r == Approx(2.5 * mu * 2.0 * vn).epsilon(1e-3));
  // Energy lost = friction work; the audit books it as tangential dissipation.
  const DemEnergy en = total_energy(s);
  const double mass = m.cavities()[0].bead_mass;
  const double ke_out = 0.5 * mass * (s.velocity[0][0] * s.velocity[0][0] + vn * vn) +
                        0.5 * m.cavities()[0].bead_inertia * s.spin[0][1] * s.spin[0][1];
  const double ke_in = 0.5 * mass * (vt * vt + vn * vn);
  CHECK(en.dissipated_tangential == Approx(ke_in - ke_out).epsilon(1e-3));
  CHECK(std::abs(en.residual()) < 1e-4 * ke_in);
}

TEST_CASE("Oblique impact with mu = 0 and mu = 1.5: frictionless and sticking limits",
          "[damper][dem]") {
  {
    const DemState<3> s = bounce(compile(one_bead(0.5, 0.0)), 0.5, 1.0);
    CHECK(s.velocity[0][0] == Approx(1.0).epsilon(1e-12));  // mu = 0: tangential untouched
    CHECK(s.spin[0][1] == 0.0);
  }
  {
    // mu = 1.5: sticking branch. The rigid-body limit is v_t' = 5/7 v_t; a tangential spring
    // deviates (Maw-Barber-Fawcett), so only invariants are checked: the bead does not gain
    // energy, the tangential loss is non-negative and the audit balances.
    const DamperModel m = compile(one_bead(0.5, 1.5));
    const DemState<3> s = bounce(m, 0.5, 0.5);
    const DemEnergy en = total_energy(s);
    CHECK(std::abs(s.velocity[0][0]) < 0.5);
    CHECK(en.dissipated_tangential >= -1e-12);
    const double ke_in = 0.5 * m.cavities()[0].bead_mass * 0.5;
    CHECK(std::abs(en.residual()) < 1e-3 * ke_in);
  }
}

TEST_CASE("Sliding then rolling sphere loses 2/7 of its energy (T4)", "[damper][dem]") {
  const double mu = 0.3, v0 = 0.1, g = 9.81;
  auto spec = demtest::steel_spec(3, 0.0, 0.02, 0.02, 0.003, 1, 0.5, mu);
  spec.time_step.steps_per_contact = 30;
  const DamperModel m = compile(spec);
  const auto& c = m.cavities()[0];
  DemState<3> s(m);
  const double delta0 =
      static_overlap(m.pairs()[static_cast<std::size_t>(c.pair_bead_end)], c.bead_mass * g);
  s.position[0] = DemVec<3>{{-0.01, 0.0, -(0.5 * c.length - c.bead_radius) - delta0}};
  s.velocity[0] = DemVec<3>{{v0, 0.0, 0.0}};
  // Rolling starts at t* = 2 v0/(7 mu g) = 9.7 ms; run to 2.5 t*.
  const double t_star = 2.0 * v0 / (7.0 * mu * g);
  REQUIRE(dem_run(m, s, still(0.0, {0.0, 0.0, -g}), 2.5 * t_star).ok());
  // v_final = 5/7 v0, rolling: w R = v. 2e-3: the tangential spring's stick-slip transient.
  CHECK(s.velocity[0][0] == Approx(5.0 * v0 / 7.0).epsilon(2e-3));
  CHECK(std::abs(s.spin[0][1]) * c.bead_radius == Approx(5.0 * v0 / 7.0).epsilon(2e-3));
  const DemEnergy en = total_energy(s);
  // Friction work = (1/7) m v0^2, i.e. 2/7 of the kinetic energy, whatever mu.
  CHECK(en.dissipated_tangential == Approx(c.bead_mass * v0 * v0 / 7.0).epsilon(5e-3));
  CHECK(std::abs(en.residual()) < 1e-3 * 0.5 * c.bead_mass * v0 * v0);
}

TEST_CASE(
    "A bead at rest in a rotating hole: N = m Omega^2 (r_c + rho), no dissipation, no "
    "rolling torque (T5)",
    "[damper][dem]") {
  const double rc = 0.055, rh = 0.008, rpm = 600.0;
  const double omega = rpm * 2.0 * kPi / 60.0;
  auto spec = demtest::steel_spec(3, rc, rh, 0.02, 0.003, 1, 0.5, 0.3);
  spec.rolling = RollingModel::kEpsd2;
  spec.interactions[0].rolling_friction = 0.1;
  for (int dim : {2, 3}) {
    CAPTURE(dim);
    spec.dimension = dim;
    const DamperModel m = compile(spec);
    const auto& c = m.cavities()[0];
    const auto& pw = m.pairs()[static_cast<std::size_t>(c.pair_bead_wall)];
    // Equilibrium overlap: fixed point of delta = static_overlap(m Omega^2 (r_c + R_h - R_b +
    // delta)).
    double delta = 0.0;
    for (int k = 0; k < 50; ++k) {
      delta = static_overlap(pw, c.bead_mass * omega * omega * (rc + rh - c.bead_radius + delta));
    }
    const double n_expected = c.bead_mass * omega * omega * (rc + rh - c.bead_radius + delta);
    auto run = [&]<int D>(DemState<D>& s) {
      s.position[0][0] = rh - c.bead_radius + delta;
      s.position[0][1] = 0.0;
      if constexpr (D == 3) s.position[0][2] = 0.0;
      REQUIRE(dem_run(m, s, still(rpm), 2e-3).ok());
      const DamperLoad l = dem_instant_load(s);
      // Force on the gear: outward, N; torque zero (radial force through the axis).
      CHECK(l.force_gear_frame_n[0] == Approx(n_expected).epsilon(1e-6));
      CHECK(std::abs(l.force_gear_frame_n[1]) < 1e-9 * n_expected);
      CHECK(std::abs(l.torque_n_m) < 1e-9 * n_expected * rc);
      const DemEnergy en = total_energy(s);
      // Co-rotation is not rolling: objectivity leaves the rolling spring and spin at zero.
      CHECK(en.dissipated() == Approx(0.0).margin(1e-15));
      CHECK(std::abs(s.spin[0][0]) < 1e-9);
      CHECK(std::abs(s.position[0][1]) < 1e-12);
    };
    if (dim == 2) {
      DemState<2> s(m);
      run(s);
    } else {
      DemState<3> s(m);
      run(s);
    }
  }
}

TEST_CASE("A free bead seen from the rotating frame follows its inertial straight line",
          "[damper][dem][frame]") {
  const double rc = 0.06, rpm = 600.0, omega = rpm * 2.0 * kPi / 60.0;
  const DamperModel m = compile(demtest::steel_spec(3, rc, 0.02, 0.02, 0.003, 1, 0.5, 0.3));
  DemState<3> s(m);
  s.position[0] = DemVec<3>{{0.0, 0.0, 0.0}};
  // Inertial velocity (0.3, 0.4, 0) at X0 = (r_c, 0, 0): relative v = V - Omega z x X0.
  const double vx = 0.3, vy = 0.4;
  s.velocity[0] = DemVec<3>{{vx, vy - omega * rc, 0.0}};
  for (int k = 1; k <= 6; ++k) {
    const double t = 0.5e-3 * k;
    REQUIRE(dem_run(m, s, still(rpm), t).ok());
    const double th = omega * t;
    const double gx = rc + s.position[0][0], gy = s.position[0][1];
    const double ix = std::cos(th) * gx - std::sin(th) * gy;
    const double iy = std::sin(th) * gx + std::cos(th) * gy;
    // Velocity Verlet with exact Coriolis rotation: O(h^2) phase error, < 1e-9 m over 3 ms.
    CHECK(ix == Approx(rc + vx * t).margin(1e-9));
    CHECK(iy == Approx(vy * t).margin(1e-9));
  }
  // No wall was touched: no work, no dissipation; inertial kinetic energy unchanged (the bead
  // co-rotates in spin, so it also carries 1/2 I Omega^2).
  const DemEnergy en = total_energy(s);
  CHECK(en.work_walls == 0.0);
  const auto& c = m.cavities()[0];
  CHECK(en.kinetic ==
        Approx(0.5 * c.bead_mass * (vx * vx + vy * vy) + 0.5 * c.bead_inertia * omega * omega)
            .epsilon(1e-9));
}

TEST_CASE(
    "e = 1, mu = 0: energy conserved in a closed box and the Jacobi integral in a "
    "rotating hole (T6)",
    "[damper][dem][energy][slow]") {
  auto spec = demtest::steel_spec(3, 0.05, 0.006, 0.012, 0.003, 30, 1.0, 0.0);
  spec.time_step.steps_per_contact = 50;
  const DamperModel m = compile(spec);
  for (double rpm : {0.0, 600.0}) {
    CAPTURE(rpm);
    DemState<3> s(m);
    // Deterministic velocities of about 0.5 m/s.
    for (std::size_t i = 0; i < s.velocity.size(); ++i) {
      s.velocity[i] = DemVec<3>{
          {0.5 * std::sin(1.3 * i + 0.2), 0.5 * std::cos(2.1 * i), 0.5 * std::sin(0.7 * i + 1.0)}};
    }
    const double omega = rpm * 2.0 * kPi / 60.0;
    const auto& c = m.cavities()[0];
    auto jacobi = [&](const DemState<3>& st) {
      double j = total_energy(st).elastic;
      for (std::size_t i = 0; i < st.velocity.size(); ++i) {
        const double x = c.centre_x + st.position[i][0], y = c.centre_y + st.position[i][1];
        j += 0.5 * c.bead_mass *
                 (dot(st.velocity[i], st.velocity[i]) - omega * omega * (x * x + y * y)) +
             0.5 * c.bead_inertia * dot(st.spin[i], st.spin[i]);
      }
      return j;
    };
    dem_initialize(m, s, drive_motion(still(rpm), 0.0));
    const double j0 = jacobi(s);
    const double ke_rel = 0.5 * c.bead_mass * 30 * 0.25;
    REQUIRE(dem_run(m, s, still(rpm), 0.01).ok());
    // Measured drift over these 10 ms: 5e-4 of the kinetic energy at 20 steps per contact,
    // 8e-5 at 50, 3.5e-6 at 100 (the error is made at contact onset and end); bound 2e-4.
    CHECK(std::abs(jacobi(s) - j0) < 2e-4 * ke_rel);
    const DemEnergy en = total_energy(s);
    CHECK(en.dissipated_normal == 0.0);
    CHECK(std::abs(en.dissipated_tangential) < 1e-12);
    CHECK(std::abs(en.residual()) < 2e-4 * std::max(ke_rel, std::abs(en.work_walls)));
  }
}

TEST_CASE("Centrifugal pendulum order: sqrt(r_c/rho) sliding, sqrt(5 r_c/(7 rho)) rolling (T7)",
          "[damper][dem][pendulum]") {
  const double rc = 0.055, rh = 0.008, rpm = 600.0, omega = rpm * 2.0 * kPi / 60.0;
  for (double mu : {0.0, 1.0}) {
    CAPTURE(mu);
    auto spec = demtest::steel_spec(3, rc, rh, 0.02, 0.003, 1, 0.5, mu);
    spec.time_step.steps_per_contact = 15;
    const DamperModel m = compile(spec);
    const auto& c = m.cavities()[0];
    const double rho = rh - c.bead_radius;
    DemState<3> s(m);
    const double phi0 = 0.05;
    s.position[0] = DemVec<3>{{rho * std::cos(phi0), rho * std::sin(phi0), 0.0}};
    // Record zero crossings of the track angle over ~3 periods.
    const double order = mu == 0.0 ? std::sqrt(rc / rho) : std::sqrt(5.0 * rc / (7.0 * rho));
    const double period = 2.0 * kPi / (order * omega);
    std::vector<double> crossings;
    double prev = phi0, t = 0.0;
    const double dt_sample = period / 400.0;
    while (t < 3.3 * period) {
      t += dt_sample;
      REQUIRE(dem_run(m, s, still(rpm), t).ok());
      const double phi = std::atan2(s.position[0][1], s.position[0][0]);
      if ((phi < 0.0) != (prev < 0.0)) {
        crossings.push_back(t - dt_sample * phi / (phi - prev));
      }
      prev = phi;
    }
    REQUIRE(crossings.size() >= 5);
    const double measured =
        2.0 * (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
    // 1 %: finite amplitude (phi0^2/16 ~ 2e-4), the contact overlap in rho (~1e-4) and the
    // tangential spring's compliance in the rolling case.
    CHECK(measured == Approx(period).epsilon(1e-2));
  }
}

TEST_CASE(
    "The largest step the law allows runs, beyond it the run stops with a "
    "SimulationError",
    "[damper][dem][timestep]") {
  // Step at exactly 10 steps per contact for a 0.5 m/s impact: runs, restitution within 5 %.
  {
    auto spec = one_bead(0.5, 0.3, 10.0, 0.5);
    const DamperModel m = compile(spec);
    spec.time_step.dt_s = m.shortest_contact_time() / kMinStepsPerContact;
    const DamperModel m2 = compile(spec);
    const DemState<3> s = bounce(m2, 0.5, 0.0);
    CHECK(s.anomalies.total() == 0);
    CHECK(s.velocity[0][2] / 0.5 == Approx(0.5).margin(0.05));
  }
  // Designed for 0.01 m/s impacts, hit at 20 m/s: ~2 steps per actual contact. The overlap
  // bound stops the run with the cause and the time.
  {
    auto spec = one_bead(0.5, 0.3, 10.0, 0.01);
    const DamperModel m = compile(spec);
    DemState<3> s(m);
    const auto& c = m.cavities()[0];
    s.position[0] = DemVec<3>{{0.0, 0.0, -(0.5 * c.length - c.bead_radius) + 1e-12}};
    s.velocity[0] = DemVec<3>{{0.0, 0.0, -20.0}};
    const Status st = dem_run(m, s, still(), 1e-4);
    CHECK_FALSE(st.ok());
    CHECK(st.cause() == "overlap");
    DemState<3> s2(m);
    s2.position[0] = DemVec<3>{{0.0, 0.0, -(0.5 * c.length - c.bead_radius) + 1e-12}};
    s2.velocity[0] = DemVec<3>{{0.0, 0.0, -20.0}};
    const Status st2 = dem_run(m, s2, still(), 1e-4);
    CHECK_THAT(st2.message(), Contains("stopped at t =") && Contains("overlap beyond the bound"));
    CHECK(st2.time_s() == s2.anomalies.first_time_s);
    CHECK_THROWS_AS(throw_if_error(st2), SimulationError);
  }
  // With policy "count" the same run finishes and reports the count instead.
  {
    auto spec = one_bead(0.5, 0.3, 10.0, 0.01);
    spec.anomalies.stop = false;
    const DamperModel m = compile(spec);
    DemState<3> s(m);
    const auto& c = m.cavities()[0];
    s.position[0] = DemVec<3>{{0.0, 0.0, -(0.5 * c.length - c.bead_radius) + 1e-12}};
    s.velocity[0] = DemVec<3>{{0.0, 0.0, -20.0}};
    CHECK(dem_run(m, s, still(), 1e-4).ok());
    CHECK(s.anomalies.overlap > 0);
    CHECK(s.anomalies.first == DemAnomaly::kOverlap);
  }
}

TEST_CASE("A fill near maximum packing settles at 1500 rpm with no anomaly", "[damper][dem]") {
  // 6 mm hole radius, 12 mm long, 3 mm beads: find the largest count the lattice holds.
  auto spec = demtest::steel_spec(3, 0.06, 0.006, 0.012, 0.003, 1, 0.5, 0.3);
  int n_max = 1;
  for (int n = 1; n < 200; ++n) {
    spec.cavities[0].bead_count = n;
    try {
      (void)compile(spec);
      n_max = n;
    } catch (const ConfigError&) {
      break;
    }
  }
  REQUIRE(n_max > 20);
  spec.cavities[0].bead_count = n_max;
  const DamperModel m = compile(spec);
  DemState<3> s(m);
  DemDriveSpec d = still(1500.0, {0.0, -9.81, 0.0});
  REQUIRE(dem_run(m, s, d, 2e-3).ok());
  CHECK(s.anomalies.total() == 0);
  const DemEnergy en = total_energy(s);
  // The audit residual stays below 1 % of the dissipated energy.
  CHECK(std::abs(en.residual()) < 1e-2 * std::max(en.dissipated(), 1e-12) + 1e-9);
}

namespace dem_threads {

// Steps the six-hole rig damper n times on at most `threads` threads of the shared pool.
template <int D>
DemState<D> run_steps(const DamperModel& m, const DemDriveSpec& drive, int n,
                      std::size_t threads) {
  DemState<D> s(m);
  // Beads thrown at 3 m/s in a fixed pattern: contacts within the first few hundred steps.
  for (std::size_t i = 0; i < s.velocity.size(); ++i) {
    s.velocity[i][0] = (i % 2 == 0 ? 3.0 : -3.0);
    s.velocity[i][1] = (i % 3 == 0 ? 2.0 : -1.0);
  }
  dem_initialize(m, s, drive_motion(drive, 0.0), threads);
  const double h = m.dt();
  for (int k = 1; k <= n; ++k) dem_step(m, s, drive_motion(drive, k * h), h, threads);
  return s;
}

// Bit for bit, as the thread pool promises (== would let -0.0 pass for 0.0).
template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

template <int D>
void check_same(const DemState<D>& a, const DemState<D>& b) {
  bool same = same_bits(a.position, b.position) && same_bits(a.velocity, b.velocity) &&
              same_bits(a.spin, b.spin) && same_bits(a.accel, b.accel) &&
              same_bits(a.hole_force, b.hole_force) && same_bits(a.hole_torque, b.hole_torque) &&
              a.contact_count == b.contact_count;
  CHECK(same);
  bool energy = true;
  for (std::size_t h = 0; h < a.energy.size(); ++h) {
    const auto& x = a.energy[h];
    const auto& y = b.energy[h];
    energy &= x.kinetic == y.kinetic && x.elastic == y.elastic && x.work_walls == y.work_walls &&
              x.work_field == y.work_field && x.dissipated() == y.dissipated();
  }
  CHECK(energy);
  CHECK(a.anomalies.total() == b.anomalies.total());
  CHECK(a.anomalies.first == b.anomalies.first);
  CHECK(a.anomalies.worst_overlap_ratio == b.anomalies.worst_overlap_ratio);
  const auto la = dem_instant_load(a), lb = dem_instant_load(b);
  CHECK(la.torque_n_m == lb.torque_n_m);
  CHECK(la.force_n == lb.force_n);
}

}  // namespace dem_threads

TEST_CASE("DEM holes on the thread pool: bit-identical to one thread, 3D and 2D",
          "[damper][dem][threads]") {
  // Three threads even on a two-core host: more threads than holes' share, tasks interleaved.
  struct Threads {
    Threads() { ThreadPool::set_threads(3); }
    ~Threads() { ThreadPool::set_threads(0); }
  } threads_for_this_test;
  const auto scene =
      load_damper_scene(damprig::test::source_dir() / "configs/dampers/chung_rig.toml");
  {
    const DamperModel m = compile(scene.damper);
    REQUIRE(m.cavities().size() == 6);
    REQUIRE(m.bead_count() >= kDemMinBeadsForThreads);  // the holes go to the pool
    const auto one = dem_threads::run_steps<3>(m, scene.drive, 400, 1);
    const auto many = dem_threads::run_steps<3>(m, scene.drive, 400, 0);
    CHECK(one.steps == 400);
    dem_threads::check_same(one, many);
    // The beads moved and touched: the comparison is not of two untouched lattices.
    CHECK(!dem_threads::same_bits(one.position, DemState<3>(m).position));
    CHECK(one.energy[0].dissipated() > 0.0);
  }
  {
    auto spec = scene.damper;
    spec.dimension = 2;
    // Discs small enough for a 2D bed that goes to the pool (3 mm gives only 150).
    for (auto& c : spec.cavities) c.bead_diameter_m = 0.0007;
    const DamperModel m = compile(spec);
    REQUIRE(m.bead_count() >= kDemMinBeadsForThreads);
    const auto one = dem_threads::run_steps<2>(m, scene.drive, 400, 1);
    const auto many = dem_threads::run_steps<2>(m, scene.drive, 400, 0);
    CHECK(one.energy[0].dissipated() > 0.0);
    dem_threads::check_same(one, many);
  }
}
