// The coupling interface and the reduced-order ladder: exact inertial loads, multi-rate
// sub-stepping, the plastic slug's dissipation and the pendulum's order.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>

#include "damprig/common/errors.hpp"
#include "damprig/damper/dem_particle_damper.hpp"
#include "damprig/damper/dem_simulation.hpp"
#include "dem_test_support.hpp"
#include "test_support.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig;
using namespace damprig::damper;

namespace {

DemDriveSpec shaking(double rpm) {
  DemDriveSpec d;
  d.speed_rpm = rpm;
  d.vibration_hz = 310.0;
  d.vibration_accel_rad_per_s2 = 600.0;
  d.translational_accel_m_per_s2 = 10.0;
  d.gravity_m_per_s2 = {0.0, -9.81, 0.0};
  return d;
}

}  // namespace

TEST_CASE("Pinned beads load the gear exactly like the locked bed (equivalent mass)",
          "[damper][damper]") {
  auto scene = load_damper_scene(damprig::test::source_dir() / "configs/dampers/chung_rig.toml");
  scene.damper.pin_beads = true;
  const DamperModel m = compile(scene.damper);
  auto dem = make_particle_damper(m, DamperLevel::kDem3d);
  auto locked = make_particle_damper(m, DamperLevel::kLockedBed);
  const DemDriveSpec d = shaking(600.0);
  const double dt_gear = 2e-5;  // several DEM sub-steps per gear step
  double max_rel = 0.0, f_scale = 0.0;
  for (int k = 0; k < 6; ++k) {
    const GearBodyMotion mo = drive_motion(d, k * dt_gear);
    const DamperLoad a = dem.advance(mo, dt_gear);
    const DamperLoad b = locked.advance(mo, dt_gear);
    f_scale = std::max(f_scale, std::hypot(b.force_n[0], b.force_n[1]));
    for (std::size_t c = 0; c < 3; ++c) {
      max_rel = std::max(max_rel, std::abs(a.force_n[c] - b.force_n[c]));
      max_rel = std::max(max_rel, std::abs(a.force_gear_frame_n[c] - b.force_gear_frame_n[c]));
    }
    // Torque scale: bed inertia x angular acceleration (~ 1e-3 N m here).
    CHECK(a.torque_n_m == Approx(b.torque_n_m).epsilon(1e-12).margin(1e-15));
  }
  // Identical sums in a different order: agreement to rounding (1e-12 of the largest force).
  CHECK(max_rel < 1e-12 * f_scale);
  // And the locked-bed load is m (Omega^2 r - alpha z x r + g - a_O) summed: for six
  // symmetric holes the centrifugal parts cancel, leaving the bed weight and shaking force.
  const GearBodyMotion mo = drive_motion(d, 0.0);
  const DamperLoad l = locked_bed_load(
      [&] {
        std::vector<double> p;
        for (const auto& c : m.cavities()) {
          for (int b = 0; b < c.bead_count; ++b) {
            const auto i = static_cast<std::size_t>(3 * (c.first_bead + b));
            p.insert(p.end(),
                     {m.initial_positions()[i] + c.centre_x,
                      m.initial_positions()[i + 1] + c.centre_y, m.initial_positions()[i + 2]});
          }
        }
        return p;
      }(),
      3, std::vector<double>(static_cast<std::size_t>(m.bead_count()), m.cavities()[0].bead_mass),
      std::vector<double>(static_cast<std::size_t>(m.bead_count()), m.cavities()[0].bead_inertia),
      mo);
  // The six beds are rotated copies, so their centrifugal and alpha z x r parts cancel and the
  // bed weight is left (1e-3: the 3 um placement jitter breaks the symmetry slightly).
  CHECK(l.force_n[1] == Approx(-9.81 * m.total_bead_mass()).epsilon(1e-3));
  CHECK(std::abs(l.force_n[0]) < 1e-3 * 9.81 * m.total_bead_mass());
}

