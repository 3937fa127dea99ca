// The rig's structure around the mesh: one gearbox body on isolators, shafts in series with
// their bearings, Hertzian ball bearings with clearance, gravity and the sensor on the box.
#include <cmath>
#include <numbers>
#include <vector>

#include <catch2/catch.hpp>
#include <Eigen/Dense>

#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"
#include "damprig/gear/frf.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/gear/simulation.hpp"
#include "damprig/gear/state.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::gear;

namespace structure_test {

SceneSpec chung_scene() { return load_scene_file(test::source_dir() / "configs/scenes/chung2023.toml"); }

// The Chung pair in one gearbox: box, isolators, 25 mm shafts on 120 mm spans, no load and no
// transmission error, so the statics are gravity's alone.
SceneSpec boxed(bool gravity) {
  SceneSpec s = chung_scene();
  s.damper.kind = "none";
  s.gearbox.enabled = true;
  s.gearbox.mass_kg = 30.0;
  s.gearbox.inertia_kg_m2 = 0.9;
  s.gearbox.centre_x_m = 0.06;
  s.gearbox.centre_y_m = -0.04;
  s.gearbox.isolator_stiffness_x_n_per_m = 4e6;
  s.gearbox.isolator_stiffness_y_n_per_m = 6e6;
  s.gearbox.isolator_stiffness_rocking_n_m_per_rad = 2e5;
  s.gearbox.isolator_damping_x_n_s_per_m = 800;
  s.gearbox.isolator_damping_y_n_s_per_m = 900;
  s.gearbox.isolator_damping_rocking_n_m_s_per_rad = 15;
  for (GearSpec* g : {&s.pinion, &s.gear}) {
    g->shaft_diameter_m = 0.025;
    g->bearing_span_m = 0.120;
    g->gear_offset_m = 0.050;
  }
  s.gravity = gravity;
  s.operating.power_w = 0.0;
  s.operating.load_torque_n_m = 0.0;
  s.errors = ErrorSpec{};
  s.mesh.backlash_m = 0.0;
  return s;
}

void use_ball_bearings(SceneSpec& s, int balls, double clearance_m) {
  for (GearSpec* g : {&s.pinion, &s.gear}) {
    g->bearing.law = "ball";
    g->bearing.balls = balls;
    g->bearing.ball_diameter_m = 0.0111;
    g->bearing.pitch_diameter_m = 0.0535;
    g->bearing.contact_stiffness_n_per_m1p5 = 8e9;
    g->bearing.radial_clearance_m = clearance_m;
  }
}

double shaft_compliance(double d, double L, double a, double E) {
  const double I = std::numbers::pi * std::pow(d, 4) / 64.0, b = L - a;
  return a * a * b * b / (3.0 * E * I * L);
}

ShaftSupport ball(int balls, double K, double c) {
  ShaftSupport b;
  b.ball = true;
  b.balls = balls;
  b.hertz_k = K;
  b.clearance = c;
  b.ball_step_cos = std::cos(2 * std::numbers::pi / balls);
  b.ball_step_sin = std::sin(2 * std::numbers::pi / balls);
  return b;
}

}  // namespace structure_test
using namespace structure_test;

