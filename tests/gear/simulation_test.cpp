#include "damprig/gear/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"
#include "test_support.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig;
using namespace damprig::gear;

namespace {

// Torsional-only pair driven by a balanced torque (free rigid-body mode), so the relative
// coordinate delta obeys the SDOF equation m_e delta'' + c delta' + k f(delta) = F_m exactly.
SceneSpec sdof_scene(double rpm) {
  SceneSpec s;
  s.name = "sdof";
  s.lateral = false;
  s.drive.kind = "torque";
  s.mesh.stiffness_model = "constant";
  s.mesh.mean_stiffness_n_per_m = 5.965e8;
  s.mesh.damping_ratio = 0.0;
  s.mesh.phase = "nominal";
  s.operating.profile_rpm = {rpm};
  s.operating.load_torque_n_m = 0.0;
  s.numerics.integrator = "dp45";
  s.numerics.relative_tolerance = 1e-11;
  s.numerics.absolute_tolerance = 1e-17;
  s.run.settle_s = 0.0;
  return s;
}

// Re-derives the cached parts of a state after a test edits its vector.
void refresh(const Model& m, State& s) {
  s.mode = live_mode(m, s.t, s.y.data());
  derivatives(m, s, s.t, s.y.data(), nullptr, s.dy.data(), &s.mesh);
  s.stored_energy0 = stored_energy(m, s);
}

double delta_of(const Model& m, const State& s) {
  return m.rb1 * s.y[kTheta1] - m.rb2 * s.y[kTheta2];
}
double delta_rate_of(const Model& m, const State& s) {
  return m.rb1 * s.y[kNumDof + kTheta1] - m.rb2 * s.y[kNumDof + kTheta2];
}

// Spectral radius of the one-mesh-period monodromy matrix of the delta equation, from two
// runs of the model itself. The output grid is set to 8 samples per mesh period so that
// the period ends exactly on a grid point.
double monodromy_radius(SceneSpec s, double omega_ratio) {
  const Model probe = compile(s);
  const double wn = std::sqrt(probe.stiffness.mean() / probe.effective_mass);
  const double f_mesh = omega_ratio * wn / (2 * kPi);
  s.operating.profile_rpm = {f_mesh / s.pinion.teeth * 60.0};
  s.sensor.sample_rate_hz = 8 * f_mesh;
  s.sensor.anti_alias_cutoff_hz = f_mesh;
  const Model m = compile(s);
  const auto n = static_cast<int>(std::llround(m.grid_rate_hz / f_mesh));
  double M[2][2];
  for (int col = 0; col < 2; ++col) {
    State st = make_state(m);
    const double d0 = col == 0 ? 1e-6 : 0.0, v0 = col == 0 ? 0.0 : 1e-6 * wn;
    st.y[kTheta1] += d0 / m.rb1;
    st.y[kNumDof + kTheta1] += v0 / m.rb1;
    refresh(m, st);
    for (int i = 0; i < n; ++i) step(m, st);
    M[0][col] = delta_of(m, st) / 1e-6;
    M[1][col] = delta_rate_of(m, st) / (1e-6 * wn);
  }
  const double tr = M[0][0] + M[1][1], det = M[0][0] * M[1][1] - M[0][1] * M[1][0];
  const double disc = 0.25 * tr * tr - det;
  if (disc >= 0)
    return std::max(std::abs(0.5 * tr + std::sqrt(disc)), std::abs(0.5 * tr - std::sqrt(disc)));
  return std::sqrt(det);
}

SceneSpec meissner_scene(double zeta) {
  SceneSpec s = sdof_scene(600);
  s.mesh.stiffness_model = "rectangular";
  s.mesh.single_pair_stiffness_n_per_m = 4e8;
  s.mesh.double_pair_stiffness_n_per_m = 8e8;
  s.mesh.double_pair_fraction = 0.6794;
  s.mesh.damping_ratio = zeta;
  return s;
}

SceneSpec chung_short() {
  SceneSpec s = load_scene_file(test::source_dir() / "configs/scenes/chung2023.toml");
  s.run.duration_s = 0.05;
  s.run.settle_s = 0.02;
  s.sensor.noise_rms_m_per_s2 = 0.0;
  return s;
}

}  // namespace

