// A scene with its particle damper coupled two-way, and the simulated rig driver built on it.
#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>

#include "damprig/common/errors.hpp"
#include "damprig/scene/coupled_scene.hpp"
#include "damprig/simulated_rig/rig_driver.hpp"
#include "driver_contract.hpp"
#include "scene_test_support.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::gear;
using namespace damprig::damper;
using namespace damprig::scene;

namespace {

const std::filesystem::path kScene = "configs/scenes/chung2023.toml";

// The Chung scene with the beads in the driven gear's holes only, short, at 600 rpm.
ConfigDocument chung_doc(const std::string& kind, double duration_s = 0.3, double rpm = 600.0) {
  ConfigDocument doc = load_config_file(test::source_dir() / kScene);
  SceneOverrides ov;
  ov.rpm = rpm;
  ov.duration_s = duration_s;
  ov.set = {"damper.kind=\"" + kind + "\"", "run.settle_s=0.1", "damper.body=\"gear\"",
            "damper.dem=\"../dampers/chung_gear.toml\""};
  apply_scene_overrides(doc, ov);
  return doc;
}

double rms(std::span<const double> x) {
  double ss = 0;
  for (double v : x) ss += v * v;
  return std::sqrt(ss / static_cast<double>(x.size()));
}

std::string uri_of(const std::string& query) {
  return "rig://" + (test::source_dir() / kScene).string() + "?" + query;
}

}  // namespace

TEST_CASE("coupled scene: beads locked in their holes reproduce the equivalent-mass model",
          "[scene][coupling]") {
  // The coupled scene carries the locked bed's mass and inertia in the gear model and passes
  // only the load beyond it, so a locked bed (P0) must be the equivalent-mass model exactly.
  // The equivalent-mass scene gets the same mass and polar inertia as one ring of holes whose
  // fill and pitch radius give them (mb (r^2 + R_h^2 / 2) per hole).
  // Only the gear's holes: empty pinion holes would change the pinion's inertia in one
  // scene and not the other.
  SceneSpec base = load_scene(chung_doc("particles"));
  base.damper.cavities.erase(
      std::remove_if(base.damper.cavities.begin(), base.damper.cavities.end(),
                     [](const CavitySetSpec& c) { return c.body == "pinion"; }),
      base.damper.cavities.end());
  CoupledSceneOptions locked;
  locked.level = DamperLevel::kLockedBed;
  const SceneModel particles(base, locked);
  const DamperModel& dm = particles.damper();
  double mass = 0, inertia = 0;
  for (const auto& c : dm.cavities()) {
    for (int b = 0; b < c.bead_count; ++b) {
      const auto i = static_cast<std::size_t>(3 * (c.first_bead + b));
      const double x = dm.initial_positions()[i] + c.centre_x;
      const double y = dm.initial_positions()[i + 1] + c.centre_y;
      mass += c.bead_mass;
      inertia += c.bead_mass * (x * x + y * y) + c.bead_inertia;
    }
  }
  SceneSpec eq = base;
  eq.damper.kind = "equivalent_mass";
  // Moving the holes would change the gear's own inertia (disc minus holes): pin it.
  SceneSpec bare = base;
  bare.damper.kind = "none";
  eq.gear.inertia_kg_m2 = compile(bare).mass[kTheta2];
  REQUIRE(eq.damper.cavities.size() == 1);
  auto& ring = eq.damper.cavities[0];
  const double v_hole =
      std::numbers::pi * ring.hole_radius_m * ring.hole_radius_m * ring.hole_depth_m;
  eq.damper.fill_ratio = mass / (ring.count * v_hole * eq.damper.bead_density_kg_per_m3);
  ring.pitch_radius_m = std::sqrt(inertia / mass - 0.5 * ring.hole_radius_m * ring.hole_radius_m);
  const SceneModel equivalent(eq);
  CHECK_FALSE(equivalent.has_particles());
  SceneRun a(particles), b(equivalent);
  const SimulationResult ra = a.run(), rb = b.run();
  SceneSpec none_spec = eq;
  none_spec.damper.kind = "none";
  const SceneModel none(none_spec);
  SceneRun c(none);
  const SimulationResult rc = c.run();
  const double y_a = rms(ra.acceleration.channel(1)), y_b = rms(rb.acceleration.channel(1));
  const double y_none = rms(rc.acceleration.channel(1));
  INFO("RMS y: locked bed " << y_a << ", equivalent mass " << y_b << ", no damper " << y_none);
  // Same equations to rounding. (Before the gear model carried the bed, the whole load went
  // through the one-step-lagged coupling and the RMS was 0.2 % off.) Leaving the beads out
  // changes the RMS by 1.4 %.
  CHECK(std::abs(y_a - y_b) < 1e-9 * y_b);
  CHECK(std::abs(y_none - y_b) > 1e-3 * y_b);
  CHECK(rb.energy.external_work == 0.0);
  // Nothing passes the coupling for a locked bed, and the audit closes as for any scene.
  CHECK(std::abs(ra.energy.external_work) < 1e-12);
  CHECK(ra.energy.relative_residual() < 1e-2);
  CHECK(a.damper_energy().dissipated() == 0.0);
}

