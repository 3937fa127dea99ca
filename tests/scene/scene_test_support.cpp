#include "scene_test_support.hpp"

#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>

#include "damprig/common/config.hpp"

namespace damprig::scene::test_support {

using namespace damprig::gear;
namespace test = damprig::test;

SceneSpec light_scene(const test::TempDir& dir, double rpm) {
  std::ifstream in(test::source_dir() / "configs/dampers/chung_gear_set.toml");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const auto at = s.find("fill_ratio = 0.36");
  REQUIRE(at != std::string::npos);
  s.replace(at, std::string("fill_ratio = 0.36").size(), "bead_count = 4");
  const auto path = dir / "light.toml";
  std::ofstream(path) << s;
  ConfigDocument doc = load_config_file(test::source_dir() / "configs/scenes/chung2023.toml");
  SceneOverrides ov;
  ov.rpm = rpm;
  ov.duration_s = 0.02;
  ov.set = {"damper.kind=\"particles\"", "run.settle_s=0.02"};
  apply_scene_overrides(doc, ov);
  SceneSpec spec = load_scene(doc);
  spec.damper.dem = path;
  spec.damper.body = "gear";  // the light bed fills the driven gear's holes only
  return spec;
}

}  // namespace damprig::scene::test_support