TEST_CASE("gearbox statics: gravity deflects each gear by its weight over the series stiffness",
          "[gear][structure]") {
  const SceneSpec s = boxed(true);
  const Model m = compile(s);
  REQUIRE(m.structure == Structure::kGearbox);
  const double g = kStandardGravity, E = s.material.youngs_modulus_pa;
  // By hand: the mesh carries nothing (no load, the driven gear turns freely), so the box
  // takes the whole weight at its isolators and the gears' weights as moments at their seats.
  const double m1 = m.mass[kX1], m2 = m.mass[kX2], mb = s.gearbox.mass_kg;
  const double W = (m1 + m2 + mb) * g;
  const double cx = s.gearbox.centre_x_m, cy = s.gearbox.centre_y_m;
  const double a_w = m.geometry.center_distance_m;
  const double moment = -(0.0 - cx) * m1 * g - (a_w - cx) * m2 * g;
  const double phi = moment / s.gearbox.isolator_stiffness_rocking_n_m_per_rad;
  const double yb = -W / s.gearbox.isolator_stiffness_y_n_per_m;
  const double xb = 0.0;
  CHECK(m.q0[kYb] == Approx(yb).epsilon(1e-10));
  CHECK(m.q0[kPhib] == Approx(phi).epsilon(1e-10));
  CHECK(std::abs(m.q0[kXb] - xb) < 1e-12 * std::abs(yb));
  for (int i = 0; i < 2; ++i) {
    const GearSpec& gs = i == 0 ? s.pinion : s.gear;
    const double k_series =
        1.0 / (1.0 / gs.bearing_stiffness_n_per_m +
               shaft_compliance(0.025, 0.120, 0.050, E));
    const double mass = i == 0 ? m1 : m2;
    const double seat_x = i == 0 ? 0.0 : a_w;
    const double seat_y = yb + phi * (seat_x - cx);
    const double seat_dx = xb - phi * (0.0 - cy);
    const int y = i == 0 ? kY1 : kY2, x = i == 0 ? kX1 : kX2;
    CHECK(m.support[static_cast<std::size_t>(i)].k_linear == Approx(k_series).epsilon(1e-14));
    CHECK(m.q0[y] - seat_y == Approx(-mass * g / k_series).epsilon(1e-9));
    CHECK(std::abs(m.q0[x] - seat_dx) < 1e-9 * mass * g / k_series);
  }
  // A 25 mm shaft on a 120 mm span halves the pinion's 2e8 N/m bearing support.
  CHECK(m.support[0].k_linear < 0.6 * s.pinion.bearing_stiffness_n_per_m);
}

TEST_CASE("gearbox statics: a ball bearing in its clearance drops by c + (F/K)^(2/3)",
          "[gear][structure]") {
  SceneSpec s = boxed(true);
  // Four balls with one at the bottom at t = 0: under a vertical load only that ball is
  // loaded, so the closed form is one Hertz contact after the clearance is taken up.
  use_ball_bearings(s, 4, 13e-6);
  const Model m = compile(s);
  CHECK(m.static_iterations > 1);
  const double g = kStandardGravity, E = s.material.youngs_modulus_pa;
  for (int i = 0; i < 2; ++i) {
    const auto& b = m.support[static_cast<std::size_t>(i)];
    REQUIRE(b.journal);
    // Gear plane at a = 50 of 120 mm: the two bearings seen at the gear add as
    // (wa^5/3 + wb^5/3)^-1.5.
    const double wa = 70.0 / 120.0, wb = 50.0 / 120.0;
    CHECK(b.hertz_k ==
          Approx(8e9 / std::pow(std::pow(wa, 5.0 / 3.0) + std::pow(wb, 5.0 / 3.0), 1.5))
              .epsilon(1e-14));
    CHECK(b.k_shaft == Approx(1.0 / shaft_compliance(0.025, 0.120, 0.050, E)).epsilon(1e-14));
    CHECK(b.journal_mass_kg ==
          Approx(0.5 * 7850 * std::numbers::pi * 0.25 * 0.025 * 0.025 * 0.120).epsilon(1e-14));
    const int c = i == 0 ? kX1 : kX2, j = i == 0 ? kXj1 : kXj2;
    const double Fb = (m.mass[c + 1] + m.mass[j + 1]) * g;  // gear + journal on the bearing
    const double seat_x = i == 0 ? 0.0 : m.geometry.center_distance_m;
    const double seat_y = m.q0[kYb] + m.q0[kPhib] * (seat_x - s.gearbox.centre_x_m);
    const double drop = 13e-6 + std::pow(Fb / b.hertz_k, 2.0 / 3.0);
    CHECK(m.q0[j + 1] - seat_y == Approx(-drop).epsilon(1e-9));
    CHECK(m.q0[c + 1] - m.q0[j + 1] == Approx(-m.mass[c + 1] * g / b.k_shaft).epsilon(1e-9));
  }
}

