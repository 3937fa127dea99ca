#include "damprig/gear/scene_spec.hpp"

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::gear;

TEST_CASE("scene spec: every shipped scene loads", "[gear]") {
  for (const char* name : {"chung2023", "xiao2021", "slug_rig", "minimal"}) {
    const auto path = test::source_dir() / "configs" / "scenes" / (std::string(name) + ".toml");
    INFO(path.string());
    const SceneSpec s = load_scene_file(path);
    CHECK(s.name == name);
  }
  const SceneSpec c = load_scene_file(test::source_dir() / "configs/scenes/chung2023.toml");
  CHECK(c.pinion.teeth == 31);
  CHECK(c.gear.teeth == 37);
  CHECK(c.mesh.module_m == Approx(0.005));
  CHECK(c.pinion.face_width_m == Approx(0.035));
  CHECK(c.operating.power_w == Approx(420.0));
  CHECK(c.damper.cavities.size() == 2);
  CHECK(c.mesh.backlash_m == Approx(2e-4));
}

TEST_CASE("scene spec: strict keys and ranges", "[gear]") {
  const std::string base = R"(
[pinion]
teeth = 31
face_width_mm = 30
[gear]
teeth = 37
face_width_mm = 30
[mesh]
module_mm = 5
[operating]
rpm = 600
)";
  CHECK_NOTHROW(load_scene(parse_config(base, "t.toml")));
  // A misspelt key is rejected with the nearest valid one.
  try {
    load_scene(parse_config(base + "load_torq_n_m = 3\n", "t.toml"));
    FAIL("expected ConfigError");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("load_torque_n_m") != std::string::npos);
  }
  // Out of range: negative face width names the key.
  ConfigDocument doc = parse_config(base, "t.toml");
  apply_override(doc, "gear.face_width_mm=-3");
  try {
    load_scene(doc);
    FAIL("expected ConfigError");
  } catch (const ConfigError& e) {
    CHECK(std::string(e.what()).find("face_width_mm") != std::string::npos);
  }
  // Overrides reach the spec in SI.
  ConfigDocument d2 = parse_config(base, "t.toml");
  apply_override(d2, "mesh.backlash_mm=0.25");
  CHECK(load_scene(d2).mesh.backlash_m == Approx(2.5e-4));
}
