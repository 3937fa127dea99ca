// libFuzzer harness for damprig's HDF5 reader: the input as a .h5 file through read_recording
// (a damprig recording, a crashed or unclosed one read as SWMR, or a foreign file read from
// its samples dataset) and read_block_table. Any input either reads or throws a
// damprig::Error. The custom mutator (hdf5_mutator.hpp) keeps the HDF5 signature and the
// metadata checksums valid, so mutations reach the decoders and damprig's layout checks
// instead of stopping at a checksum; FUZZ_MUTATOR=plain uses libFuzzer's own mutations only.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/errors.hpp"
#include "fuzz_harness.hpp"
#include "hdf5_mutator.hpp"

namespace {

const bool kPlain = [] {
  const char* m = std::getenv("FUZZ_MUTATOR");
  return m != nullptr && std::strcmp(m, "plain") == 0;
}();

}  // namespace

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size,
                                               std::size_t max_size, unsigned int seed) {
  if (kPlain) return LLVMFuzzerMutate(data, size, max_size);
  return fuzz_hdf5::mutate(data, size, max_size, seed, 0.1);
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static std::filesystem::path path;
  std::error_code ec;
  if (!path.empty()) std::filesystem::remove(path, ec);
  path = fuzz::fresh_name(fuzz::work_dir("hdf5"), "input", ".h5");
  fuzz::write_file(path, data, size);
  try {
    const auto rec = damprig::acquisition::read_recording(path);
    // What was read is what the dataset holds: one value per row and channel.
    for (std::size_t c = 0; c < rec.data.n_channels(); ++c) {
      if (rec.data.channel(c).size() != rec.data.n_samples()) __builtin_trap();
    }
  } catch (const damprig::Error&) {
  }
  try {
    const auto table = damprig::acquisition::read_block_table(path);
    for (const auto& b : table.blocks) {
      if (b.length <= 0) __builtin_trap();  // read_blocks never returns an empty block
    }
  } catch (const damprig::Error&) {
  }
  return 0;
}