TEST_CASE("ball bearing law: many balls reach Stribeck's integral, tangent and energy agree",
          "[gear][structure]") {
  // Zero clearance, load along -y: F = K Z d^1.5 (1 / 2 pi) int cos^2.5 over the loaded half,
  // the integral being sqrt(pi) Gamma(7/4) / Gamma(9/4) (Stribeck's 1/4.37).
  const double K = 1e10, d = 5e-6;
  const double J = std::sqrt(std::numbers::pi) * std::tgamma(1.75) / std::tgamma(2.25);
  CHECK(2 * std::numbers::pi / J == Approx(4.37).epsilon(2e-3));
  double prev_err = 1.0;
  for (int Z : {8, 16, 64}) {
    const ShaftSupport b = ball(Z, K, 0.0);
    double fx, fy;
    // Average over the cage angle, then the sum is a quadrature of the integral.
    double mean = 0;
    const int n = 256;
    for (int k = 0; k < n; ++k) {
      ball_bearing_force(b, 0.0, -d, 2 * std::numbers::pi * k / (n * Z), fx, fy);
      mean += fy / n;
    }
    const double closed = -K * Z * std::pow(d, 1.5) * J / (2 * std::numbers::pi);
    const double err = std::abs(mean / closed - 1.0);
    CHECK(err < prev_err);
    prev_err = err;
  }
  CHECK(prev_err < 1e-6);
  // The tangent is the derivative of the force, the force the gradient of the energy, and
  // dV/dpsi the cage's explicit rate, all against central differences.
  const ShaftSupport b = ball(9, K, 3e-6);
  const double dx = 4e-6, dy = -9e-6, psi = 0.3, h = 1e-10;
  double fx, fy, kt[3], dv, e;
  REQUIRE(ball_bearing_force(b, dx, dy, psi, fx, fy, kt, &dv, &e) >= 1);
  double fxp, fyp, fxm, fym, ep, em;
  ball_bearing_force(b, dx + h, dy, psi, fxp, fyp, nullptr, nullptr, &ep);
  ball_bearing_force(b, dx - h, dy, psi, fxm, fym, nullptr, nullptr, &em);
  CHECK((fxp - fxm) / (2 * h) == Approx(kt[0]).epsilon(1e-6));
  CHECK((fyp - fym) / (2 * h) == Approx(kt[1]).epsilon(1e-6));
  CHECK((ep - em) / (2 * h) == Approx(fx).epsilon(1e-6));
  ball_bearing_force(b, dx, dy + h, psi, fxp, fyp, nullptr, nullptr, &ep);
  ball_bearing_force(b, dx, dy - h, psi, fxm, fym, nullptr, nullptr, &em);
  CHECK((fyp - fym) / (2 * h) == Approx(kt[2]).epsilon(1e-6));
  CHECK((ep - em) / (2 * h) == Approx(fy).epsilon(1e-6));
  const double hp = 1e-7;
  ball_bearing_force(b, dx, dy, psi + hp, fxp, fyp, nullptr, nullptr, &ep);
  ball_bearing_force(b, dx, dy, psi - hp, fxm, fym, nullptr, nullptr, &em);
  CHECK((ep - em) / (2 * hp) == Approx(dv).epsilon(1e-6));
  // Inside the clearance nothing is loaded.
  CHECK(ball_bearing_force(b, 1e-6, -1e-6, psi, fx, fy) == 0);
  CHECK(fx == 0.0);
  CHECK(fy == 0.0);
}

