// libFuzzer harness for the MAT reader: the input as a .mat file (v5, compressed v5 or the
// HDF5-based v7.3, damprig's own export or another program's) through read_recording. Any
// input either reads or throws a damprig::Error. Plain libFuzzer mutation of valid files.
#include <cstdint>
#include <filesystem>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/errors.hpp"
#include "fuzz_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static std::filesystem::path path;
  std::error_code ec;
  if (!path.empty()) std::filesystem::remove(path, ec);
  path = fuzz::fresh_name(fuzz::work_dir("mat"), "input", ".mat");  // v7.3 is HDF5
  fuzz::write_file(path, data, size);
  try {
    const auto rec = damprig::acquisition::read_recording(path);
    for (std::size_t c = 0; c < rec.data.n_channels(); ++c) {
      if (rec.data.channel(c).size() != rec.data.n_samples()) __builtin_trap();
    }
  } catch (const damprig::Error&) {
  }
  return 0;
}
