// libFuzzer harness for recover_recording on damaged recordings: mutated and, mostly,
// truncated at random lengths (the damage a full disk, a file-size limit or a killed writer
// leaves). Any input either recovers or throws a damprig::Error; when it recovers, the output
// must read back with read_recording and read_block_table without throwing, hold the rows
// the report names, and nothing else may be left in the folder (the working copy and the
// temporary output are removed on every path). On failure no output may exist. Outputs are
// removed between inputs, and every input gets new file names. The mutator is
// hdf5_mutator.hpp, with half of the mutations truncating.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/recover.hpp"
#include "damprig/common/errors.hpp"
#include "fuzz_harness.hpp"
#include "hdf5_mutator.hpp"

namespace {

const bool kPlain = [] {
  const char* m = std::getenv("FUZZ_MUTATOR");
  return m != nullptr && std::strcmp(m, "plain") == 0;
}();

[[noreturn]] void finding(const char* what, const std::string& detail) {
  std::fprintf(stderr, "==recover-harness== %s: %s\n", what, detail.c_str());
  std::abort();
}

// Everything in the folder except the input itself.
std::string leftovers(const std::filesystem::path& dir, const std::filesystem::path& input) {
  std::string out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path() == input) continue;
    out += e.path().filename().string() + " ";
  }
  return out;
}

}  // namespace

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size,
                                               std::size_t max_size, unsigned int seed) {
  if (kPlain) return LLVMFuzzerMutate(data, size, max_size);
  return fuzz_hdf5::mutate(data, size, max_size, seed, 1.0);
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace acq = damprig::acquisition;
  static const auto& dir = fuzz::work_dir("recover");
  // New names for every input (fuzz_harness.hpp says why): the working copy recovery makes is
  // named after the output.
  static std::filesystem::path input;
  std::error_code ec;
  if (!input.empty()) std::filesystem::remove(input, ec);
  input = fuzz::fresh_name(dir, "damaged", ".h5");
  const auto output = fuzz::fresh_name(dir, "recovered", ".h5");
  fuzz::write_file(input, data, size);
  acq::RecoveryReport rep;
  try {
    rep = acq::recover_recording(input, output);
  } catch (const damprig::Error& e) {
    if (const auto left = leftovers(dir, input); !left.empty()) {
      finding("files left after a failed recovery", left + "(" + e.what() + ")");
    }
    return 0;
  }
  if (rep.state != "clean" && rep.state != "unclosed" && rep.state != "truncated") {
    finding("unknown state", rep.state);
  }
  if (rep.rows_recovered < 0 || rep.rows_lost < 0 ||
      rep.rows_recovered + rep.rows_lost != rep.rows_committed) {
    finding("inconsistent row counts", std::to_string(rep.rows_recovered) + " + " +
                                           std::to_string(rep.rows_lost) + " != " +
                                           std::to_string(rep.rows_committed));
  }
  try {
    const auto rec = acq::read_recording(output);
    if (static_cast<std::int64_t>(rec.data.n_samples()) != rep.rows_recovered) {
      finding("the output holds another row count than the report",
              std::to_string(rec.data.n_samples()) + " vs " + std::to_string(rep.rows_recovered));
    }
    (void)acq::read_block_table(output);
  } catch (const damprig::Error& e) {
    finding("the recovered output does not read back", e.what());
  }
  std::filesystem::remove(output, ec);
  if (const auto left = leftovers(dir, input); !left.empty()) {
    finding("files left after a recovery", left);
  }
  return 0;
}