TEST_CASE("clearance oscillator: a mass rattling between Hertz contacts keeps its closed-form "
          "period", "[gear][structure]") {
  // A mass free in a gap of 2c with a Hertz ball on each side: the period is the flight across
  // the gap twice plus two contacts of 2.9432 delta_max / v (Hertz 1882), delta_max =
  // (5 m v^2 / (4 K))^(2/5). The contact factor is computed here as 2 int_0^1 (1 - x^2.5)^-1/2.
  const ShaftSupport b = ball(2, 5e9, 20e-6);  // balls at 0 and 180 degrees
  const double mass = 2.0, v0 = 0.05;
  double factor = 0;
  {
    // x = 1 - u^2 removes the end singularity: integrand 2u / sqrt(1 - (1 - u^2)^2.5).
    const int n = 200000;
    for (int k = 0; k < n; ++k) {
      const double u = (k + 0.5) / n;
      factor += 2.0 * 2 * u / std::sqrt(1 - std::pow(1 - u * u, 2.5)) / n;
    }
  }
  CHECK(factor == Approx(2.9432).epsilon(1e-4));
  const double dmax = std::pow(5 * mass * v0 * v0 / (4 * b.hertz_k), 0.4);
  const double period = 2 * (2 * b.clearance / v0) + 2 * factor * dmax / v0;
  // RK4 on x'' = F(x) / m from the centre of the gap.
  double x = 0, v = v0, t = 0;
  const double dt = period / 400000;
  auto acc = [&](double xx) {
    double fx, fy;
    ball_bearing_force(b, xx, 0.0, 0.0, fx, fy);
    return -fx / mass;
  };
  std::vector<double> crossings;
  double x_prev = x;
  while (crossings.size() < 3) {
    const double k1x = v, k1v = acc(x);
    const double k2x = v + 0.5 * dt * k1v, k2v = acc(x + 0.5 * dt * k1x);
    const double k3x = v + 0.5 * dt * k2v, k3v = acc(x + 0.5 * dt * k2x);
    const double k4x = v + dt * k3v, k4v = acc(x + dt * k3x);
    x += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    t += dt;
    if (x_prev < 0 && x >= 0) crossings.push_back(t - dt * x / (x - x_prev));
    x_prev = x;
  }
  CHECK(crossings[2] - crossings[1] == Approx(period).epsilon(1e-6));
}

TEST_CASE("gearbox modes equal an independent eigen-solve of the energy's Hessian",
          "[gear][structure]") {
  SceneSpec s = boxed(true);
  s.mesh.stiffness_model = "constant";  // one stiffness for the modes and the energy
  s.mesh.mean_stiffness_n_per_m = 3.3e8;
  const Model m = compile(s);
  State st = make_state(m);
  std::vector<int> act;
  for (int i = 0; i < kNumDof; ++i)
    if (m.active[static_cast<std::size_t>(i)]) act.push_back(i);
  REQUIRE(act.size() == 9);  // two angles, two gear centres, box x, y, rocking
  for (int i = 0; i < kNumDof; ++i) st.y[static_cast<std::size_t>(kNumDof + i)] = 0.0;
  auto energy = [&](int i, double hi, int j, double hj) {
    State p = st;
    p.y[static_cast<std::size_t>(i)] += hi;
    p.y[static_cast<std::size_t>(j)] += hj;
    return stored_energy(m, p);
  };
  const int n = static_cast<int>(act.size());
  Eigen::MatrixXd K(n, n), M = Eigen::MatrixXd::Zero(n, n);
  for (int a = 0; a < n; ++a) {
    const int i = act[static_cast<std::size_t>(a)];
    const double hi = (i == kTheta1 || i == kTheta2 || i == kPhib) ? 1e-6 : 1e-7;
    M(a, a) = m.mass[static_cast<std::size_t>(i)];
    for (int b2 = 0; b2 < n; ++b2) {
      const int j = act[static_cast<std::size_t>(b2)];
      const double hj = (j == kTheta1 || j == kTheta2 || j == kPhib) ? 1e-6 : 1e-7;
      K(a, b2) = (energy(i, hi, j, hj) - energy(i, hi, j, -hj) - energy(i, -hi, j, hj) +
                  energy(i, -hi, j, -hj)) /
                 (4 * hi * hj);
    }
  }
  K = 0.5 * (K + K.transpose());
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K, M, Eigen::EigenvaluesOnly);
  std::vector<double> f;
  const double lmax = es.eigenvalues().maxCoeff();
  for (int i = 0; i < n; ++i)
    if (es.eigenvalues()(i) > 1e-9 * lmax)
      f.push_back(std::sqrt(es.eigenvalues()(i)) / (2 * std::numbers::pi));
  REQUIRE(f.size() == m.modes.frequencies_hz.size());
  for (std::size_t i = 0; i < f.size(); ++i)
    CHECK(m.modes.frequencies_hz[i] == Approx(f[i]).epsilon(1e-5));
  // The isolated box's rigid-body modes sit far below the gear-on-bearing modes.
  CHECK(m.modes.frequencies_hz.front() < 100.0);
  CHECK(m.modes.frequencies_hz.back() > 1000.0);
}

