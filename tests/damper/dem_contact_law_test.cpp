// Single-contact invariants of the contact laws, integrated with the DEM's own scheme
// (velocity Verlet, force at the half-step velocity) in one dimension.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "damprig/damper/dem_contact_law.hpp"
#include "damprig/damper/dem_damper_model.hpp"
#include "dem_test_support.hpp"

using namespace damprig::damper;

namespace {

struct Impact {
  double restitution = 0.0;
  double contact_time = 0.0;
  double max_overlap = 0.0;
  double peak_force = 0.0;
};

// Head-on impact of an effective mass m* at speed v0 onto the contact, h = t_c / steps.
Impact impact(const ContactPairCoefficients& c, double v0, double steps) {
  const double tc = c.hertz ? hertz_contact_time(c.m_eff, c.r_eff, c.e_star, v0) : c.contact_time_s;
  const double h = tc / steps;
  double delta = 0.0, v = v0, a = 0.0, t = 0.0;
  Impact out;
  for (int k = 0; k < 100 * static_cast<int>(steps); ++k) {
    const double vh = v + 0.5 * h * a;
    delta += h * vh;
    t += h;
    if (delta <= 0.0) {
      // Linear interpolation of the exit time within the step.
      out.contact_time = t - h * (-delta) / (h * std::abs(vh));
      out.restitution = -vh / v0;
      return out;
    }
    const NormalForce f = normal_force(c, delta, vh);
    out.max_overlap = std::max(out.max_overlap, delta);
    out.peak_force = std::max(out.peak_force, f.force);
    a = -f.force / c.m_eff;
    v = vh + 0.5 * h * a;
  }
  return out;
}

ContactPairCoefficients wall_pair(const DamperSpec& spec) {
  return compile(spec).pairs()[2];  // bead on a flat end wall: R* = R_b, m* = m_b
}

DamperSpec t1_spec(double e) { return demtest::steel_spec(3, 0.0, 0.01, 0.02, 0.003, 1, e, 0.0); }

}  // namespace

TEST_CASE("Hertz elastic impact matches the closed-form overlap, force and duration (T1)",
          "[damper][contact]") {
  // Steel bead R = 1.5 mm on a steel wall at 0.5 m/s: 2.023 um, 17.144 N, 11.91 us.
  auto c = wall_pair(t1_spec(1.0));
  REQUIRE(c.hertz);
  CHECK(hertz_max_overlap(c.m_eff, c.r_eff, c.e_star, 0.5) == Approx(2.0229e-6).epsilon(1e-4));
  CHECK(hertz_peak_force(c.m_eff, c.r_eff, c.e_star, 0.5) == Approx(17.1436).epsilon(1e-4));
  CHECK(hertz_contact_time(c.m_eff, c.r_eff, c.e_star, 0.5) == Approx(11.908e-6).epsilon(1e-4));
  const Impact r = impact(c, 0.5, 2000.0);
  // 2000 steps per contact: discretisation errors of the peak values are below 1e-5 and of
  // the interpolated exit time below 1e-4 of t_c.
  CHECK(r.max_overlap == Approx(2.0229e-6).epsilon(1e-4));
  CHECK(r.peak_force == Approx(17.1436).epsilon(1e-4));
  CHECK(r.contact_time == Approx(11.908e-6).epsilon(2e-4));
  CHECK(r.restitution == Approx(1.0).margin(1e-6));
  // At 20 steps per contact the elastic rebound is within 1e-4 (measured 8.3e-5 with this
  // scheme; model research quotes 2.3e-5 for its own exit bookkeeping).
  CHECK(std::abs(impact(c, 0.5, 20.0).restitution - 1.0) < 1e-4);
}

TEST_CASE("Chung-Ooi Test 1: two glass spheres at +-10 m/s (T1b)", "[damper][contact]") {
  ContactPairCoefficients c;
  const double e_glass = 48e9, nu = 0.2, rho = 2800.0, r = 0.01;
  const double m = rho * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  c.e_star = 1.0 / (2.0 * (1.0 - nu * nu) / e_glass);
  c.r_eff = r / 2.0;
  c.m_eff = m / 2.0;
  const Impact out = impact(c, 20.0, 2000.0);
  // Published: 274.1 um, 10.70 kN, 40.34 us (rounded to 4 digits, hence 2e-3).
  CHECK(out.max_overlap == Approx(274.1e-6).epsilon(2e-3));
  CHECK(out.peak_force == Approx(10.70e3).epsilon(2e-3));
  CHECK(out.contact_time == Approx(40.34e-6).epsilon(2e-3));
}

