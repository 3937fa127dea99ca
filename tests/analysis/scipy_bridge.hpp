#pragma once
// Runs tests/analysis/scipy_reference.py once for a batch of tasks and reads the results.
// Data travels as raw little-endian float64 files in a TempDir.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace damprig::test {

inline void write_f64(const std::filesystem::path& p, const std::vector<double>& v) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * 8));
}

inline std::vector<double> read_f64(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary | std::ios::ate);
  REQUIRE(in.good());
  const auto n = static_cast<std::size_t>(in.tellg()) / 8;
  std::vector<double> v(n);
  in.seekg(0);
  in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * 8));
  return v;
}

/// A batch of scipy tasks sharing one interpreter start.
class ScipyJob {
 public:
  ScipyJob() : dir_("damprig-scipy") {}
  /// Stores an input array under `name` for tasks to reference.
  void input(const std::string& name, const std::vector<double>& v) { write_f64(dir_ / name, v); }
  /// Adds a task (see scipy_reference.py); its "out" names the result.
  void task(nlohmann::json t) { tasks_.push_back(std::move(t)); }
  /// Runs the batch; fails the test if Python fails.
  void run() {
    std::ofstream(dir_ / "job.json") << tasks_.dump();
    const auto script = source_dir() / "tests" / "analysis" / "scipy_reference.py";
    auto r = run_process({system_python(), script.string(), (dir_ / "job.json").string()});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    std::ifstream v(dir_ / "version.txt");
    std::getline(v, version_);
  }
  std::vector<double> output(const std::string& name) const { return read_f64(dir_ / name); }
  const std::string& scipy_version() const { return version_; }

 private:
  TempDir dir_;
  nlohmann::json tasks_ = nlohmann::json::array();
  std::string version_;
};

/// max |a - b| / max |b| (0 if both are zero).
inline double max_rel_diff(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double d = 0.0, s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    d = std::max(d, std::abs(a[i] - b[i]));
    s = std::max(s, std::abs(b[i]));
  }
  const double r = s > 0 ? d / s : d;
  // DAMPRIG_REPORT_DIFF=1 prints each comparison, to quote observed errors in docs.
  if (std::getenv("DAMPRIG_REPORT_DIFF")) std::fprintf(stderr, "max_rel_diff %.3g\n", r);
  return r;
}

}  // namespace damprig::test