TEST_CASE("gearbox energy balance closes with ball bearings, clearance, shafts and gravity",
          "[gear][structure]") {
  SceneSpec s = boxed(true);
  use_ball_bearings(s, 9, 5e-6);
  s.operating.profile_rpm = {600.0};
  s.operating.power_w = 300.0;
  s.errors.te_amplitudes_m = {3e-6, 1e-6};
  s.errors.te_phases_rad = {0.0, 0.5};
  s.errors.gear_eccentricity_m = 5e-6;
  s.mesh.backlash_m = 0.1e-3;
  s.run.settle_s = 0.0;
  s.run.duration_s = 0.3;
  s.sensor.noise_rms_m_per_s2 = 0.0;
  const Model m = compile(s);
  const SimulationResult r = simulate(m);
  REQUIRE(r.status.ok());
  // Every part's work is booked: the cage's rolling balls as excitation, like the mesh's
  // varying stiffness. RK4 at this step leaves a residual far below the dissipation.
  CHECK(r.energy.relative_residual() < 2e-3);
  CHECK(r.energy.dissipated > 0.0);
  double rms = 0;
  const auto x = r.acceleration.channel(0);
  for (double v : x) rms += v * v;
  rms = std::sqrt(rms / static_cast<double>(x.size()));
  CHECK(rms > 0.01);
  CHECK(std::isfinite(rms));
}

TEST_CASE("gearbox sensor: rocking and gravity's tilt reach a point off the centre",
          "[gear][structure]") {
  // Linear bearings, no backlash: gravity only moves the equilibrium, so runs with and without
  // it differ by the tilt term g (phi - phi0) on the horizontal axis alone.
  auto run = [](bool gravity, double dy) {
    SceneSpec s = boxed(gravity);
    s.operating.power_w = 300.0;
    s.errors.te_amplitudes_m = {3e-6, 1e-6};
    s.errors.pinion_eccentricity_m = 5e-6;
    s.run.settle_s = 0.05;
    s.run.duration_s = 0.2;
    s.sensor.noise_rms_m_per_s2 = 0.0;
    s.gearbox.points.push_back({"p", {s.gearbox.centre_x_m, s.gearbox.centre_y_m + dy}});
    s.sensor.point = "p";
    const Model m = compile(s);
    SimulationResult r = simulate(m);
    REQUIRE(r.status.ok());
    return r.acceleration;
  };
  const SignalBlock c = run(true, 0.0), p = run(true, 0.1), q = run(true, 0.2);
  const SignalBlock c0 = run(false, 0.0);
  const int ix = c.find_axis('x'), iy = c.find_axis('y');
  const auto n = c.n_samples();
  double rock = 0, lin = 0, vert = 0, tilt = 0, grav_y = 0, scale = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double xc = c.channel(static_cast<std::size_t>(ix))[k];
    const double xp = p.channel(static_cast<std::size_t>(ix))[k];
    const double xq = q.channel(static_cast<std::size_t>(ix))[k];
    scale = std::max(scale, std::abs(xc));
    rock = std::max(rock, std::abs(xp - xc));
    // Rigid rocking: the horizontal reading is linear in the height of the point.
    lin = std::max(lin, std::abs((xq - xc) - 2 * (xp - xc)));
    // Points above one another share the vertical reading.
    vert = std::max(vert, std::abs(q.channel(static_cast<std::size_t>(iy))[k] -
                                   c.channel(static_cast<std::size_t>(iy))[k]));
    tilt = std::max(tilt, std::abs(xc - c0.channel(static_cast<std::size_t>(ix))[k]));
    grav_y = std::max(grav_y, std::abs(c.channel(static_cast<std::size_t>(iy))[k] -
                                       c0.channel(static_cast<std::size_t>(iy))[k]));
  }
  CHECK(rock > 1e-3 * scale);  // the box rocks, and the reading shows it
  CHECK(lin < 1e-9 * scale);
  CHECK(vert < 1e-9 * scale);
  CHECK(tilt > 1e-8 * scale);  // gravity's tilt is there, and small
  CHECK(tilt < 0.05 * scale);
  CHECK(grav_y < 1e-8 * scale);
}

