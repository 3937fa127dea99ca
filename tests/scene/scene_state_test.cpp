// One compiled scene, one copyable state: snapshots resume bit for bit at every level, and
// every command that runs a particle scene (simulate, the convergence sweep, calibrate) sees
// the same beads.
#include <catch2/catch.hpp>

#include <cstring>
#include <fstream>

#include "damprig/analysis/procedure.hpp"
#include "damprig/analysis/profile.hpp"
#include "damprig/calibration/scene_simulator.hpp"
#include "damprig/common/config.hpp"
#include "damprig/gear/convergence.hpp"
#include "damprig/scene/coupled_scene.hpp"
#include "damprig/scene/damper_convergence.hpp"
#include "scene_test_support.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::gear;
using namespace damprig::damper;
using namespace damprig::scene;
using damprig::scene::test_support::light_scene;

namespace {

bool same_bits(const SignalBlock& a, const SignalBlock& b) {
  if (a.n_channels() != b.n_channels() || a.n_samples() != b.n_samples()) return false;
  for (std::size_t c = 0; c < a.n_channels(); ++c) {
    if (std::memcmp(a.channel(c).data(), b.channel(c).data(), a.n_samples() * sizeof(double))) {
      return false;
    }
  }
  return true;
}

// Samples [from, from + n) of a whole run's channel block, as a block.
SignalBlock slice(const SignalBlock& whole, std::size_t from, std::size_t n) {
  SignalBlock out(whole.channels(), n, whole.sample_rate_hz(),
                  whole.first_sample_index() + static_cast<std::int64_t>(from));
  for (std::size_t c = 0; c < whole.n_channels(); ++c) {
    std::memcpy(out.channel(c).data(), whole.channel(c).data() + from, n * sizeof(double));
  }
  return out;
}

}  // namespace

TEST_CASE("scene state: a copied run resumes bit for bit at every level", "[scene]") {
  test::TempDir dir;
  const SceneSpec spec = light_scene(dir);
  for (DamperLevel level :
       {DamperLevel::kNone, DamperLevel::kLockedBed, DamperLevel::kPlasticSlug,
        DamperLevel::kFrictionPendulum, DamperLevel::kEffectiveMass, DamperLevel::kDem3d}) {
    CoupledSceneOptions o;
    o.level = level;
    const SceneModel model(spec, o);
    INFO(damper_level_name(level));
    REQUIRE(model.level() == level);
    REQUIRE((model.kernel() != nullptr) == model.has_particles());

    // One run straight through (the kernel on a state), and one stopped after 37 samples,
    // copied, and both copies continued (through the SceneRun owner): all three agree to the
    // bit, beads and coupling included.
    const std::int64_t n = model.model().record_samples, head = 37;
    SceneState whole = start_state(model);
    SignalBlock all;
    REQUIRE(step(model, whole, n, all).ok());

    SceneRun first(model);
    SignalBlock a;
    REQUIRE(first.advance(head, a).ok());
    SceneRun snapshot = first;  // the copy
    SignalBlock b1, b2;
    REQUIRE(first.advance(n - head, b1).ok());
    REQUIRE(snapshot.advance(n - head, b2).ok());
    CHECK(same_bits(a, slice(all, 0, static_cast<std::size_t>(head))));
    CHECK(same_bits(b1, b2));
    CHECK(same_bits(b1, slice(all, static_cast<std::size_t>(head),
                              static_cast<std::size_t>(n - head))));
    CHECK(b2.first_sample_index() == all.first_sample_index() + head);
    if (model.kernel() != nullptr) {
      const DemEnergy e1 = first.damper_energy();
      const DemEnergy e2 = snapshot.damper_energy();
      const DemEnergy ew = damper_energy(*model.kernel(), whole.damper);
      CHECK(e1.dissipated() == e2.dissipated());
      CHECK(e1.dissipated() == ew.dissipated());
      CHECK(e1.kinetic == ew.kinetic);
    }
  }
}

TEST_CASE(
    "scene state: a stopped damper stops the run with its cause, and a state of another "
    "level is refused, not read",
    "[scene]") {
  test::TempDir dir;
  const SceneSpec spec = light_scene(dir);
  CoupledSceneOptions o;
  o.level = DamperLevel::kFrictionPendulum;
  const SceneModel pendulum(spec, o);
  o.level = DamperLevel::kPlasticSlug;
  const SceneModel slug(spec, o);
  // The slug's state under the pendulum's kernel: the damper stops with a status naming the
  // mismatch, and the scene's step says so with the scene and level; nothing throws.
  SceneState wrong = start_state(pendulum);
  wrong.damper = slug.kernel()->initial_state();
  SignalBlock out;
  const Status st = step(pendulum, wrong, 50, out);
  REQUIRE_FALSE(st.ok());
  CHECK(st.cause() == "state_mismatch");
  CHECK_THAT(st.message(), Catch::Contains("pendulum") && Catch::Contains("scene '"));
  // Every later call returns the same status.
  CHECK(step(pendulum, wrong, 10, out).message() == st.message());
}

