// A recording stopped by a full disk (the file-size limit: the same failed write) and one
// killed with SIGKILL, through the CLI: one damprig message and no library noise, `info`
// pointing to recover, `recover` writing a clean file and never touching the damaged one.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace recover_cli {

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

int lines(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

}  // namespace recover_cli

TEST_CASE("cli recover: a recording cut by a full disk says so once and is recovered",
          "[cli][io][recover]") {
  namespace rc = recover_cli;
  TempDir dir;
  const auto rec = dir / "full.h5";
  // The storage reserve is lowered to one byte so that the write fails, as when another
  // process fills the disk between two checks; SIGXFSZ is ignored as a disk has no signal.
  const std::string cmd =
      "trap '' XFSZ; ulimit -f 600; exec '" + cli_path().string() +
      "' record 'siggen://?rpm=600&teeth=31' -o '" + rec.string() +
      "' --duration 60 --storage-reserve 1";
  const auto r = run_process({"/bin/sh", "-c", cmd});
  INFO(r.err);
  CHECK(r.exit_code == 4);
  CHECK(rc::has(r.err, "recording stopped: the file-size limit was reached"));
  CHECK(rc::has(r.err, "damprig recover"));
  CHECK(!rc::has(r.err, "HDF5"));
  CHECK(!rc::has(r.err, "infinite loop"));
  CHECK(rc::lines(r.err) == 1);
  REQUIRE(std::filesystem::exists(rec));

  const auto info = run_process({cli_path().string(), "info", rec.string()});
  CHECK(info.exit_code == 4);
  CHECK(rc::has(info.err, "truncated"));
  CHECK(rc::has(info.err, "damprig recover"));
  CHECK(!rc::has(info.err, "HDF5-DIAG"));

  const auto size_before = std::filesystem::file_size(rec);
  const auto out = dir / "recovered.h5";
  const auto rec_run =
      run_process({cli_path().string(), "--json", "recover", rec.string(), "-o", out.string()});
  INFO(rec_run.err);
  REQUIRE(rec_run.exit_code == 0);
  const auto j = nlohmann::json::parse(rec_run.out);
  CHECK(j["state"] == "truncated");
  CHECK(j["rows_recovered"].get<long>() > 5120);
  CHECK(j["rows_recovered"].get<long>() + j["rows_lost"].get<long>() ==
        j["rows_committed"].get<long>());
  CHECK(std::filesystem::file_size(rec) == size_before);

  // The recovered file analyses, with its mesh orders (siggen wrote rpm and teeth).
  const auto a = run_process({cli_path().string(), "-q", "--json", "analyze", out.string(), "--set",
                              "segment.duration_s=2"});
  INFO(a.err);
  REQUIRE(a.exit_code == 0);
  const auto aj = nlohmann::json::parse(a.out);
  CHECK(!aj["recordings"][0]["gmf_harmonics"].empty());

  // Never over the damaged file, never over an existing output without --force (exit 4, as
  // every refused output).
  CHECK(run_process({cli_path().string(), "recover", rec.string(), "-o", rec.string()}).exit_code ==
        4);
  CHECK(run_process({cli_path().string(), "recover", rec.string(), "-o", out.string()}).exit_code ==
        4);
  CHECK(run_process({cli_path().string(), "-q", "recover", rec.string(), "-o", out.string(), "-f"})
            .exit_code == 0);
}

TEST_CASE("cli recover: a paced recording killed with SIGKILL", "[cli][io][recover]") {
  namespace rc = recover_cli;
  TempDir dir;
  const auto rec = dir / "killed.h5";
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    ::execl(cli_path().c_str(), "damprig", "-q", "record", "siggen://?rpm=600&teeth=31&paced=1",
            "-o", rec.c_str(), "--duration", "60", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // About 2.5 s of a paced recording: two commits of one second each at least.
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  REQUIRE(::kill(child, SIGKILL) == 0);
  int status = 0;
  ::waitpid(child, &status, 0);
  REQUIRE(WIFSIGNALED(status));

  const auto info = run_process({cli_path().string(), "info", rec.string()});
  CHECK(info.exit_code == 0);
  CHECK(rc::has(info.err, "not closed cleanly"));
  CHECK(rc::has(info.err, "damprig recover"));

  const auto out = dir / "recovered.h5";
  const auto r =
      run_process({cli_path().string(), "--json", "recover", rec.string(), "-o", out.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["state"] == "unclosed");
  CHECK(j["rows_lost"] == 0);
  CHECK(j["rows_recovered"].get<long>() >= 5120);
  CHECK(j["blocks_recovered"].get<long>() > 0);
  // The recovered file is clean: info prints no warning about it.
  const auto clean = run_process({cli_path().string(), "info", out.string()});
  CHECK(clean.exit_code == 0);
  CHECK(!rc::has(clean.err, "not closed cleanly"));
  CHECK(rc::has(clean.out, "recovery.state = unclosed"));
}