TEST_CASE("coupled scene: the selector picks the level from a locked-bed probe and says why",
          "[scene][coupling][selector]") {
  const SceneModel auto_level(load_scene(chung_doc("particles")));
  // 600 rpm on the Chung rig: S about 1 (intermittent slip), L < 1 -> the pendulum.
  CHECK(auto_level.level() == DamperLevel::kFrictionPendulum);
  CHECK(auto_level.slip_number() > 0.5);
  CHECK(auto_level.slip_number() < 2.0);
  CHECK(auto_level.lift_number() < 1.0);
  REQUIRE(!auto_level.level_reasons().empty());
  CHECK(auto_level.level_reasons().back().find("locked-bed probe") != std::string::npos);
  CHECK(auto_level.level_reasons().back().find("mesh open 0.0 %") != std::string::npos);
  // 1200 rpm: the pair is open most of the time (rattle), which the reasons say.
  const SceneModel rattle(load_scene(chung_doc("particles", 0.3, 1200.0)));
  std::string why;
  for (const auto& r : rattle.level_reasons()) why += r + "\n";
  CHECK(why.find("(rattle)") != std::string::npos);
  // Asking for restitution forces full 3D DEM, with the reason printed.
  CoupledSceneOptions o;
  o.needs_restitution = true;
  const SceneModel with_e(load_scene(chung_doc("particles")), o);
  CHECK(with_e.level() == DamperLevel::kDem3d);
  // A scene without particles builds no damper and runs no probe.
  const SceneModel plain(load_scene(chung_doc("equivalent_mass")));
  CHECK_FALSE(plain.has_particles());
  CHECK(plain.level_reasons().empty());
}

TEST_CASE("coupled scene: a DEM file whose holes the scene does not bore is refused",
          "[scene][coupling][config]") {
  ConfigDocument doc = chung_doc("particles");
  apply_override(doc, "damper.body=\"pinion\"");  // the beads' holes are in the gear
  try {
    const SceneModel s(load_scene(doc));
    FAIL("expected a ConfigError");
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    CHECK(m.find("chung_gear.toml") != std::string::npos);
    CHECK(m.find("damper.cavities[0]") != std::string::npos);
    CHECK(m.find("pinion") != std::string::npos);
  }
  ConfigDocument no_file = chung_doc("particles");
  no_file.root["damper"].as_table()->erase("dem");
  CHECK_THROWS_AS(load_scene(no_file), ConfigError);
}

