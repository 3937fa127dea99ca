// libFuzzer harness for the file readers: the bytes are written to a temporary file with the
// extension named by FUZZ_EXT (csv or wav) and read back. With FUZZ_EXT=sidecar the bytes are
// the JSON sidecar of a fixed, valid 4-row CSV instead (the sidecar parser reads what a user
// or another program left beside a WAV/FLAC/CSV file). Any input either reads or throws a
// damprig::Error; a crash, a sanitizer report or another exception type is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"

namespace {

struct Target {
  std::string data;    // file handed to read_recording
  std::string fuzzed;  // file that receives the input bytes
};

void write_file(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

Target make_target() {
  const char* env = std::getenv("FUZZ_EXT");
  const std::string ext = env ? env : "csv";
  damprig::set_log_sink(nullptr);
  const std::string base = "/tmp/damprig-fuzz-" + std::to_string(::getpid());
  if (ext == "sidecar") {
    Target t{base + ".csv", base + ".csv.json"};
    const std::string csv =
        "t_s,acc_x,acc_y,acc_z\n0,1,2,3\n0.001,4,5,6\n0.002,7,8,9\n0.003,1,2,3\n";
    write_file(t.data, reinterpret_cast<const std::uint8_t*>(csv.data()), csv.size());
    return t;
  }
  return {base + "." + ext, base + "." + ext};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Target target = make_target();
  write_file(target.fuzzed, data, size);
  try {
    auto rec = damprig::acquisition::read_recording(target.data);
    (void)rec;
  } catch (const damprig::Error&) {
  }
  return 0;
}