TEST_CASE(
    "A settled bed at 1500 rpm loads the gear with sum m Omega^2 r (pinned by "
    "centrifugal force)",
    "[damper][damper][slow]") {
  auto spec = demtest::steel_spec(3, 0.06, 0.006, 0.012, 0.003, 30, 0.5, 0.44);
  const DamperModel m = compile(spec);
  auto dem = make_particle_damper(m, DamperLevel::kDem3d);
  DemDriveSpec d;
  d.speed_rpm = 1500.0;
  d.gravity_m_per_s2 = {0.0, 0.0, 0.0};
  const double omega = 1500.0 * 2.0 * kPi / 60.0;
  const double dt_gear = 5e-5;
  DamperLoad l;
  for (int k = 0; k < 400; ++k) l = dem.advance(drive_motion(d, k * dt_gear), dt_gear);
  const auto& s = dem.dem_state<3>();
  const auto& c = m.cavities()[0];
  double fx = 0.0, fy = 0.0;
  for (const auto& p : s.position) {
    fx += c.bead_mass * omega * omega * (c.centre_x + p[0]);
    fy += c.bead_mass * omega * omega * (c.centre_y + p[1]);
  }
  // The bed slumps and rings for ~12 ms (measured); after 20 ms it is at rest relative to the
  // gear and the wall load equals the centrifugal load to 1e-3.
  CHECK(l.force_gear_frame_n[0] == Approx(fx).epsilon(1e-3));
  CHECK(std::abs(l.force_gear_frame_n[1] - fy) < 1e-3 * fx);
  CHECK(std::abs(l.torque_n_m) < 1e-3 * fx * 0.006);
  CHECK(s.anomalies.total() == 0);
}

TEST_CASE("Multi-rate: advance() sub-steps the DEM and returns the step average",
          "[damper][damper]") {
  auto spec = demtest::steel_spec(3, 0.06, 0.006, 0.012, 0.003, 20, 0.5, 0.44);
  const DamperModel m = compile(spec);
  auto dem = make_particle_damper(m, DamperLevel::kDem3d);
  const DemDriveSpec d = shaking(600.0);
  const double dt_gear = 1.0 / 51200.0;  // 10x the 5120 Hz DAQ rate
  for (int k = 0; k < 50; ++k) (void)dem.advance(drive_motion(d, k * dt_gear), dt_gear);
  // The DEM took ceil(dt_gear/dt) steps per gear step.
  const auto per_step = static_cast<std::int64_t>(std::ceil(dt_gear / m.dt() - 1e-9));
  CHECK(dem.dem_state<3>().steps == 50 * per_step);
  CHECK(dem.time_s() == Approx(50 * dt_gear).epsilon(1e-12));
}

TEST_CASE(
    "Plastic slug: dissipation per cycle tends to 4 m A^2 w^2 as the gap tends to pi A "
    "(T11)",
    "[damper][damper][slug][slow]") {
  // Zero g, no rotation, container x = A sin(w t) => a_O = -A w^2 sin(w t). m << M.
  const double a = 1e-3, f = 20.0, w = 2.0 * kPi * f;
  auto per_cycle = [&](double gap, int settle, int cycles) {
    auto spec = demtest::steel_spec(3, 0.0, 0.01, 0.02, 0.003, 10, 0.5, 0.0);
    spec.cavities[0].slug_clearance_m = 0.5 * gap * a;  // free travel d = 2 x clearance
    spec.cavities[0].slug_restitution = 0.0;
    const DamperModel m = compile(spec);
    auto slug = make_particle_damper(m, DamperLevel::kPlasticSlug);
    const int spc = 2000;
    const double dt = 1.0 / (f * spc);
    double d_before = 0.0;
    for (int k = 0; k < (settle + cycles) * spc; ++k) {
      if (k == settle * spc) d_before = slug.energy().dissipated();
      GearBodyMotion mo;
      mo.gravity_m_per_s2 = {0.0, 0.0, 0.0};
      // Container acceleration held over each gear step (midpoint sample).
      mo.centre_accel_m_per_s2 = {-a * w * w * std::sin(w * (k + 0.5) * dt), 0.0, 0.0};
      (void)slug.advance(mo, dt);
    }
    return (slug.energy().dissipated() - d_before) / cycles / (m.total_bead_mass() * a * a * w * w);
  };
  // Periodic orbits lock in within 40 cycles (measured) and repeat to 4 digits: 1e-3.
  CHECK(per_cycle(3.0, 40, 20) == Approx(3.990).epsilon(1e-3));
  CHECK(per_cycle(1.0, 40, 20) == Approx(1.838).epsilon(1e-3));
  // At 4A no periodic orbit settles (20-cycle means wander over 1.63-1.76, measured); the
  // 160-cycle mean is checked against the quoted 1.687 to 5 %.
  CHECK(per_cycle(4.0, 20, 160) == Approx(1.687).epsilon(5e-2));
}