TEST_CASE("rig driver: keeps the driver contract and streams exactly what simulate computes",
          "[scene][rig][driver]") {
  DriverRegistry reg;
  simulated_rig::register_rig_driver(reg);
  // One gear's beads: the contract does not depend on where they are, and 2250 beads keep the
  // sanitizer run short (both gears' 6030 took 227 s there).
  const std::string q =
      "rpm=600&damper=particles&trial=3&seed=11&duration_s=0.25&block=300"
      "&set=damper.body=\"gear\"&set=damper.dem=\"../dampers/chung_gear.toml\"";
  auto d = reg.open(uri_of(q));
  d->stop();  // stop before start is harmless
  const StreamDescriptor desc = d->describe();
  CHECK(desc.driver == "rig");
  CHECK(desc.finite);
  CHECK(desc.sample_rate_hz == 5120.0);
  REQUIRE(desc.channels.size() == 3);
  const auto meta = d->source_metadata();
  REQUIRE(meta);
  CHECK(meta->trial == 3);
  CHECK(meta->operating_point.rpm == 600.0);  // the set point, not the jittered speed
  CHECK(meta->damper.kind == "particles");
  CHECK(meta->extra.at("model.damper_level") == "pendulum");
  CHECK(meta->extra.at("model.damper_beads") == "2250");  // the set= took: one gear's beads
  const double actual = std::stod(meta->extra.at("model.actual_rpm"));
  CHECK(actual != 600.0);
  CHECK(std::abs(actual / 600.0 - 1.0) < 0.01);
  // The load is a set point too (the scene's constant power: no torque set point), so trials of
  // one condition group together; what the brake held is kept beside it.
  CHECK(std::isnan(meta->operating_point.load_n_m));
  CHECK(meta->operating_point.power_w > 0);
  const double held = std::stod(meta->extra.at("model.actual_load_n_m"));
  CHECK(held > 0);

  std::vector<double> streamed;
  d->start();
  const auto s = test::drain(*d, 1 << 20, [&](const SignalBlock& b) {
    streamed.insert(streamed.end(), b.channel(1).begin(), b.channel(1).end());
  });
  d->stop();
  d->stop();  // idempotent
  CHECK(s.consistent);
  CHECK(s.contiguous);
  CHECK(s.lost == 0);
  CHECK(s.last == ReadStatus::kEndOfStream);
  CHECK(s.frames == 1280);

  // The same trial through a single SceneRun of the document the driver recorded.
  const ConfigDocument doc = parse_config(meta->config_toml, "recorded config");
  const SceneSpec spec = load_scene(doc);
  CHECK(spec.sensor.noise_seed == 11u);
  CHECK(spec.operating.profile_rpm.front() == Approx(actual).epsilon(1e-5));
  ConfigDocument doc2 = doc;
  doc2.source = (test::source_dir() / kScene).string();  // dem path resolves from the scene
  const SceneModel scene(load_scene(doc2));
  SceneRun run(scene);
  const SimulationResult r = run.run(0.25);
  REQUIRE(streamed.size() == r.acceleration.n_samples());
  CHECK(s.first_index == r.acceleration.first_sample_index());
  const auto ref = r.acceleration.channel(1);
  CHECK(std::equal(ref.begin(), ref.end(), streamed.begin()));
}

TEST_CASE("rig driver: trials scatter like a bench, reproducibly from the seed",
          "[scene][rig][driver]") {
  DriverRegistry reg;
  simulated_rig::register_rig_driver(reg);
  auto rms_of = [&](const std::string& q) {
    auto d = reg.open(uri_of(q + "&duration_s=0.3"));
    std::vector<double> y;
    d->start();
    (void)test::drain(*d, 1 << 20, [&](const SignalBlock& b) {
      y.insert(y.end(), b.channel(1).begin(), b.channel(1).end());
    });
    return rms(y);
  };
  const double a1 = rms_of("rpm=600&seed=1"), a1b = rms_of("rpm=600&seed=1");
  const double a2 = rms_of("rpm=600&seed=2"), a3 = rms_of("rpm=600&seed=3");
  CHECK(a1 == a1b);
  CHECK(a1 != a2);
  CHECK(a2 != a3);
  // No jitter and the same noise seed: the only difference between seeds is gone.
  const double n1 = rms_of("rpm=600&seed=1&jitter=0&load_jitter=0");
  const double n1b = rms_of("rpm=600&seed=1&jitter=0&load_jitter=0&trial=4");
  CHECK(n1 == n1b);
  // The scatter is small, as on a bench (0.2 % speed, 1 % load): within 15 % here.
  CHECK(std::abs(a2 / a1 - 1.0) < 0.15);
}

TEST_CASE("rig driver: paced streaming follows the wall clock", "[scene][rig][driver]") {
  DriverRegistry reg;
  simulated_rig::register_rig_driver(reg);
  auto d = reg.open(uri_of("rpm=600&duration_s=0.5&paced=1&block=256"));
  const auto t0 = std::chrono::steady_clock::now();
  d->start();
  const auto s = test::drain(*d);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(s.frames == 2560);
  CHECK(wall >= 0.5 - 1e-3);  // never ahead of real time
}

TEST_CASE("rig driver: bad URIs name the problem", "[scene][rig][driver][config]") {
  DriverRegistry reg;
  simulated_rig::register_rig_driver(reg);
  CHECK_THROWS_AS(reg.open(uri_of("rpm=600&speed=3")), ConfigError);  // unknown key
  CHECK_THROWS_AS(reg.open(uri_of("jitter=0.5")), ConfigError);
  CHECK_THROWS_AS(reg.open(uri_of("damper=beads")), ConfigError);
  CHECK_THROWS_AS(reg.open(uri_of("level=dem4d&damper=particles")), ConfigError);
  CHECK_THROWS_AS(reg.open("rig://no/such/scene.toml"), IoError);
  try {
    (void)reg.open(uri_of("set=mesh.module_mm=-5"));
    FAIL("expected a ConfigError");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("module_mm") != std::string::npos);
  }
}