TEST_CASE("simulator T8: SDOF natural frequency, log decrement, static deflection", "[gear]") {
  SceneSpec s = sdof_scene(600);
  s.mesh.damping_ratio = 0.02;
  s.operating.load_torque_n_m = 20.0;
  s.numerics.integrator = "rk4";
  s.numerics.steps_per_shortest_period = 200;
  const Model m = compile(s);
  const double k = m.stiffness.mean();
  const double wn = std::sqrt(k / m.effective_mass);
  // Static deflection F_m / k with F_m = T_load / rb2.
  const double F = 20.0 / m.rb2;
  State st = make_state(m);
  CHECK(delta_of(m, st) == Approx(F / k).epsilon(1e-9));
  // Released from 1 um above equilibrium: zero crossings and peaks of the free decay.
  st.y[kTheta1] += 1e-6 / m.rb1;
  refresh(m, st);
  std::vector<double> crossings, peaks;
  double prev = delta_of(m, st) - F / k, prev_t = 0, prev2 = prev;
  for (int i = 0; i < 40000 && crossings.size() < 21; ++i) {
    step(m, st);
    const double x = delta_of(m, st) - F / k;
    if (prev < 0 && x >= 0) crossings.push_back(prev_t + (st.t - prev_t) * (-prev) / (x - prev));
    if (prev > prev2 && prev > x && prev > 0) peaks.push_back(prev);
    prev2 = prev;
    prev = x;
    prev_t = st.t;
  }
  REQUIRE(crossings.size() >= 21);
  const double period = (crossings[20] - crossings[0]) / 20;
  const double zeta = 0.02, wd = wn * std::sqrt(1 - zeta * zeta);
  // 200 steps per period and linear interpolation of crossings: period error well below 1e-5.
  CHECK(period == Approx(2 * kPi / wd).epsilon(1e-5));
  CHECK(1.0 / (2 * kPi / wn) == Approx(3197.0).epsilon(2e-3));  // model.md T8: 3197 Hz
  REQUIRE(peaks.size() >= 6);
  const double logdec = std::log(peaks[0] / peaks[5]) / 5;
  // Peaks are grid samples 1/200 period apart: peak error (pi/200)^2/2 ~ 1e-4 relative.
  CHECK(logdec == Approx(2 * kPi * zeta / std::sqrt(1 - zeta * zeta)).epsilon(5e-3));
}

TEST_CASE("simulator T9: Meissner instability bands of the rectangular wave", "[gear]") {
  // model.md T9 (grid 1e-4): zeta = 0 unstable in [1.8433, 2.1550], [0.9376, 1.0460];
  // zeta = 0.05 in [1.8766, 2.1166], [0.9685, 1.0125]; zeta = 0.1: none. Points 0.003 inside
  // and outside the edges, where rho - 1 is still ~1e-2, far above the integration error.
  CHECK(monodromy_radius(meissner_scene(0.0), 1.8463) > 1.0 + 1e-3);
  CHECK(monodromy_radius(meissner_scene(0.0), 1.8403) <= 1.0 + 1e-6);
  CHECK(monodromy_radius(meissner_scene(0.0), 2.1520) > 1.0 + 1e-3);
  CHECK(monodromy_radius(meissner_scene(0.0), 2.1580) <= 1.0 + 1e-6);
  CHECK(monodromy_radius(meissner_scene(0.0), 1.0000) > 1.0 + 1e-3);
  CHECK(monodromy_radius(meissner_scene(0.05), 2.0000) > 1.0);
  CHECK(monodromy_radius(meissner_scene(0.05), 1.8700) < 1.0);
  CHECK(monodromy_radius(meissner_scene(0.05), 0.9900) > 1.0);
  CHECK(monodromy_radius(meissner_scene(0.05), 1.0200) < 1.0);
  for (double r : {0.65, 1.0, 2.0}) CHECK(monodromy_radius(meissner_scene(0.1), r) < 1.0);
}