TEST_CASE("gearbox scene keys: bad values name the file, key and range", "[gear][structure]") {
  const std::string base = R"(
[pinion]
teeth = 31
face_width_mm = 35
[gear]
teeth = 37
face_width_mm = 30
[mesh]
module_mm = 5
[operating]
rpm = 600
)";
  auto load = [&](const std::string& extra) {
    return load_scene(parse_config(base + extra, "box.toml"));
  };
  auto message = [&](const std::string& extra) {
    try {
      (void)compile(load(extra));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string gearbox = R"(
[gearbox]
mass_kg = 30
inertia_kg_m2 = 0.9
isolator_stiffness_x_n_per_m = 4e6
isolator_stiffness_y_n_per_m = 6e6
isolator_stiffness_rocking_n_m_per_rad = 2e5
)";
  CHECK_NOTHROW(compile(load(gearbox)));
  using Catch::Matchers::Contains;
  CHECK_THAT(message(gearbox + "[housing]\nmass_kg = 4\n"), Contains("box.toml") &&
                                                                Contains("not both"));
  CHECK_THROWS_WITH(
      load_scene(parse_config(
          std::string(base).replace(base.find("face_width_mm = 35"), 18,
                                    "face_width_mm = 35\nbearing_law = \"ball\"\nbearing_balls = "
                                    "9\nbearing_ball_diameter_mm = 11\nbearing_pitch_diameter_mm "
                                    "= 53\nbearing_contact_stiffness_n_per_m1p5 = 8e9\n"
                                    "bearing_radial_clearance_um = -2"),
          "box.toml")),
      Contains("box.toml") && Contains("pinion.bearing_radial_clearance_um") && Contains("0"));
  CHECK_THROWS_WITH(
      load_scene(parse_config(
          std::string(base).replace(base.find("face_width_mm = 35"), 18,
                                    "face_width_mm = 35\nshaft_diameter_mm = 25\n"
                                    "bearing_span_mm = 30"),
          "box.toml")),
      Contains("pinion.bearing_span_mm") && Contains("face_width_mm = 35"));
  CHECK_THAT(message(gearbox + "[sensor]\npoint = \"lid\"\n"),
             Contains("sensor.point") && Contains("input_seat, output_seat"));
  CHECK_THAT(message("[sensor]\npoint = \"lid\"\n"), Contains("sensor.point"));
  CHECK_THROWS_WITH(load_scene(parse_config(std::string(base).replace(
                                                base.find("module_mm = 5"), 13,
                                                "module_mm = 5\ntooth_friction = 0.9"),
                                            "box.toml")),
                    Contains("box.toml") && Contains("mesh.tooth_friction") && Contains("0.5"));
}