TEST_CASE("rig driver: tacho=1 adds a key-phasor at the drive's angle", "[scene][rig][driver]") {
  DriverRegistry reg;
  simulated_rig::register_rig_driver(reg);
  auto d = reg.open(uri_of("rpm=600&trial=2&seed=5&duration_s=1&tacho=1"));
  const StreamDescriptor desc = d->describe();
  REQUIRE(desc.channels.size() == 4);
  CHECK(desc.channels[3].axis == 't');
  CHECK(desc.channels[3].pulses_per_rev == 1.0);
  const double actual = std::stod(d->source_metadata()->extra.at("model.actual_rpm"));
  std::vector<double> tacho;
  d->start();
  test::drain(*d, 1 << 20, [&](const SignalBlock& b) {
    tacho.insert(tacho.end(), b.channel(3).begin(), b.channel(3).end());
  });
  d->stop();
  // Rising crossings of 2.5 V, interpolated: the pulse rate is the drive's speed.
  std::vector<double> t;
  for (std::size_t i = 1; i < tacho.size(); ++i) {
    if (tacho[i - 1] < 2.5 && tacho[i] >= 2.5) {
      t.push_back((static_cast<double>(i - 1) + (2.5 - tacho[i - 1]) / (tacho[i] - tacho[i - 1])) /
                  desc.sample_rate_hz);
    }
  }
  REQUIRE(t.size() >= 9);
  const double rpm = 60.0 * static_cast<double>(t.size() - 1) / (t.back() - t.front());
  // Linear interpolation on a 50-sample-wide pulse: 1e-4 relative over 9 revolutions
  // (the recorded actual_rpm has 6 digits).
  CHECK(rpm == Approx(actual).epsilon(1e-4));
  // A torque-driven scene has no exact input angle: refused.
  CHECK_THROWS_AS(reg.open(uri_of("rpm=600&tacho=1&set=drive.kind=\"torque\"")), ConfigError);
}

