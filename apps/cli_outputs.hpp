#pragma once
// The one rule every command follows before it writes a file: never replace an input, never
// replace a file of another kind (a recording, when the output is a report), and replace a
// file of the same kind only with --force. Recorded data is the one thing a lab cannot
// re-make, so a wrong argument order must fail before anything is opened for writing.
#include <filesystem>
#include <string>
#include <vector>

namespace damprig::cli {

/// What an output file holds.
enum class OutputKind {
  kRecording,  ///< .h5 / .wav / .flac / .csv samples (with a sidecar where the format needs one)
  kDocument,   ///< a report, result or scene damprig writes as text: .json, .csv, .html, .toml
};

/// Kind of an existing file judged by its first bytes: HDF5, RIFF/WAVE and FLAC signatures
/// are recordings, anything else a document. CSV recordings read as documents here, which is
/// why inputs are also compared by identity.
OutputKind existing_file_kind(const std::filesystem::path& path);

/// Throws IoError (exit code 4) when `out` is one of `inputs` (same file, any spelling), when `out`
/// exists and holds another kind than `kind`, or when it exists and `force` is false. "-"
/// (standard output) always passes. The message names the path and the way out.
void guard_output(const std::string& out, OutputKind kind,
                  const std::vector<std::filesystem::path>& inputs, bool force);

/// The output kind from the file extension: .json/.csv/.html/.htm/.toml/.md/.txt are documents
/// (for commands that write reports), everything else a recording.
OutputKind document_or_recording(const std::string& path);

}  // namespace damprig::cli