TEST_CASE("bolted control: the beads' mass as an annulus on each gear, holes empty",
          "[gear][structure]") {
  SceneSpec s = chung_scene();
  s.damper.kind = "none";
  const Model bare = compile(s);
  s.damper.kind = "bolted_mass";
  const Model bolted = compile(s);
  s.damper.kind = "equivalent_mass";
  const Model locked = compile(s);
  for (const auto& c : s.damper.cavities) {
    const double pi = std::numbers::pi;
    const double m = c.count * s.damper.fill_ratio * pi * c.hole_radius_m * c.hole_radius_m *
                     c.hole_depth_m * s.damper.bead_density_kg_per_m3;
    const double ri = c.pitch_radius_m - c.hole_radius_m, ro = c.pitch_radius_m + c.hole_radius_m;
    const int th = c.body == "pinion" ? kTheta1 : kTheta2;
    const int x = c.body == "pinion" ? kX1 : kX2;
    CHECK(bolted.mass[x] - bare.mass[x] == Approx(m).epsilon(1e-12));
    CHECK(bolted.mass[th] - bare.mass[th] == Approx(0.5 * m * (ri * ri + ro * ro)).epsilon(1e-12));
    // Same mass as the locked beads, more inertia by m R_h^2 / 2.
    CHECK(bolted.mass[x] == Approx(locked.mass[x]).epsilon(1e-14));
    CHECK(bolted.mass[th] - locked.mass[th] ==
          Approx(0.5 * m * c.hole_radius_m * c.hole_radius_m).epsilon(1e-9));
  }
  s.damper.kind = "bolted_mass";
  s.damper.ring_inner_radius_m = 0.07;
  s.damper.ring_outer_radius_m = 0.06;
  CHECK_THROWS_WITH(compile(s), Catch::Matchers::Contains("damper.ring_outer_radius_mm"));
}

TEST_CASE("tooth friction: its loss is mu W omega1 (1 + rb1/rb2) times the mean distance of the "
          "pairs from the pitch point, and the energy audit still closes",
          "[gear][structure]") {
  // A constant mesh stiffness and no transmission error keep the rigid-body sliding of each
  // pair exact: v_s = omega1 (1 + rb1/rb2) (rho_pitch - rho1), zero at the pitch point.
  SceneSpec s = boxed(false);
  s.mesh.stiffness_model = "constant";
  s.mesh.mean_stiffness_n_per_m = 4e8;
  s.operating.profile_rpm = {600.0};
  s.operating.power_w = 400.0;
  s.run.settle_s = 0.0;
  s.run.duration_s = 0.2;
  s.sensor.noise_rms_m_per_s2 = 0.0;
  const SimulationResult bare = simulate(compile(s));
  s.mesh.tooth_friction = 0.06;
  const Model m = compile(s);
  const SimulationResult r = simulate(m);
  REQUIRE(bare.status.ok());
  REQUIRE(r.status.ok());
  CHECK(r.energy.relative_residual() < 2e-3);

  const auto& g = m.geometry;
  const double rho_pitch = g.rb1 * std::tan(g.working_pressure_angle_rad);
  double mean_distance = 0.0;
  constexpr int kU = 20000;
  for (int i = 0; i < kU; ++i) {
    const double u = (i + 0.5) / kU;
    double sum = 0.0;
    int n = 0;
    for (int j = 0; g.path_start_m + (u + j) * g.base_pitch_m <= g.path_end_m; ++j, ++n) {
      sum += std::abs(rho_pitch - (g.path_start_m + (u + j) * g.base_pitch_m));
    }
    mean_distance += sum / n / kU;
  }
  const double w1 = 600.0 * 2.0 * std::numbers::pi / 60.0, w2 = w1 * g.rb1 / g.rb2;
  const double W = (400.0 / w2) / g.rb2;
  const double expected = 0.06 * W * w1 * (1.0 + g.rb1 / g.rb2) * mean_distance;
  const double T = s.run.duration_s;
  const double measured = (r.energy.dissipated - bare.energy.dissipated) / T;
  INFO("friction loss expected " << expected << " W, measured " << measured << " W");
  CHECK(measured == Approx(expected).epsilon(0.01));
  // The motor pays for it: the input work rises by the same amount.
  CHECK((r.energy.input_work - bare.energy.input_work) / T == Approx(expected).epsilon(0.03));
}

