#include "cli_outputs.hpp"

#include <array>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"

namespace damprig::cli {

namespace fs = std::filesystem;

OutputKind existing_file_kind(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, 12> head{};
  in.read(head.data(), head.size());
  const auto n = static_cast<std::size_t>(in.gcount());
  auto starts = [&](const char* sig, std::size_t len, std::size_t at = 0) {
    return n >= at + len && std::memcmp(head.data() + at, sig, len) == 0;
  };
  // A user block may move the HDF5 superblock, but damprig and the common writers put it at 0.
  if (starts("\x89HDF\r\n\x1a\n", 8)) return OutputKind::kRecording;
  if (starts("RIFF", 4) && starts("WAVE", 4, 8)) return OutputKind::kRecording;
  if (starts("RF64", 4) || starts("fLaC", 4)) return OutputKind::kRecording;
  return OutputKind::kDocument;
}

OutputKind document_or_recording(const std::string& path) {
  const auto ext = fs::path(path).extension().string();
  for (const char* d : {".json", ".csv", ".html", ".htm", ".toml", ".md", ".txt"}) {
    if (ext == d) return OutputKind::kDocument;
  }
  return OutputKind::kRecording;
}

void guard_output(const std::string& out, OutputKind kind, const std::vector<fs::path>& inputs,
                  bool force) {
  if (out == "-") return;
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  for (const auto& in : inputs) {
    std::error_code eq;
    if (fs::equivalent(in, out, eq)) {
      throw IoError(
          fmt::format("{}: is also an input of this command; it is never written over "
                      "(choose another output path)",
                      out));
    }
  }
  if (fs::is_directory(out, ec)) {
    throw IoError(fmt::format("{}: is a folder; name a file to write", out));
  }
  const OutputKind found = existing_file_kind(out);
  if (found == OutputKind::kRecording && kind != OutputKind::kRecording) {
    throw IoError(
        fmt::format("{}: holds a recording; a report is never written over one, even "
                    "with --force (choose another output path)",
                    out));
  }
  if (!force) {
    throw IoError(kind == OutputKind::kRecording
                      ? fmt::format("{}: exists; recorded data is never overwritten (pass --force "
                                    "to replace it)",
                                    out)
                      : fmt::format("{}: exists; pass --force to replace it", out));
  }
}

}  // namespace damprig::cli