TEST_CASE("Friction pendulum (P1b): order sqrt(r_c/rho) sliding, sqrt(5 r_c/(7 rho)) rolling",
          "[damper][damper][pendulum]") {
  const double rc = 0.055, rh = 0.008, rpm = 600.0, omega = rpm * 2.0 * kPi / 60.0;
  for (bool rolling : {false, true}) {
    CAPTURE(rolling);
    auto spec = demtest::steel_spec(3, rc, rh, 0.02, 0.003, 1, 0.5, 0.0);
    spec.reduced.pendulum_rolling = rolling;
    // Rotate the hole by a small angle so the single bead (placed outermost) starts displaced
    // relative to the centrifugal direction: the pendulum then swings about phi = 0.
    spec.cavities[0].angle_deg = 0.0;
    const DamperModel m = compile(spec);
    auto p = make_particle_damper(m, DamperLevel::kFrictionPendulum);
    // Track radius: the single bead starts on the outermost point, 2e-3 R_b off the wall.
    const double rho = std::hypot(m.initial_positions()[0], m.initial_positions()[1]);
    CHECK(rho == Approx(rh - m.cavities()[0].bead_radius).epsilon(1e-3));
    const double order = rolling ? std::sqrt(5.0 * rc / (7.0 * rho)) : std::sqrt(rc / rho);
    const double period = 2.0 * kPi / (order * omega);
    // Angular acceleration pulse at the start excites the swing; then constant speed.
    const double dt = period / 2000.0;
    std::vector<double> t_zero;
    double prev_torque = 0.0;
    for (int k = 0; k < 8000; ++k) {
      GearBodyMotion mo;
      mo.gravity_m_per_s2 = {0.0, 0.0, 0.0};
      mo.rate_rad_per_s = omega;
      mo.accel_rad_per_s2 = k < 50 ? 2000.0 : 0.0;
      mo.angle_rad = omega * k * dt;
      const double tq = p.advance(mo, dt).torque_n_m;
      if (k > 100 && (tq < 0.0) != (prev_torque < 0.0)) t_zero.push_back(k * dt);
      prev_torque = tq;
    }
    REQUIRE(t_zero.size() >= 6);
    const double measured =
        2.0 * (t_zero.back() - t_zero.front()) / static_cast<double>(t_zero.size() - 1);
    // 0.5 %: 2000 steps per period and the sampling of the sign change (1/2000 of a period).
    CHECK(measured == Approx(period).epsilon(5e-3));
    CHECK(p.energy().dissipated() == 0.0);  // mu = 0 sliding, or rolling: no loss
  }
}

