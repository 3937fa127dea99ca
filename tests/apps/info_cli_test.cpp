#include <filesystem>
#include <fstream>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

TEST_CASE("cli: info prints metadata, duration, channel summary and gaps", "[cli][io]") {
  TempDir dir;
  const auto h5 = (dir / "t.h5").string();
  REQUIRE(run_process({cli_path().string(), "generate", "-o", h5, "--duration", "1", "--rpm", "600",
                       "--teeth", "20", "--condition", "c-42"})
              .exit_code == 0);
  auto r = run_process({cli_path().string(), "info", h5});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("5120 frames x 3 channels at 5120 Hz = 1 s") != std::string::npos);
  CHECK(r.out.find("condition c-42") != std::string::npos);
  CHECK(r.out.find("mesh 200 Hz") != std::string::npos);
  CHECK(r.out.find("acc_x") != std::string::npos);
  CHECK(r.out.find("gaps       none") != std::string::npos);
}

TEST_CASE("cli: info reports NaN and Inf samples and gaps from a CSV", "[cli][io]") {
  TempDir dir;
  const auto csv = dir / "n.csv";
  {
    std::ofstream out(csv);
    out << "t_s,acc_x,acc_y,acc_z\n0,1,2,3\n0.001,nan,2,3\n0.002,inf,2,-3\n0.003,1,2,3\n";
  }
  auto r = run_process({cli_path().string(), "--json", "info", csv.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["sample_rate_hz"] == 1000.0);
  CHECK(j["nan_count"] == 1);
  CHECK(j["inf_count"] == 1);
  CHECK(j["nan_outside_gaps"] == 1);
  CHECK(j["channel_summary"][0]["nan_count"] == 1);
  CHECK(j["channel_summary"][0]["max"] == 1.0);
  CHECK(j["channel_summary"][2]["min"] == -3.0);
  auto t = run_process({cli_path().string(), "info", csv.string()});
  CHECK(t.out.find("non-finite 1 NaN outside declared gaps, 1 Inf") != std::string::npos);
}

TEST_CASE("cli: info shows the block table and the rate refitted from its host times",
          "[cli][io]") {
  TempDir dir;
  const auto h5 = (dir / "p.h5").string();
  // Paced: host read times follow the generator's (steady-clock) sample clock.
  REQUIRE(run_process({cli_path().string(), "--quiet", "record", "siggen://?paced=1&block=512",
                       "-o", h5, "--duration", "2"})
              .exit_code == 0);
  auto r = run_process({cli_path().string(), "info", h5});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("blocks     20 read from the driver; host clock ") != std::string::npos);
  auto j = run_process({cli_path().string(), "--json", "info", h5});
  REQUIRE(j.exit_code == 0);
  const auto b = nlohmann::json::parse(j.out)["block_table"];
  CHECK(b["n_blocks"] == 20);
  CHECK(b["source_paced"] == true);
  // 2 s of scheduling jitter bound the refit loosely; the rate is still the generator's.
  CHECK(b["host_fit"]["rate_hz"].get<double>() == Approx(5120.0).epsilon(0.01));
  CHECK_FALSE(b.contains("device_fit"));
  // A file written whole has no block table, and says so.
  const auto whole = (dir / "g.h5").string();
  REQUIRE(run_process({cli_path().string(), "generate", "-o", whole, "--duration", "1"})
              .exit_code == 0);
  auto g = run_process({cli_path().string(), "info", whole});
  CHECK(g.out.find("blocks     none listed") != std::string::npos);
}
