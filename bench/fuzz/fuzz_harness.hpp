#pragma once
// What the file harnesses share: a private folder per fuzzing process for the files an input
// becomes, HDF5 and the log made quiet once, and the file write.
#include <hdf5.h>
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
    // HDF5's free lists keep what they free without a size limit: every file open allocates
    // and clears a metadata cache of about a megabyte, which ASan's allocator would otherwise
    // map afresh each time (two thirds of an execution went to its page faults).
    H5set_free_list_limits(-1, -1, -1, -1, -1, -1);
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

/// A file name of the work folder not used before: "<stem>-<n><ext>". libhdf5 recognises a
/// file it still holds open (one it could not close after a damaged input) by device and
/// inode and shares what it cached from it with a new open, so one path rewritten for every
/// input would let one input's metadata leak into the next, a crash no single input causes.
/// A new name, with the previous file removed, is a new inode.
inline std::filesystem::path fresh_name(const std::filesystem::path& dir, const std::string& stem,
                                        const std::string& ext) {
  static std::uint64_t n = 0;
  return dir / (stem + "-" + std::to_string(n++) + ext);
}

}  // namespace fuzz
