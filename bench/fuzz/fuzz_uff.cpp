// libFuzzer harness for the UFF reader: parse_uff on the bytes as they are, then
// uff_recording on what it returns. Any input either parses or throws a damprig::Error, and a
// parsed function holds exactly the values record 7 announces. Plain libFuzzer mutation of
// valid files, guided by uff.dict (the delimiter, dataset numbers, Fortran exponents).
#include <cstdint>
#include <string_view>

#include "damprig/acquisition/uff.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace acq = damprig::acquisition;
  static const bool quiet = (damprig::set_log_sink(nullptr), true);
  (void)quiet;
  std::vector<acq::UffFunction> functions;
  try {
    functions = acq::parse_uff(std::string_view(reinterpret_cast<const char*>(data), size),
                               "fuzz.uff");
  } catch (const damprig::Error&) {
    return 0;
  }
  for (const auto& f : functions) {
    if (f.n_points < 1 || f.re.size() != f.n_points) __builtin_trap();
    if (f.im.size() != (f.is_complex() ? f.n_points : 0)) __builtin_trap();
    if (f.x.size() != (f.even ? 0 : f.n_points)) __builtin_trap();
  }
  try {
    const auto rec = acq::uff_recording(functions, "fuzz.uff");
    if (rec.data.n_channels() == 0) __builtin_trap();
    for (std::size_t c = 0; c < rec.data.n_channels(); ++c) {
      if (rec.data.channel(c).size() != rec.data.n_samples()) __builtin_trap();
    }
  } catch (const damprig::Error&) {
  }
  return 0;
}