TEST_CASE("linearised FRF at the sensor equals one built from the energy's Hessian and the "
          "forces' velocity Jacobian",
          "[gear][structure]") {
  SceneSpec s = boxed(true);
  s.mesh.stiffness_model = "constant";
  s.mesh.mean_stiffness_n_per_m = 3.3e8;
  s.sensor.point = "output_seat";
  const Model m = compile(s);
  State st = make_state(m);
  for (int i = 0; i < kNumDof; ++i) st.y[static_cast<std::size_t>(kNumDof + i)] = 0.0;
  std::vector<int> act;
  for (int i = 0; i < kNumDof; ++i)
    if (m.active[static_cast<std::size_t>(i)]) act.push_back(i);
  const int n = static_cast<int>(act.size());
  auto step_of = [](int i) { return (i == kTheta1 || i == kTheta2 || i == kPhib) ? 1e-6 : 1e-7; };
  auto energy = [&](int i, double hi, int j, double hj) {
    State p = st;
    p.y[static_cast<std::size_t>(i)] += hi;
    p.y[static_cast<std::size_t>(j)] += hj;
    return stored_energy(m, p);
  };
  // C from the accelerations' response to each velocity, the contact mode frozen.
  auto accel = [&](int j, double h) {
    State p = st;
    p.y[static_cast<std::size_t>(kNumDof + j)] += h;
    std::array<double, kStateSize> dy{};
    derivatives(m, p, p.t, p.y.data(), &p.mode, dy.data(), nullptr);
    return dy;
  };
  Eigen::MatrixXd K(n, n), C(n, n), M = Eigen::MatrixXd::Zero(n, n);
  for (int a = 0; a < n; ++a) {
    const int i = act[static_cast<std::size_t>(a)];
    M(a, a) = m.mass[static_cast<std::size_t>(i)];
    for (int c = 0; c < n; ++c) {
      const int j = act[static_cast<std::size_t>(c)];
      const double hi = step_of(i), hj = step_of(j);
      K(a, c) = (energy(i, hi, j, hj) - energy(i, hi, j, -hj) - energy(i, -hi, j, hj) +
                 energy(i, -hi, j, -hj)) /
                (4 * hi * hj);
    }
  }
  for (int c = 0; c < n; ++c) {
    const int j = act[static_cast<std::size_t>(c)];
    const auto up = accel(j, 1e-3), down = accel(j, -1e-3);
    for (int a = 0; a < n; ++a) {
      const auto i = static_cast<std::size_t>(kNumDof + act[static_cast<std::size_t>(a)]);
      C(a, c) = -M(a, a) * (up[i] - down[i]) / 2e-3;
    }
  }
  K = 0.5 * (K + K.transpose());
  // A unit vertical force at the output seat does virtual work through the box's motion.
  const double rx = m.sensor_x - m.box_cx;
  Eigen::VectorXcd b = Eigen::VectorXcd::Zero(n);
  for (int a = 0; a < n; ++a) {
    if (act[static_cast<std::size_t>(a)] == kYb) b(a) = 1.0;
    if (act[static_cast<std::size_t>(a)] == kPhib) b(a) = rx;
  }
  std::vector<double> f;
  for (double x = 5.0; x < 2500.0; x *= 1.07) f.push_back(x);
  for (double mode : m.modes.frequencies_hz) f.push_back(mode);  // on every resonance too
  const auto h = sensor_frf(m, 1, f);
  double err = 0.0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    const double w = 2 * std::numbers::pi * f[k];
    Eigen::MatrixXcd D = K.cast<std::complex<double>>() +
                         std::complex<double>(0, w) * C.cast<std::complex<double>>();
    D -= (w * w * M).cast<std::complex<double>>();
    const std::complex<double> ref = -w * w * b.dot(D.partialPivLu().solve(b));
    err = std::max(err, std::abs(h[k] - ref) / std::abs(ref));
  }
  INFO("worst relative difference " << err);
  CHECK(err < 1e-7);
  // No response at rest: the FRF has no value at 0 Hz.
  CHECK(std::isnan(sensor_frf(m, 1, std::vector<double>{0.0})[0].real()));
}
