#include "cli_progress.hpp"

#include <cmath>
#include <cstdio>

#include <fmt/format.h>

#include "cli_support.hpp"

namespace damprig::cli {

ProgressLine::ProgressLine(bool enabled)
    : enabled_(enabled && stderr_is_terminal()), t0_(std::chrono::steady_clock::now()) {}

ProgressLine::~ProgressLine() { finish(); }

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  if (s >= 3600)
    return fmt::format("{} h {:02d} min", static_cast<int>(s / 3600),
                       static_cast<int>(std::fmod(s, 3600) / 60));
  if (s >= 60)
    return fmt::format("{} min {:02d} s", static_cast<int>(s / 60),
                       static_cast<int>(std::fmod(s, 60)));
  return fmt::format("{:.1f} s", s);
}

void ProgressLine::update(double fraction, const std::string& text) {
  if (!enabled_) return;
  constexpr int kWidth = 24;
  std::string bar;
  std::string eta;
  if (fraction >= 0) {
    const double f = std::min(1.0, fraction);
    const int fill = static_cast<int>(std::lround(f * kWidth));
    bar = "[" + std::string(fill, '#') + std::string(kWidth - fill, '.') + "] ";
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    if (f > 0.01) eta = "  left " + format_duration(elapsed * (1 - f) / f);
  }
  // \r + clear-to-end-of-line redraws in place.
  std::fprintf(stderr, "\r\033[K%s%s%s", bar.c_str(), text.c_str(), eta.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressLine::finish() {
  if (drawn_) {
    std::fputc('\n', stderr);
    drawn_ = false;
  }
}

}  // namespace damprig::cli