TEST_CASE("simulator T9b: principal parametric tongue of sinusoidal stiffness", "[gear]") {
  const double eps = 0.2, zeta = 0.02;
  SceneSpec s = sdof_scene(600);
  s.mesh.stiffness_model = "sinusoidal";
  s.mesh.mean_stiffness_n_per_m = 5.965e8;
  s.mesh.stiffness_variation = eps;
  s.mesh.damping_ratio = zeta;
  // Tongue 2 [1 +- sqrt(eps^2/16 - zeta^2)] = [1.908, 2.092] to first order in eps.
  const double rho_mid = monodromy_radius(s, 2.0);
  CHECK(rho_mid > 1.0);
  CHECK(monodromy_radius(s, 1.80) < 1.0);
  CHECK(monodromy_radius(s, 2.20) < 1.0);
  // Growth rate at the centre: omega_n (eps/4 - zeta) per unit time; one mesh period is
  // pi/omega_n, so ln rho = pi (eps/4 - zeta) = 0.0942. First-order theory: O(eps^2) ~ 10 %.
  CHECK(std::log(rho_mid) == Approx(kPi * (eps / 4 - zeta)).epsilon(0.1));
}

TEST_CASE("simulator T10: clearance-oscillator period with event location", "[gear]") {
  SceneSpec s = sdof_scene(600);
  s.mesh.mean_stiffness_n_per_m = 5e7;
  s.mesh.backlash_m = 2e-5;  // half gap b = 10 um
  const Model m = compile(s);
  const double b = 1e-5, A = 2.5e-5;
  const double wn = std::sqrt(m.stiffness.mean() / m.effective_mass);
  State st = make_state(m);
  st.y[kTheta1] += (A - delta_of(m, st)) / m.rb1;
  refresh(m, st);
  REQUIRE(st.mode.contact == 1);
  std::vector<double> events;
  std::int64_t seen = 0;
  while (events.size() < 9) {
    step(m, st);
    REQUIRE(st.anomaly == Anomaly::kNone);
    REQUIRE(st.contact_events - seen <= 1);  // at most one event per grid interval here
    if (st.contact_events != seen) {
      seen = st.contact_events;
      events.push_back(st.last_contact_event_t);
    }
  }
  const double expected = 2 * kPi / wn + 4 * b / (wn * (A - b));
  // model.md T10: relative error <= 1e-8 with DP45 + events.
  CHECK(events[4] - events[0] == Approx(expected).epsilon(1e-8));
  CHECK(events[8] - events[4] == Approx(expected).epsilon(1e-8));
  CHECK(st.back_contacts >= 2);
}

TEST_CASE("simulator T12: Oh-Grosh-Barber energy identity for stepped stiffness", "[gear]") {
  SceneSpec s = meissner_scene(0.0);
  const Model probe = compile(s);
  const double wn = std::sqrt(probe.stiffness.mean() / probe.effective_mass);
  s.operating.profile_rpm = {1.5 * wn / (2 * kPi) / s.pinion.teeth * 60.0};  // stable, 1.5 w_n
  const Model m = compile(s);
  State st = make_state(m);
  st.y[kTheta1] += 1e-6 / m.rb1;
  refresh(m, st);
  const double e_vib0 = 0.5 * m.stiffness.eval(st.mode.segment, 0.0).k * 1e-12;
  for (int i = 0; i < 400; ++i) step(m, st);
  const EnergyBalance e = energy_balance(m, st);
  REQUIRE(st.stiffness_switches > 20);
  // Without damping or load, E(t) - E(0) = sum 0.5 dk_j delta(t_j)^2 exactly: the jump work
  // is not small (a few % of the vibration energy) and the identity holds to the
  // integrator tolerance.
  CHECK(std::abs(e.excitation_work) > 1e-3 * e_vib0);
  CHECK(std::abs(e.stored_change - e.excitation_work) < 1e-7 * e_vib0);
}