TEST_CASE("Restitution in equals restitution out with tension allowed (T2, T2d)",
          "[damper][contact]") {
  for (double e : {0.01, 0.05, 0.2, 0.5, 0.9, 1.0}) {
    CAPTURE(e);
    auto hertz = wall_pair(t1_spec(e));
    auto lin_spec = t1_spec(e);
    lin_spec.law = LinearSpringDashpotParams{2e-5, 2.0 / 7.0};
    auto lin = wall_pair(lin_spec);
    for (double v : {0.05, 0.5, 2.0}) {
      CAPTURE(v);
      // 1000 steps per contact: damping at the half-step velocity (LIGGGHTS nve/sphere)
      // makes damped contacts first order in h; measured errors are below 3.5e-4 for both
      // laws at this resolution, so 1e-3.
      CHECK(impact(hertz, v, 1000.0).restitution == Approx(e).margin(1e-3));
      const Impact l = impact(lin, v, 1000.0);
      CHECK(l.restitution == Approx(e).margin(1e-3));
      // The linear law's duration is exactly t_c = 2e-5 s (first-order lag: < 0.3 %).
      CHECK(l.contact_time == Approx(2e-5).epsilon(5e-3));
    }
  }
}

TEST_CASE("Clamped force: restitution follows the e_clamp table, velocity-independent (T2b)",
          "[damper][contact]") {
  const double e_in[] = {0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 0.95};
  const double e_out[] = {0.2137, 0.2527, 0.3249, 0.3971, 0.5503, 0.7182, 0.9020, 0.9505};
  for (int k = 0; k < 8; ++k) {
    CAPTURE(e_in[k]);
    // The analytic e_clamp(zeta = |beta|) reproduces the table to its 4 digits.
    CHECK(clamped_restitution(-restitution_beta(e_in[k])) == Approx(e_out[k]).margin(1e-4));
    auto s = t1_spec(e_in[k]);
    s.contact_end = ContactEnd::kClamped;
    auto hertz = wall_pair(s);
    s.law = LinearSpringDashpotParams{2e-5, 2.0 / 7.0};
    auto lin = wall_pair(s);
    for (double v : {0.05, 2.0}) {
      // Same 1000-step discretisation bound as the tension-allowed case.
      CHECK(impact(hertz, v, 1000.0).restitution == Approx(e_out[k]).margin(1e-3));
      CHECK(impact(lin, v, 1000.0).restitution == Approx(e_out[k]).margin(1e-3));
    }
  }
  // Critical damping floor e^-2.
  CHECK(clamped_restitution(1.0) == Approx(std::exp(-2.0)).epsilon(1e-12));
}

TEST_CASE("Thornton damping restores the input restitution with clamping (T2c)",
          "[damper][contact]") {
  for (double e : {0.05, 0.2, 0.5, 0.9, 1.0}) {
    CAPTURE(e);
    auto s = t1_spec(e);
    s.contact_end = ContactEnd::kClampedThornton;
    auto c = wall_pair(s);
    // Thornton's fit is quoted at +-0.003; add 1e-3 for the 1000-step discretisation.
    CHECK(impact(c, 0.5, 1000.0).restitution == Approx(e).margin(4e-3));
  }
}

TEST_CASE("Coarse steps: restitution error at 20 and 50 steps per contact", "[damper][contact]") {
  // The errors shrink with the step and stay below the model-research figures for the same
  // scheme (8.8e-3 at 20 steps, 3.7e-3 at 50 for e = 0.2 and e = 0.5).
  for (double e : {0.2, 0.5}) {
    CAPTURE(e);
    auto c = wall_pair(t1_spec(e));
    const double err20 = std::abs(impact(c, 0.5, 20.0).restitution - e);
    const double err50 = std::abs(impact(c, 0.5, 50.0).restitution - e);
    const double err200 = std::abs(impact(c, 0.5, 200.0).restitution - e);
    CHECK(err20 < 8.8e-3);
    CHECK(err50 < 3.7e-3);
    CHECK(err200 < err50);
  }
}

TEST_CASE("Tangential spring caps at mu |F_n| and resets", "[damper][contact]") {
  ContactPairCoefficients c;
  c.friction = 0.5;
  DemVec<3> n{{0.0, 0.0, 1.0}};
  DemVec<3> xi{{0.0, 0.0, 0.0}};
  bool sliding = false;
  const double k_t = 1e6, fn = 10.0;
  // Small slip: elastic, F = -k_t xi.
  auto f = tangential_force<3>(c, n, DemVec<3>{{1e-3, 0.0, 0.0}}, k_t, 0.0, fn, 1e-3, xi, sliding);
  CHECK_FALSE(sliding);
  CHECK(f[0] == Approx(-1.0));
  // Large slip: capped at mu F_n = 5 N, spring reset to F/k_t.
  f = tangential_force<3>(c, n, DemVec<3>{{1.0, 0.0, 0.0}}, k_t, 0.0, fn, 1e-3, xi, sliding);
  CHECK(sliding);
  CHECK(f[0] == Approx(-5.0));
  CHECK(xi[0] == Approx(5e-6));
  // A normal component of the history is projected out.
  xi = DemVec<3>{{0.0, 0.0, 1e-6}};
  f = tangential_force<3>(c, n, DemVec<3>{}, k_t, 0.0, fn, 1e-3, xi, sliding);
  CHECK(f[2] == 0.0);
}
