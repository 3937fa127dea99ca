#include <fstream>
#include <string>

#include <catch2/catch.hpp>

#include "damprig/calibration/evaluation_log.hpp"
#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::calibration;

namespace {
EvaluationRecord record(std::int64_t id) {
  EvaluationRecord r;
  r.id = id;
  r.theta = {0.1 + 1.0 / 3.0, 0.7};
  r.seed = 0xfedcba9876543210ULL;
  r.features = {1.0 / 7.0, 2e-300, 12345.678};
  r.wall_time_s = 0.25;
  r.worker = "thread 1";
  return r;
}
}  // namespace

TEST_CASE("log records round-trip bit for bit", "[calibration][io]") {
  const auto r = record(3);
  const auto back = record_from_json_line(record_to_json_line(r));
  CHECK(back.id == 3);
  CHECK(back.theta == r.theta);
  CHECK(back.seed == r.seed);
  CHECK(back.features == r.features);
  CHECK(back.ok);
  CHECK_THROWS_AS(record_from_json_line("{\"id\": 1}"), DataError);
}

TEST_CASE("a resumed log offers every record and refuses another problem", "[calibration][io]") {
  test::TempDir dir;
  const auto path = dir / "evals.jsonl";
  {
    EvaluationLog log(path, "problem-A", false);
    log.append(record(0));
    log.append(record(1));
  }
  {
    EvaluationLog log(path, "problem-A", true);
    CHECK(log.reused_count() == 2);
    REQUIRE(log.find(1) != nullptr);
    CHECK(log.find(1)->features == record(1).features);
    CHECK(log.find(2) == nullptr);
    log.append(record(2));
  }
  {
    EvaluationLog log(path, "problem-A", true);
    CHECK(log.reused_count() == 3);
  }
  CHECK_THROWS_AS(EvaluationLog(path, "problem-B", true), ConfigError);
  // Without resume the log starts afresh.
  EvaluationLog fresh(path, "problem-B", false);
  CHECK(fresh.reused_count() == 0);
}

TEST_CASE("a torn last line is dropped with a warning and cut from the file", "[calibration][io]") {
  test::TempDir dir;
  const auto path = dir / "evals.jsonl";
  {
    EvaluationLog log(path, "p", false);
    log.append(record(0));
  }
  { std::ofstream(path, std::ios::app) << "{\"type\":\"evaluation\",\"id\":1,\"the"; }
  {
    test::ExpectWarnings w;
    EvaluationLog log(path, "p", true);
    CHECK(log.reused_count() == 1);
    REQUIRE(w.messages().size() == 1);
    CHECK(w.messages()[0].find("torn") != std::string::npos);
    log.append(record(1));
  }
  EvaluationLog again(path, "p", true);
  CHECK(again.reused_count() == 2);
}