TEST_CASE("simulator: energy conservation of the undamped lateral model", "[gear]") {
  SceneSpec s = chung_short();
  s.mesh.stiffness_model = "constant";
  s.mesh.mean_stiffness_n_per_m = 6e8;
  s.mesh.damping_ratio = 0;
  s.mesh.backlash_m = 0;
  s.pinion.bearing_damping_n_s_per_m = s.gear.bearing_damping_n_s_per_m = 0;
  s.housing.mount_damping_n_s_per_m = 0;
  s.gearbox.isolator_damping_x_n_s_per_m = s.gearbox.isolator_damping_y_n_s_per_m = 0;
  s.gearbox.isolator_damping_rocking_n_m_s_per_rad = 0;
  s.drive.kind = "torque";
  s.operating.power_w = 0;
  s.operating.load_torque_n_m = 0;
  // At rest: a free rigid-body spin would hold ~50 J of kinetic energy, whose rounding-level
  // momentum errors would swamp the 1e-3 J of vibration energy this test audits.
  s.operating.profile_rpm = {0.0};
  s.errors = {};
  s.numerics.relative_tolerance = 1e-10;
  s.numerics.absolute_tolerance = 1e-16;
  for (const char* integ : {"rk4", "verlet", "dp45"}) {
    s.numerics.integrator = integ;
    const Model m = compile(s);
    State st = make_state(m);
    st.y[kTheta1] += 1e-6 / m.rb1;
    st.y[kY2] += 1e-6;
    refresh(m, st);
    const double e_vib0 = 0.5 * 6e8 * 1e-12 + 0.5 * (m.support[1].k_linear + 6e8 * m.ny * m.ny) * 1e-12;
    for (int i = 0; i < 3000; ++i) step(m, st);
    const EnergyBalance e = energy_balance(m, st);
    INFO(integ);
    CHECK(e.input_work == 0.0);
    CHECK(e.dissipated == 0.0);
    // RK4 damps each mode by (omega dt)^6 / 72 in energy per step: 1.3e-5 per step for the
    // highest mode at 20 steps per period, less for the lower modes that hold most of the
    // energy; 3000 steps stay below 1e-3. DP45 at rtol 1e-10 drifts far less. Verlet
    // conserves a shadow energy: its energy error stays bounded at O((omega dt)^2) of the
    // highest modes' share (1e-4 measured) instead of growing.
    const double tol = std::string(integ) == "dp45" ? 1e-6 : 1e-3;
    CHECK(std::abs(e.stored_change) < tol * e_vib0);
  }
}

TEST_CASE("simulator: recording layout, determinism and the sensor chain", "[gear]") {
  SceneSpec s = chung_short();
  s.sensor.noise_rms_m_per_s2 = 0.05;
  const Model m = compile(s);
  const SimulationResult r1 = simulate(m);
  const SimulationResult r2 = simulate(m);
  const auto& a = r1.acceleration;
  REQUIRE(a.n_channels() == 3);
  CHECK(a.sample_rate_hz() == 5120.0);
  CHECK(a.n_samples() == static_cast<std::size_t>(std::llround(0.05 * 5120)));
  CHECK(a.first_sample_index() == std::llround(0.02 * 5120));
  CHECK(r1.mesh_force_n.size() == a.n_samples());
  for (std::size_t c = 0; c < 3; ++c) {
    const auto x = a.channel(c), y = r2.acceleration.channel(c);
    CHECK(std::equal(x.begin(), x.end(), y.begin()));
  }
  // The axial channel carries noise only: its RMS is the noise floor (256 samples: +-15 %).
  const auto z = a.channel(static_cast<std::size_t>(a.find_axis('z')));
  double ss = 0;
  for (double v : z) ss += v * v;
  CHECK(std::sqrt(ss / z.size()) == Approx(0.05).epsilon(0.15));
  // Mean mesh force carries the load: 5.97 N m at the output over rb2 (dynamic part averages
  // out to within a few % over 20 mesh periods).
  double mean_w = 0;
  for (double w : r1.mesh_force_n) mean_w += w / r1.mesh_force_n.size();
  CHECK(mean_w == Approx(m.load_torque_at(0.0) / m.rb2).epsilon(0.05));
  // Energy audit of a normal run closes to well under 1 % of the dissipated energy.
  CHECK(r1.energy.relative_residual() < 1e-2);
  // A different noise seed changes the samples.
  s.sensor.noise_seed = 2;
  const SimulationResult r3 = simulate(compile(s));
  CHECK(r3.acceleration.channel(2)[10] != a.channel(2)[10]);
}