TEST_CASE("Every level runs behind the one interface and returns finite loads",
          "[damper][damper]") {
  auto spec = demtest::steel_spec(3, 0.06, 0.006, 0.012, 0.003, 20, 0.5, 0.44);
  spec.reduced.loss_factor = 0.1;
  const DamperModel m = compile(spec);
  const DemDriveSpec d = shaking(300.0);
  for (auto level : {DamperLevel::kNone, DamperLevel::kLockedBed, DamperLevel::kPlasticSlug,
                     DamperLevel::kFrictionPendulum, DamperLevel::kEffectiveMass,
                     DamperLevel::kDem2d, DamperLevel::kDem3d}) {
    CAPTURE(damper_level_name(level));
    auto p = make_particle_damper(m, level);
    CHECK(p.level() == level);
    CHECK(parse_damper_level(damper_level_name(level), "k") == level);
    for (int k = 0; k < 20; ++k) {
      const DamperLoad l = p.advance(drive_motion(d, k * 5e-5), 5e-5);
      CHECK(std::isfinite(l.torque_n_m));
      CHECK(std::isfinite(l.force_n[0]));
    }
    CHECK(p.energy().dissipated() >= 0.0);
  }
  CHECK_THROWS_AS(parse_damper_level("dem4d", "damper.level"), ConfigError);
}

TEST_CASE(
    "Plastic slug held on its wall by a steady rotation dissipates nothing, whatever the step",
    "[damper][damper][slug]") {
  // 600 rpm, gravity, no vibration: the slug rides the outer point of its clearance circle and
  // its load is the bed's centrifugal load. A slug projected back onto the wall each step would
  // book m (h Omega^2 r)^2 / 2 per step as collision loss (about 1 % of the kinetic energy per
  // second here) and would halve it with the step.
  auto spec = demtest::steel_spec(3, 0.06, 0.0125, 0.03, 0.003, 300, 0.5, 0.44);
  const DamperModel m = compile(spec);
  const double omega = 600.0 * 2.0 * kPi / 60.0;
  DemDriveSpec d;
  d.speed_rpm = 600.0;
  d.gravity_m_per_s2 = {0.0, -9.81, 0.0};
  for (double dt_gear : {2e-5, 2e-6}) {
    CAPTURE(dt_gear);
    auto slug = make_particle_damper(m, DamperLevel::kPlasticSlug);
    DamperLoad l;
    const int steps = static_cast<int>(std::lround(0.05 / dt_gear));
    for (int k = 0; k < steps; ++k) l = slug.advance(drive_motion(d, k * dt_gear), dt_gear);
    const DemEnergy e = slug.energy();
    // Gravity rocks the slug along its wall (mu g / (Omega^2 r) ~ 0.02): at most a
    // micro-slip, no collisions.
    CHECK(e.dissipated_normal == 0.0);
    CHECK(e.dissipated() < 1e-6 * e.kinetic);
    // The wall work is taken at the start of each sub-step: 1.4e-5 / 1.0e-5 of T (measured).
    CHECK(std::abs(e.residual()) < 5e-5 * e.kinetic);
    const double r = 0.06 + m.cavities()[0].slug_clearance;
    CHECK(std::hypot(l.force_gear_frame_n[0], l.force_gear_frame_n[1]) ==
          Approx(m.total_bead_mass() * omega * omega * r).epsilon(0.02));
  }
}

TEST_CASE("The 2D level of a 3D damper carries the 3D bed's mass in every hole",
          "[damper][damper]") {
  // 5 mm beads at 36 % in a 25 x 30 mm hole: 81 spheres in 3D, a handful of discs in 2D. The
  // discs are made heavier so the hole's bed mass, and so its inertial load, is the same.
  const auto spec =
      load_damper_scene(damprig::test::source_dir() / "configs/dampers/chung_gear_set.toml").damper;
  const DamperModel m3 = compile(spec);
  auto p = make_particle_damper(m3, DamperLevel::kDem2d);
  REQUIRE(p.level() == DamperLevel::kDem2d);
  const DamperModel& m2 = p.kernel().model();
  REQUIRE(m2.cavities().size() == m3.cavities().size());
  CHECK(m2.bead_count() < m3.bead_count() / 4);
  for (std::size_t h = 0; h < m3.cavities().size(); ++h) {
    const auto& a = m3.cavities()[h];
    const auto& b = m2.cavities()[h];
    CHECK(b.bead_mass * b.bead_count == Approx(a.bead_mass * a.bead_count).epsilon(1e-12));
    CHECK(b.bead_radius == a.bead_radius);
  }
  CHECK(m2.total_bead_mass() == Approx(m3.total_bead_mass()).epsilon(1e-12));
}