// [slow]: 6030 beads; seconds in a release build, over ten minutes under the sanitizers.
TEST_CASE("coupled scene: beads in both gears, locked, are both gears' equivalent mass, and "
          "free each body carries its own bed",
          "[scene][coupling][slow]") {
  // The shipped Chung scene fills both gears (damper.body = "both", chung_pair.toml).
  ConfigDocument doc = load_config_file(test::source_dir() / kScene);
  SceneOverrides ov;
  ov.rpm = 600.0;
  ov.duration_s = 0.3;
  ov.set = {"damper.kind=\"particles\"", "run.settle_s=0.1"};
  apply_scene_overrides(doc, ov);
  const SceneSpec base = load_scene(doc);
  REQUIRE(base.damper.body == "both");
  CoupledSceneOptions locked;
  locked.level = DamperLevel::kLockedBed;
  const SceneModel particles(base, locked);
  REQUIRE(particles.pinion_damper() != nullptr);
  CHECK(particles.bead_count() ==
        particles.damper().bead_count() + particles.pinion_damper()->bead_count());
  // Each body's ring of holes gets the mass and polar inertia of its own locked beads.
  auto moments = [](const DamperModel& dm) {
    double mass = 0, inertia = 0;
    for (const auto& c : dm.cavities()) {
      for (int b = 0; b < c.bead_count; ++b) {
        const auto i = static_cast<std::size_t>(3 * (c.first_bead + b));
        const double x = dm.initial_positions()[i] + c.centre_x;
        const double y = dm.initial_positions()[i + 1] + c.centre_y;
        mass += c.bead_mass;
        inertia += c.bead_mass * (x * x + y * y) + c.bead_inertia;
      }
    }
    return std::pair{mass, inertia};
  };
  SceneSpec eq = base;
  eq.damper.kind = "equivalent_mass";
  SceneSpec bare = base;
  bare.damper.kind = "none";
  const Model bare_model = compile(bare);
  eq.pinion.inertia_kg_m2 = bare_model.mass[kTheta1];
  eq.gear.inertia_kg_m2 = bare_model.mass[kTheta2];
  REQUIRE(eq.damper.cavities.size() == 2);
  // The scene's fill and density are shared by both sets (m_set = fill v_hole count rho);
  // each set gets the pitch radius that gives its bed's inertia.
  const auto [mg, jg] = moments(particles.damper());
  const auto [mp, jp] = moments(*particles.pinion_damper());
  auto& gear_ring = eq.damper.cavities[0].body == "gear" ? eq.damper.cavities[0] : eq.damper.cavities[1];
  auto& pin_ring = eq.damper.cavities[0].body == "pinion" ? eq.damper.cavities[0] : eq.damper.cavities[1];
  const auto volume = [](const CavitySetSpec& r) {
    return r.count * std::numbers::pi * r.hole_radius_m * r.hole_radius_m * r.hole_depth_m;
  };
  // Equal beds per hole volume in both gears (same bead, same fill): one density fits both.
  REQUIRE(mg / volume(gear_ring) == Approx(mp / volume(pin_ring)).epsilon(0.02));
  eq.damper.bead_density_kg_per_m3 = base.damper.bead_density_kg_per_m3;
  eq.damper.fill_ratio = mg / (volume(gear_ring) * eq.damper.bead_density_kg_per_m3);
  // The pinion's ring: its hole depth absorbs the small difference in its bed's mass.
  pin_ring.hole_depth_m *= mp / (eq.damper.fill_ratio * volume(pin_ring) *
                                 eq.damper.bead_density_kg_per_m3);
  gear_ring.pitch_radius_m =
      std::sqrt(jg / mg - 0.5 * gear_ring.hole_radius_m * gear_ring.hole_radius_m);
  pin_ring.pitch_radius_m =
      std::sqrt(jp / mp - 0.5 * pin_ring.hole_radius_m * pin_ring.hole_radius_m);
  const SceneModel equivalent(eq);
  SceneRun a(particles), b(equivalent);
  const SimulationResult ra = a.run(), rb = b.run();
  const double y_a = rms(ra.acceleration.channel(1)), y_b = rms(rb.acceleration.channel(1));
  INFO("RMS y: both beds locked " << y_a << ", both gears' equivalent mass " << y_b);
  CHECK(std::abs(y_a - y_b) < 1e-9 * y_b);
  CHECK(std::abs(ra.energy.external_work) < 1e-12);

  // Free beds (2D DEM) in both gears: each coupling moves with its own body and passes load.
  const SceneModel free_beds(base, [] {
    CoupledSceneOptions o;
    o.level = DamperLevel::kDem2d;
    return o;
  }());
  SceneRun f(free_beds);
  const SimulationResult rf = f.run(0.1);
  REQUIRE(rf.status.ok());
  CHECK(f.state().coupling.peak_angular_accel_rad_per_s2 > 0.0);
  CHECK(f.state().pinion_coupling.peak_angular_accel_rad_per_s2 > 0.0);
  // The pinion turns 37/31 times faster than the gear: its coupling saw its own motion.
  CHECK(f.state().pinion_coupling.last.rate ==
        Approx(f.state().coupling.last.rate * 37.0 / 31.0).epsilon(0.01));
  CHECK(rf.energy.external_work != 0.0);
  CHECK(rf.energy.relative_residual() < 2e-2);
}

TEST_CASE("coupled scene: beds settle at rest and spin up before t = 0, and the run's damper "
          "audit starts after that",
          "[scene][coupling]") {
  test::TempDir dir;
  SceneSpec spec = damprig::scene::test_support::light_scene(dir, 600.0);
  spec.damper.bed_settle_s = 0.02;
  spec.damper.run_up_s = 0.02;
  CoupledSceneOptions o;
  o.level = DamperLevel::kDem3d;
  const SceneModel scene(spec, o);
  SceneRun run(scene);
  CHECK(run.state().run_up_cpu_s > 0.0);
  // The run-up ends where the coupled run starts: at t = 0, the bed turning with its body.
  INFO(run.state().damper.status.message());
  REQUIRE(run.state().damper.status.ok());
  CHECK(run.state().damper.time_s == Approx(0.0).margin(1e-12));
  CHECK(run.state().damper.started);
  CHECK(run.state().run_up_energy.work_walls != 0.0);
  const SimulationResult r = run.run(0.02);
  REQUIRE(r.status.ok());
  const DemEnergy e = run.damper_energy();
  // Reported from t = 0: the run-up's work is not in it, and its audit still closes.
  CHECK(e.initial == Approx(run.state().run_up_energy.kinetic + run.state().run_up_energy.elastic));
  CHECK(std::abs(e.residual()) < 1e-2 * std::max(std::abs(e.work_walls), 1e-9));
  CHECK(r.energy.relative_residual() < 2e-2);
}