TEST_CASE("simulator: a run in chunks gives exactly the samples of one run", "[gear]") {
  // The streaming driver relies on this: advance(a) + advance(b) == advance(a + b), bit for
  // bit, for every integrator, with chunk boundaries at odd sample counts.
  for (const char* integ : {"rk4", "verlet", "dp45"}) {
    SceneSpec s = chung_short();
    s.sensor.noise_rms_m_per_s2 = 0.05;
    s.numerics.integrator = integ;
    const Model m = compile(s);
    const SimulationResult whole = simulate(m);
    Simulation sim(m);
    std::vector<double> joined_x, joined_force;
    std::int64_t first = -1;
    for (std::int64_t n : {1, 37, 100, 118}) {
      SignalBlock b;
      std::vector<double> f;
      REQUIRE(sim.advance(n, b, &f).ok());
      if (first < 0) first = b.first_sample_index();
      CHECK(b.first_sample_index() == first + static_cast<std::int64_t>(joined_x.size()));
      joined_x.insert(joined_x.end(), b.channel(0).begin(), b.channel(0).end());
      joined_force.insert(joined_force.end(), f.begin(), f.end());
    }
    INFO(integ);
    REQUIRE(joined_x.size() == whole.acceleration.n_samples());
    CHECK(first == whole.acceleration.first_sample_index());
    const auto wx = whole.acceleration.channel(0);
    CHECK(std::equal(wx.begin(), wx.end(), joined_x.begin()));
    CHECK(std::equal(whole.mesh_force_n.begin(), whole.mesh_force_n.end(), joined_force.begin()));
    CHECK(sim.energy().residual == whole.energy.residual);
    CHECK(sim.diagnostics().separated_fraction == whole.diagnostics.separated_fraction);
  }
}

TEST_CASE("simulator hard case: light load gives repeated separation and impact", "[gear]") {
  SceneSpec s = chung_short();
  s.operating.power_w = 0;
  s.operating.load_torque_n_m = 2.0;  // 0.15 um static deflection against 10 um of TE
  s.errors.te_amplitudes_m = {10e-6};
  s.errors.te_phases_rad = {0.0};
  for (const char* integ : {"rk4", "dp45"}) {
    s.numerics.integrator = integ;
    INFO(integ);
    const SimulationResult r = simulate(compile(s));
    // 29 mesh periods simulated; contact is lost in most of them.
    CHECK(r.diagnostics.separations > 10);
    CHECK(r.diagnostics.separated_fraction > 0.05);
    for (double v : r.acceleration.channel(0)) REQUIRE(std::isfinite(v));
    CHECK(r.energy.relative_residual() < 0.05);
  }
}

TEST_CASE("simulator hard case: zero load rattles in the backlash", "[gear]") {
  SceneSpec s = chung_short();
  s.operating.power_w = 0;
  s.operating.load_torque_n_m = 0;
  for (const char* integ : {"rk4", "dp45"}) {
    s.numerics.integrator = integ;
    INFO(integ);
    const SimulationResult r = simulate(compile(s));
    // Nothing holds the flanks together: the gear floats across the 0.2 mm backlash.
    CHECK(r.diagnostics.separations >= 2);
    CHECK(r.diagnostics.separated_fraction > 0.05);
    for (double v : r.acceleration.channel(0)) REQUIRE(std::isfinite(v));
    CHECK(r.energy.relative_residual() < 0.05);
  }
}

