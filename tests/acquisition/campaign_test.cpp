#include "damprig/acquisition/campaign.hpp"

#include <fstream>

#include <catch2/catch.hpp>

#include "damprig/acquisition/drivers.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::acquisition;
using Catch::Matchers::Contains;

namespace {
const char* kCampaign = R"(name = "sweep"
source = "siggen://?rpm={rpm}&seed={seed}"
trials = 2
trial_duration_s = 0.5
operator = "tester"

[rig]
id = "bench1"
pinion_teeth = 31
gear_teeth = 37

[[conditions]]
id = "eq600"
rpm = 600
baseline = true
[conditions.damper]
kind = "equivalent_mass"
fill_ratio = 0.36

[[conditions]]
id = "pd600"
rpm = 600
[conditions.damper]
kind = "particles"
material = "steel"
bead_diameter_m = 0.003
fill_ratio = 0.36
holes = 6
)";
}  // namespace

TEST_CASE("campaign: conditions x trials, consistent names, manifest and metadata",
          "[campaign][io]") {
  test::TempDir dir;
  auto doc = parse_config(kCampaign, "sweep.toml");
  auto spec = parse_campaign(doc);
  spec.output_dir = dir / "out";
  CHECK(source_sets_condition(spec));
  CHECK(source_for(spec, 1, 2) == "siggen://?rpm=600&seed=1003");
  DriverRegistry reg;
  register_acquisition_drivers(reg);
  int trials_started = 0;
  CampaignCallbacks cb;
  cb.on_trial = [&](std::size_t, int, int total) {
    ++trials_started;
    CHECK(total == 4);
  };
  cb.confirm_condition = [](const CampaignCondition&) {
    FAIL("a source that sets the condition needs no operator");
    return false;
  };
  auto res = run_campaign(spec, reg, {}, cb);
  CHECK(trials_started == 4);
  REQUIRE(res.trials.size() == 4);
  CHECK(res.trials[3].file == "sweep_pd600_trial02.h5");
  auto m = read_manifest(res.manifest);
  CHECK(m.files().size() == 4);
  CHECK(m.baselines() == std::vector<std::string>{"eq600"});
  REQUIRE(m.conditions.size() == 2);
  CHECK(m.conditions[1].damper.holes == 6);
  auto rec = read_recording(m.files()[3]);
  CHECK(rec.data.n_samples() == 2560);
  CHECK(rec.meta.campaign == "sweep");
  CHECK(rec.meta.condition_id == "pd600");
  CHECK(rec.meta.trial == 2);
  CHECK(rec.meta.damper.material == "steel");
  CHECK(rec.meta.gears.gear_teeth == 37);
  CHECK(rec.meta.operator_name == "tester");
  CHECK(rec.meta.config_toml.find("[[conditions]]") != std::string::npos);
  // Trials of one condition differ (seeded per trial), like repeats on a real bench.
  auto other = read_recording(m.files()[2]);
  CHECK(other.data.channel(0)[100] != rec.data.channel(0)[100]);
  // Running again into the same directory refuses before recording anything.
  CHECK_THROWS_WITH(run_campaign(spec, reg, {}, cb), Contains("never overwritten"));
}

TEST_CASE("campaign: a source that cannot set the condition asks the operator", "[campaign][io]") {
  test::TempDir dir;
  std::string text = kCampaign;
  text.replace(text.find("siggen://?rpm={rpm}&seed={seed}"), 31, "siggen://?seed={seed}");
  auto spec = parse_campaign(parse_config(text, "manual.toml"));
  spec.output_dir = dir / "manual";
  CHECK_FALSE(source_sets_condition(spec));
  DriverRegistry reg;
  register_acquisition_drivers(reg);
  std::vector<std::string> asked;
  CampaignCallbacks cb;
  cb.confirm_condition = [&](const CampaignCondition& c) {
    asked.push_back(c.id);
    return c.id != "pd600";  // the operator stops before the second condition
  };
  auto res = run_campaign(spec, reg, {}, cb);
  CHECK(asked == std::vector<std::string>{"eq600", "pd600"});
  CHECK(res.interrupted);
  CHECK(res.trials.size() == 2);
  CHECK(read_manifest(res.manifest).trials.size() == 2);
}

TEST_CASE("campaign files are validated strictly", "[campaign]") {
  auto bad = [](std::string from, std::string to) {
    std::string t = kCampaign;
    t.replace(t.find(from), from.size(), to);
    return parse_config(t, "c.toml");
  };
  CHECK_THROWS_WITH(parse_campaign(bad("trials = 2", "trails = 2")),
                    Contains("did you mean 'trials'?"));
  CHECK_THROWS_WITH(parse_campaign(bad("{seed}", "{sede}")),
                    Contains("unknown placeholder {sede}"));
  CHECK_THROWS_WITH(parse_campaign(bad("id = \"pd600\"", "id = \"eq600\"")),
                    Contains("used twice"));
  CHECK_THROWS_WITH(parse_campaign(bad("fill_ratio = 0.36\nholes", "fill_ratio = 1.5\nholes")),
                    Contains("must be in [0, 1]"));
  CHECK_THROWS_AS(read_manifest("/nonexistent/campaign.json"), IoError);
}
