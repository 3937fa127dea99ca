#pragma once
// What a simulation kernel returns instead of throwing. A run that meets an anomaly its
// policy stops for (a non-finite state, an overlap beyond its bound, energy growth, a bead
// outside its hole, a diverging gear model) returns a Status with the cause, the simulated
// time and a complete message; sweeps and calibrations read it and carry on, and only main()
// and tests turn it into an exception (throw_if_error).
#include <limits>
#include <string>
#include <string_view>
#include <utility>

namespace damprig {

class [[nodiscard]] Status {
 public:
  /// Ok.
  Status() = default;
  /// An anomaly: `cause` is a short machine name ("overlap", "non_finite", ...), `time_s` the
  /// simulated time it happened at, `message` a sentence that names where and the numbers.
  static Status anomaly(std::string cause, double time_s, std::string message) {
    Status s;
    s.ok_ = false;
    s.cause_ = std::move(cause);
    s.time_s_ = time_s;
    s.message_ = std::move(message);
    return s;
  }

  bool ok() const noexcept { return ok_; }
  explicit operator bool() const noexcept { return ok_; }
  const std::string& cause() const noexcept { return cause_; }
  /// Simulated time of the anomaly, s; NaN when ok.
  double time_s() const noexcept { return time_s_; }
  /// Empty when ok.
  const std::string& message() const noexcept { return message_; }

  /// The same status with `context` and ": " put before the message (ok stays ok), so each
  /// layer can say where: "scene 'chung', particle damper at level dem2d: ...".
  Status with_context(std::string_view context) const {
    if (ok_) return *this;
    Status s = *this;
    s.message_ = std::string(context) + ": " + message_;
    return s;
  }

 private:
  bool ok_ = true;
  std::string cause_;
  double time_s_ = std::numeric_limits<double>::quiet_NaN();
  std::string message_;
};

/// For main() and tests only: throws SimulationError with the message unless `s` is ok.
void throw_if_error(const Status& s);

}  // namespace damprig
