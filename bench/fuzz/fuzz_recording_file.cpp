// libFuzzer harness for the file readers: the bytes are written to a temporary file with the
// extension named by FUZZ_EXT (csv or wav) and read back. Any input either reads or throws a
// damprig::Error; a crash, a sanitizer report or another exception type is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = [] {
    const char* ext = std::getenv("FUZZ_EXT");
    damprig::set_log_sink(nullptr);
    return "/tmp/damprig-fuzz-" + std::to_string(::getpid()) + "." + (ext ? ext : "csv");
  }();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    auto rec = damprig::acquisition::read_recording(path);
    (void)rec;
  } catch (const damprig::Error&) {
  }
  return 0;
}