TEST_CASE("one path: simulate, the convergence sweep and calibrate see the same beads",
          "[scene][calibration]") {
  test::TempDir dir;
  SceneSpec spec = light_scene(dir);
  spec.damper.level = "pendulum";
  const double duration_s = 0.04;
  const std::uint64_t seed = 7;

  // calibrate: the rig simulator of a calibration scene over the same gear scene and beads.
  const auto cal_path = dir / "cal.toml";
  std::ofstream(cal_path) << "[calibration]\n"
                          << "gear_scene = \""
                          << (test::source_dir() / "configs/scenes/chung2023.toml").generic_string()
                          << "\"\n"
                          << "damper = \"" << spec.damper.dem.generic_string() << "\"\n"
                          << "duration_s = " << duration_s << "\n"
                          << "scene_set = [\"run.settle_s=0.02\"]\n"
                          << "profile_set = [\"segment.duration_s=0.03\", \"welch.nperseg=64\", "
                             "\"welch.noverlap=32\"]\n"
                          << "features = [\"radial_rms\"]\n"
                          << "rpm = [600.0]\n";
  const ConfigDocument cal = load_config_file(cal_path);
  calibration::SceneSimulatorOptions so;
  so.level = "pendulum";
  so.scene_path = cal_path;
  const auto choice = calibration::make_scene_simulator(cal, so);
  REQUIRE(choice.level == "pendulum");
  const auto ev = choice.simulator->evaluate({}, seed);
  REQUIRE(ev.status.ok());
  REQUIRE(ev.features.size() == 1);

  // simulate: the scene as `damprig simulate --seed 7` builds it (the calibration's own
  // overrides: particles on the gear, the selector's tolerance, speed, duration, seed).
  ConfigDocument doc = load_config_file(test::source_dir() / "configs/scenes/chung2023.toml");
  SceneOverrides ov;
  ov.rpm = 600.0;
  ov.duration_s = duration_s;
  ov.seed = seed;
  ov.set = {"run.settle_s=0.02", "damper.kind=\"particles\"", "damper.body=\"gear\"",
            "damper.tolerance=0.05", "damper.level=\"pendulum\""};
  apply_scene_overrides(doc, ov);
  SceneSpec sim_spec = load_scene(doc);
  sim_spec.damper.dem = spec.damper.dem;
  const SceneModel scene(sim_spec);
  REQUIRE(scene.level() == DamperLevel::kFrictionPendulum);
  const SimulationResult r = SceneRun(scene).run();
  REQUIRE(r.status.ok());
  ConfigDocument profile_doc =
      parse_config(analysis::builtin_chung2023_text(), "builtin:chung2023");
  for (const char* s : {"segment.duration_s=0.03", "welch.nperseg=64", "welch.noverlap=32"}) {
    apply_override(profile_doc, s);
  }
  const auto profile = analysis::load_profile(profile_doc);
  Recording rec;
  rec.data = r.acceleration;
  rec.meta = scene_recording_meta(scene, doc);
  double simulate_rms = 0;
  for (const auto& [name, v] : analysis::analyze_recording(profile, rec, "sim").scalar_metrics()) {
    if (name == "radial_rms") simulate_rms = v;
  }
  CHECK(ev.features[0] == simulate_rms);  // the same run, bit for bit

  // The convergence sweep's reference at the scene's numerics is that run too.
  const auto conv = run_convergence(sim_spec, {{"rk4 T_min/20", "rk4", 1, 20, 0}});
  const SceneModel ref(configure_numerics(steady_operating_point(sim_spec), conv.reference));
  CHECK(housing_measures(ref.model(), SceneRun(ref).run().acceleration).radial_rms ==
        conv.reference_rms);
  CHECK(conv.damper_level == "pendulum");

  // Without beads every path gives another number: none of them dropped the beads.
  SceneSpec none = sim_spec;
  none.damper.kind = "none";
  const SceneModel bare(none);
  const SimulationResult rb = SceneRun(bare).run();
  Recording rec_b;
  rec_b.data = rb.acceleration;
  rec_b.meta = rec.meta;
  double bare_rms = 0;
  for (const auto& [name, v] :
       analysis::analyze_recording(profile, rec_b, "bare").scalar_metrics()) {
    if (name == "radial_rms") bare_rms = v;
  }
  CHECK(bare_rms != simulate_rms);
}