TEST_CASE("simulator hard case: run-up through the mesh resonance", "[gear][slow]") {
  SceneSpec s = chung_short();
  // 31 teeth: the 3.2 kHz mesh mode is met at 6200 rpm; ramp 4000 -> 8000 rpm.
  s.operating.profile_time_s = {0.0, 0.15};
  s.operating.profile_rpm = {4000.0, 8000.0};
  s.operating.power_w = 0;
  s.operating.load_torque_n_m = 100;
  s.run.settle_s = 0.0;
  s.run.duration_s = 0.15;
  const Model m = compile(s);
  const SimulationResult r = simulate(m);
  // The DTE peaks at resonance far above the static deflection (amplification).
  double peak = 0;
  for (double d : r.dte_m) peak = std::max(peak, std::abs(d - m.half_backlash));
  CHECK(peak > 2.0 * m.static_deflection);
  CHECK(r.energy.relative_residual() < 0.05);
}

TEST_CASE("simulator hard case: very stiff bearings and near-zero damping", "[gear]") {
  SceneSpec s = chung_short();
  s.pinion.bearing_stiffness_n_per_m = s.gear.bearing_stiffness_n_per_m = 1e11;
  s.pinion.shaft_diameter_m = s.gear.shaft_diameter_m = 0.0;  // rigid shafts: the bearings alone
  const Model stiff = compile(s);
  // The step follows the highest mode, so RK4 stays inside its stability limit.
  CHECK(stiff.modes.max_frequency_hz > 2e4);
  CHECK(stiff.stability_product < 2.785);
  const SimulationResult r = simulate(stiff);
  CHECK(r.energy.relative_residual() < 0.05);

  SceneSpec low = chung_short();
  low.mesh.damping_ratio = 1e-5;
  low.pinion.bearing_damping_n_s_per_m = low.gear.bearing_damping_n_s_per_m = 1e-3;
  low.housing.mount_damping_n_s_per_m = 1e-3;
  low.gearbox.isolator_damping_x_n_s_per_m = low.gearbox.isolator_damping_y_n_s_per_m = 1e-3;
  low.gearbox.isolator_damping_rocking_n_m_s_per_rad = 1e-5;
  const SimulationResult q = simulate(compile(low));
  for (double v : q.acceleration.channel(1)) REQUIRE(std::isfinite(v));
}

TEST_CASE("simulator: a diverging run stops with a status naming cause and time", "[gear]") {
  SceneSpec s = chung_short();
  s.numerics.steps_per_shortest_period = 1.5;
  s.numerics.steps_per_mesh_period = 2.0;
  s.numerics.allow_unstable_step = true;
  test::ExpectWarnings expect;
  const Model m = compile(s);
  REQUIRE(m.stability_product > 2.785);
  const SimulationResult r = simulate(m);
  REQUIRE_FALSE(r.status.ok());
  const std::string what = r.status.message();
  INFO(what);
  CHECK(what.find("stopped at t = ") != std::string::npos);
  CHECK((what.find("energy") != std::string::npos || what.find("non-finite") != std::string::npos ||
         what.find("deflection") != std::string::npos));
  CHECK(r.status.time_s() > 0);
  CHECK_THROWS_AS(throw_if_error(r.status), SimulationError);
  CHECK(expect.messages().size() == 1);
}

namespace {
// A torsional spring-damper to ground on the gear body, to exercise the load interface.
class TorsionalDamper final : public ExternalLoad {
 public:
  BodyWrench wrench(double, const BodyKinematics& k) const noexcept override {
    return {0.0, 0.0, -c_ * (k.rate - w_ref_)};
  }
  double c_ = 0.05, w_ref_ = 0;
};
}  // namespace

TEST_CASE("simulator: external loads enter the equations and the energy balance", "[gear]") {
  SceneSpec s = chung_short();
  const Model m = compile(s);
  TorsionalDamper d;
  d.w_ref_ = m.v0[kTheta2];
  SimulationOptions opt;
  opt.load = &d;
  opt.load_body = Body::kGear;
  const SimulationResult with = simulate(m, opt);
  const SimulationResult without = simulate(m);
  CHECK(with.energy.external_work < 0.0);  // the damper only takes energy
  CHECK(without.energy.external_work == 0.0);
  CHECK(with.energy.relative_residual() < 1e-2);
}
