#pragma once
// A one-line live view for long-running commands: drawn on a terminal, silent in pipes.
#include <chrono>
#include <string>

namespace damprig::cli {

/// Redraws one status line on stderr with a bar, the done/total count and the time left.
/// Does nothing when stderr is not a terminal or when quiet.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled);
  ~ProgressLine();
  /// fraction in [0, 1] (or < 0 if unknown), `text` shown after the bar.
  void update(double fraction, const std::string& text);
  /// Ends the line (newline) if anything was drawn.
  void finish();
  bool enabled() const noexcept { return enabled_; }

 private:
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point t0_;
};

/// "1 h 02 min", "3 min 20 s", "12.3 s".
std::string format_duration(double seconds);

}  // namespace damprig::cli