namespace {
// FNV-1a over the bit patterns of the bead state: positions, velocities, spins and the
// tangential springs of the stored contacts.
template <int D>
std::uint64_t state_hash(const DemState<D>& s) {
  std::uint64_t h = 1469598103934665603ull;
  const auto mix = [&](double v) {
    std::uint64_t u = 0;
    std::memcpy(&u, &v, sizeof u);
    for (int b = 0; b < 8; ++b) {
      h ^= (u >> (8 * b)) & 0xffu;
      h *= 1099511628211ull;
    }
  };
  for (std::size_t i = 0; i < s.position.size(); ++i) {
    for (double v : s.position[i].v) mix(v);
    for (double v : s.velocity[i].v) mix(v);
    for (double v : s.spin[i].v) mix(v);
  }
  for (std::size_t i = 0; i < s.contact_count.size(); ++i) {
    for (int k = 0; k < s.contact_count[i]; ++k) {
      for (double v : s.contacts[i * kMaxContactsPerBead + static_cast<std::size_t>(k)].xi.v)
        mix(v);
    }
  }
  return h;
}
}  // namespace

TEST_CASE("The DEM kernel reproduces its state exactly at the real modulus (state hash)",
          "[damper][dem]") {
  // Steel at its real modulus (210 GPa, no softening), 8 beads of 3 mm in a 12 mm hole,
  // shaken at 600 rpm: 200 gear steps of a 51.2 kHz grid. The hashes fix every bit of the
  // bead state; a change of the kernel's arithmetic (order of sums, a formula, the layout
  // RNG) changes them. Recorded when the levels became kernels on a copyable state, equal to
  // the hashes of the code before that change. If a change of the numbers is intended, say
  // why in the change log and record the new values.
  for (int dim : {2, 3}) {
    auto spec = demtest::steel_spec(dim, 0.06, 0.006, 0.012, 0.003, 8, 0.5, 0.44);
    REQUIRE(spec.time_step.stiffness_scale == 1.0);
    const DamperModel m = compile(spec);
    auto dem = make_particle_damper(m, dim == 2 ? DamperLevel::kDem2d : DamperLevel::kDem3d);
    const DemDriveSpec d = shaking(600.0);
    const double dt_gear = 1.0 / 51200.0;
    for (int k = 0; k < 200; ++k) (void)dem.advance(drive_motion(d, k * dt_gear), dt_gear);
    REQUIRE(dem.status().ok());
    const std::uint64_t h =
        dim == 2 ? state_hash(dem.dem_state<2>()) : state_hash(dem.dem_state<3>());
    INFO("dimension " << dim << ": hash " << std::hex << h);
    CHECK(h == (dim == 2 ? 0x1e72f976cc29bc47ull : 0x9ca082b208fbf36eull));
    // A copy of the damper continues identically: the state is all there is.
    ParticleDamper copy = dem;
    for (int k = 200; k < 260; ++k) {
      const DamperLoad a = dem.advance(drive_motion(d, k * dt_gear), dt_gear);
      const DamperLoad b = copy.advance(drive_motion(d, k * dt_gear), dt_gear);
      CHECK(std::memcmp(&a, &b, sizeof a) == 0);
    }
    CHECK((dim == 2 ? state_hash(dem.dem_state<2>()) == state_hash(copy.dem_state<2>())
                    : state_hash(dem.dem_state<3>()) == state_hash(copy.dem_state<3>())));
  }
}
