#include "damprig/acquisition/campaign.hpp"

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>

#include <catch2/catch.hpp>

#include "damprig/acquisition/drivers.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/thread_pool.hpp"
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

TEST_CASE("campaign: an unpaced source records several trials at once, each file as alone",
          "[campaign][io]") {
  // A pool of 2 even on one core, so that the parallel path runs wherever the test does.
  ThreadPool::set_threads(2);
  test::TempDir dir;
  std::string text = kCampaign;
  text.replace(text.find("trials = 2"), 10, "trials = 3");
  auto spec = parse_campaign(parse_config(text, "sweep.toml"));
  DriverRegistry reg;
  register_acquisition_drivers(reg);
  auto run = [&](const std::string& sub, std::size_t threads, CampaignCallbacks cb) {
    spec.output_dir = dir / sub;
    return run_campaign(spec, reg, {}, cb, false, threads);
  };
  int done_calls = 0, last_done = 0;
  CampaignCallbacks counting;
  counting.on_trial_done = [&](std::size_t, int, int done, int total) {
    ++done_calls;
    last_done = done;
    CHECK(total == 6);
  };
  const auto one = run("one", 1, counting);
  CHECK(done_calls == 0);  // one at a time: the sequential path
  const auto two = run("two", 2, counting);
  CHECK(done_calls == 6);
  CHECK(last_done == 6);
  REQUIRE(one.trials.size() == 6);
  REQUIRE(two.trials.size() == 6);
  const auto m1 = read_manifest(one.manifest), m2 = read_manifest(two.manifest);
  REQUIRE(m2.trials.size() == 6);
  for (std::size_t i = 0; i < 6; ++i) {
    INFO("trial " << i);
    CHECK(m2.trials[i].file == m1.trials[i].file);  // campaign order, not finishing order
    CHECK(m2.trials[i].frames == m1.trials[i].frames);
    CHECK(m2.trials[i].stop == m1.trials[i].stop);
    const auto a = read_recording(m1.files()[i]), b = read_recording(m2.files()[i]);
    REQUIRE(a.data.n_samples() == b.data.n_samples());
    for (std::size_t c = 0; c < a.data.n_channels(); ++c) {
      const auto x = a.data.channel(c), y = b.data.channel(c);
      CHECK(std::equal(x.begin(), x.end(), y.begin()));
    }
    CHECK(b.meta.trial == a.meta.trial);
    CHECK(b.meta.condition_id == a.meta.condition_id);
  }

  // A stop raised when the first trial is in, with the second running: the running one
  // closes its file as interrupted, no new one starts, and the manifest lists exactly the
  // files on disk.
  std::atomic<bool> stop{false};
  RecorderOptions ro;
  ro.stop = &stop;
  CampaignCallbacks stopping;
  stopping.on_trial_done = [&](std::size_t, int, int done, int) {
    if (done == 1) stop = true;
  };
  spec.output_dir = dir / "stopped";
  const auto st = run_campaign(spec, reg, ro, stopping, false, 2);
  CHECK(st.interrupted);
  CHECK(st.trials.size() >= 1);
  CHECK(st.trials.size() < 6);
  const auto ms = read_manifest(st.manifest);
  CHECK(ms.trials.size() == st.trials.size());
  std::size_t on_disk = 0;
  for (const auto& e : std::filesystem::directory_iterator(spec.output_dir)) {
    on_disk += e.path().extension() == ".h5";
  }
  CHECK(on_disk == ms.trials.size());
  for (const auto& f : ms.files()) CHECK_NOTHROW(read_recording(f));
  ThreadPool::set_threads(0);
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
