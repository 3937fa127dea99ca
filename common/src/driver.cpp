#include "damprig/common/driver.hpp"

#include <time.h>

#include <algorithm>
#include <cstdlib>

#include <fmt/format.h>

#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"

namespace damprig {

const char* to_string(ReadStatus s) noexcept {
  switch (s) {
    case ReadStatus::kOk:
      return "ok";
    case ReadStatus::kTimeout:
      return "timeout";
    case ReadStatus::kOverrun:
      return "overrun";
    case ReadStatus::kDisconnected:
      return "disconnected";
    case ReadStatus::kEndOfStream:
      return "end_of_stream";
  }
  return "unknown";
}

std::int64_t ReadResult::lost() const noexcept {
  std::int64_t n = 0;
  for (const auto& g : gaps) n += g.length;
  return n;
}

Uri Uri::parse(const std::string& text) {
  const auto sep = text.find("://");
  if (sep == std::string::npos || sep == 0) {
    throw ConfigError(
        fmt::format("'{}': expected a source URI like siggen://, udp://HOST:PORT, "
                    "file://PATH, alsa://DEVICE or rig://SCENE.toml",
                    text));
  }
  Uri u;
  u.text = text;
  u.scheme = text.substr(0, sep);
  std::string rest = text.substr(sep + 3);
  const auto q = rest.find('?');
  u.target = rest.substr(0, q);
  if (q != std::string::npos) {
    std::string query = rest.substr(q + 1);
    std::size_t pos = 0;
    while (pos <= query.size()) {
      const auto amp = query.find('&', pos);
      const std::string item = query.substr(pos, amp - pos);
      if (!item.empty()) {
        const auto eq = item.find('=');
        if (eq == std::string::npos || eq == 0) {
          throw ConfigError(fmt::format("'{}': query item '{}' must be key=value", text, item));
        }
        const std::string key = item.substr(0, eq);
        const std::string current = current_unit_spelling(key);
        if (current != key) {
          log_warning(
              fmt::format("'{}': {} is the old spelling of {}: read as such", text, key, current));
        }
        const std::string value = item.substr(eq + 1);
        if (const auto it = u.query.find(current); it != u.query.end()) {
          // A repeated key used to overwrite the first silently; `set` collects its
          // overrides instead (as `set=a=1;b=2` does), any other key is refused.
          if (current != "set") {
            throw ConfigError(
                fmt::format("'{}': query key '{}' is given twice ({} and {})", text, current,
                            it->second, value));
          }
          it->second += ";" + value;
        } else {
          u.query[current] = value;
        }
      }
      if (amp == std::string::npos) break;
      pos = amp + 1;
    }
  }
  return u;
}

std::string Uri::get(const std::string& key, const std::string& fallback) const {
  auto it = query.find(key);
  return it == query.end() ? fallback : it->second;
}

double Uri::number(const std::string& key, double fallback) const {
  auto it = query.find(key);
  if (it == query.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (end == it->second.c_str() || *end != '\0') {
    throw ConfigError(fmt::format("'{}': {}={} is not a number", text, key, it->second));
  }
  return v;
}

void Uri::check_keys(const std::vector<std::string>& allowed) const {
  for (const auto& [k, v] : query) {
    if (std::find(allowed.begin(), allowed.end(), k) != allowed.end()) continue;
    std::string best;
    std::size_t best_d = std::string::npos;
    for (const auto& a : allowed) {
      const auto d = edit_distance(k, a);
      if (d < best_d) {
        best_d = d;
        best = a;
      }
    }
    throw ConfigError(fmt::format("'{}': unknown option '{}'{}; options: {}", text, k,
                                  best_d <= 2 ? fmt::format(" (did you mean '{}'?)", best) : "",
                                  fmt::join(allowed, ", ")));
  }
}

void DriverRegistry::add(const std::string& scheme, std::string summary, Factory factory) {
  if (entries_.count(scheme)) {
    throw ConfigError(fmt::format("driver scheme '{}://' is registered twice", scheme));
  }
  entries_[scheme] = {std::move(summary), std::move(factory)};
}

std::unique_ptr<Driver> DriverRegistry::open(const std::string& text) const {
  const Uri uri = Uri::parse(text);
  auto it = entries_.find(uri.scheme);
  if (it == entries_.end()) {
    std::vector<std::string> known;
    for (const auto& [s, e] : entries_) known.push_back(s + "://");
    throw ConfigError(fmt::format("'{}': no driver for '{}://'; known: {}", text, uri.scheme,
                                  fmt::join(known, ", ")));
  }
  return it->second.factory(uri);
}

std::vector<std::pair<std::string, std::string>> DriverRegistry::schemes() const {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [s, e] : entries_) out.emplace_back(s, e.summary);
  return out;
}

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

std::int64_t realtime_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace damprig
