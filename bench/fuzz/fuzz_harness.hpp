#pragma once
// What the file harnesses share: a private folder per fuzzing process for the files an input
// becomes, HDF5 and the log made quiet once, and the file write.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/log.hpp"

namespace fuzz {

/// <tmp>/damprig-fuzz-<target>-<pid>, emptied when first asked for. HDF5 errors are not
/// printed (they become damprig errors) and damprig's log goes nowhere, so a log shows only
/// libFuzzer's lines and the reports of findings.
inline const std::filesystem::path& work_dir(const char* target) {
  static const std::filesystem::path dir = [&] {
    damprig::acquisition::prepare_hdf5_for_process();
    damprig::set_log_sink(nullptr);
    const auto d = std::filesystem::temp_directory_path() /
                   (std::string("damprig-fuzz-") + target + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void write_file(const std::filesystem::path& path, const std::uint8_t* data,
                       std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace fuzz
