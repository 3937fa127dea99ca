#include "damprig/common/config.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"

namespace damprig {
namespace {

std::string format_number(double x) { return fmt::format("{:g}", x); }

std::string node_text(const toml::node& node) {
  std::ostringstream os;
  if (auto s = node.as_string()) {
    os << '"' << s->get() << '"';
  } else if (auto f = node.as_floating_point()) {
    // The shortest text that reads back as the value: what the user wrote, not 0.20000000000000001.
    std::string t = fmt::format("{}", f->get());
    if (t.find_first_of(".eEni") == std::string::npos) t += ".0";  // a float still reads as one
    os << t;
  } else {
    node.visit([&](auto&& n) { os << n; });
  }
  return os.str();
}

const char* type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date/time";
  }
}

}  // namespace

ConfigDocument parse_config(std::string_view text, std::string source) {
  try {
    return {source, toml::parse(text, source)};
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, b.line, b.column,
                                  e.description()));
  }
}

ConfigDocument load_config_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(fmt::format("{}: cannot open configuration file", path.string()));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_config(ss.str(), path.string());
}

void apply_override(ConfigDocument& doc, std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw ConfigError(fmt::format("--set '{}': expected key.path=value", assignment));
  }
  const std::string path(assignment.substr(0, eq));
  const std::string value(assignment.substr(eq + 1));

  // Parse the value as TOML; fall back to a string for bare words like `steel`. The value's
  // source is the option itself, so an error about it names "--set key=value", not a line of
  // the file it overrides.
  const std::string origin = fmt::format("--set {}", assignment);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, origin);
  } catch (const toml::parse_error&) {
    std::ostringstream quoted;
    quoted << toml::value<std::string>(value);
    parsed = toml::parse("v = " + quoted.str(), origin);
  }
  toml::node* v = parsed.get("v");

  toml::table* cur = &doc.root;
  std::string_view rest = path;
  while (true) {
    const auto dot = rest.find('.');
    std::string seg(rest.substr(0, dot));
    std::optional<std::size_t> index;
    if (auto lb = seg.find('['); lb != std::string::npos) {
      const auto rb = seg.find(']', lb);
      if (rb == std::string::npos) {
        throw ConfigError(fmt::format("--set '{}': unbalanced '[' in key path", assignment));
      }
      index = std::stoul(seg.substr(lb + 1, rb - lb - 1));
      seg = seg.substr(0, lb);
    }
    if (seg.empty()) throw ConfigError(fmt::format("--set '{}': empty key segment", assignment));
    const bool last = dot == std::string_view::npos;
    if (index && last) {
      // An element of an array of values, e.g. errors.te_amplitudes_um[0]=2.5.
      auto* arr = cur->get_as<toml::array>(seg);
      if (!arr || *index >= arr->size() || (*arr)[*index].is_table()) {
        throw ConfigError(fmt::format("--set '{}': {}[{}] is not an existing array value",
                                      assignment, seg, *index));
      }
      const auto at = arr->cbegin() + static_cast<std::ptrdiff_t>(*index);
      if (const auto d = v->value<double>(); d && (v->is_integer() || v->is_floating_point())) {
        arr->replace(at, *d);
      } else if (const auto str = v->value<std::string>()) {
        arr->replace(at, *str);
      } else if (const auto b = v->value<bool>()) {
        arr->replace(at, *b);
      } else {
        throw ConfigError(fmt::format("--set '{}': an array element takes a number, a string "
                                      "or a boolean",
                                      assignment));
      }
      return;
    }
    if (index) {
      auto* arr = cur->get_as<toml::array>(seg);
      if (!arr || *index >= arr->size() || !(*arr)[*index].is_table()) {
        throw ConfigError(fmt::format("--set '{}': {}[{}] is not an existing table", assignment,
                                      seg, *index));
      }
      if (last) throw ConfigError(fmt::format("--set '{}': cannot replace a table", assignment));
      cur = (*arr)[*index].as_table();
    } else if (last) {
      cur->insert_or_assign(seg, std::move(*v));
      return;
    } else {
      if (!cur->contains(seg)) cur->insert(seg, toml::table{});
      cur = cur->get_as<toml::table>(seg);
      if (!cur) {
        throw ConfigError(fmt::format("--set '{}': '{}' is not a table", assignment, seg));
      }
    }
    rest = rest.substr(dot + 1);
  }
}

bool Range::contains(double x) const noexcept {
  if (!std::isfinite(x)) return false;
  if (lo_open ? !(x > lo) : !(x >= lo)) return false;
  if (hi_open ? !(x < hi) : !(x <= hi)) return false;
  return true;
}

std::string Range::describe() const {
  const bool has_lo = lo > -1e307;
  const bool has_hi = hi < 1e307;
  if (has_lo && has_hi) {
    return fmt::format("must be in {}{}, {}{}", lo_open ? '(' : '[', format_number(lo),
                       format_number(hi), hi_open ? ')' : ']');
  }
  if (has_lo) return fmt::format("must be {} {}", lo_open ? ">" : ">=", format_number(lo));
  if (has_hi) return fmt::format("must be {} {}", hi_open ? "<" : "<=", format_number(hi));
  return "must be a finite number";
}

ConfigReader::ConfigReader(const toml::table& table, std::string source, std::string path_prefix)
    : table_(&table), source_(std::move(source)), prefix_(std::move(path_prefix)) {}

ConfigReader ConfigReader::root(const ConfigDocument& doc, std::string root_name) {
  return ConfigReader(doc.root, doc.source, std::move(root_name));
}

std::string ConfigReader::key_path(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : fmt::format("{}.{}", prefix_, key);
}

std::string ConfigReader::where(const toml::node* node) const {
  const toml::source_region& r = node ? node->source() : table_->source();
  if (r.path && r.path->starts_with("--set ")) return fmt::format("{} ({})", source_, *r.path);
  if (r.begin.line == 0) return source_;
  return fmt::format("{}:{}", source_, r.begin.line);
}

void ConfigReader::fail(std::string_view key, std::string_view message) const {
  const toml::node* node = table_->get(key);
  // "key = value: range" reads better than "key: = value: range".
  const bool is_value = message.substr(0, 2) == "= ";
  throw ConfigError(
      fmt::format("{}: {}{}{}", where(node), key_path(key), is_value ? " " : ": ", message));
}

namespace {
// (old suffix, current suffix); longest first where one ends another.
constexpr std::pair<std::string_view, std::string_view> kUnitSuffixes[] = {
    {"_rad_s2", "_rad_per_s2"}, {"_m_s2", "_m_per_s2"}, {"_kg_m3", "_kg_per_m3"},
    {"_rad_s", "_rad_per_s"},   {"_m_s", "_m_per_s"},   {"_nm", "_n_m"}};
}  // namespace

std::string current_unit_spelling(std::string_view key) {
  for (const auto& [old_s, new_s] : kUnitSuffixes) {
    if (key.size() > old_s.size() && key.ends_with(old_s)) {
      return std::string(key.substr(0, key.size() - old_s.size())) + std::string(new_s);
    }
  }
  return std::string(key);
}

std::string old_unit_spelling(std::string_view key) {
  for (const auto& [old_s, new_s] : kUnitSuffixes) {
    if (key.size() > new_s.size() && key.ends_with(new_s)) {
      return std::string(key.substr(0, key.size() - new_s.size())) + std::string(old_s);
    }
  }
  return {};
}

bool ConfigReader::has(std::string_view key) const {
  if (table_->contains(key)) return true;
  const std::string old = old_unit_spelling(key);
  return !old.empty() && table_->contains(old);
}

const toml::node* ConfigReader::get(std::string_view key) {
  seen_.insert(std::string(key));
  if (const toml::node* n = table_->get(key)) return n;
  const std::string old = old_unit_spelling(key);
  if (old.empty()) return nullptr;
  const toml::node* n = table_->get(old);
  if (n) {
    seen_.insert(old);
    log_warning(fmt::format("{}: {} is the old spelling of {}: read as such; rename it", where(n),
                            key_path(old), key_path(key)));
  }
  return n;
}

double ConfigReader::number(std::string_view key, Range range) {
  const toml::node* n = get(key);
  if (!n) fail(key, fmt::format("required key is missing ({})", range.describe()));
  double x;
  if (auto i = n->as_integer()) {
    x = static_cast<double>(i->get());
  } else if (auto f = n->as_floating_point()) {
    x = f->get();
  } else {
    fail(key, fmt::format("is {}, expected a number", type_name(*n)));
  }
  if (!range.contains(x)) fail(key, fmt::format("= {}: {}", node_text(*n), range.describe()));
  return x;
}

double ConfigReader::number_or(std::string_view key, double fallback, Range range) {
  if (!has(key)) {
    seen_.insert(std::string(key));
    return fallback;
  }
  return number(key, range);
}

std::int64_t ConfigReader::integer(std::string_view key, Range range) {
  const toml::node* n = get(key);
  if (!n) fail(key, fmt::format("required key is missing ({})", range.describe()));
  auto i = n->as_integer();
  if (!i) fail(key, fmt::format("is {}, expected an integer", type_name(*n)));
  if (!range.contains(static_cast<double>(i->get()))) {
    fail(key, fmt::format("= {}: {}", i->get(), range.describe()));
  }
  return i->get();
}

std::int64_t ConfigReader::integer_or(std::string_view key, std::int64_t fallback, Range range) {
  if (!has(key)) {
    seen_.insert(std::string(key));
    return fallback;
  }
  return integer(key, range);
}

bool ConfigReader::boolean_or(std::string_view key, bool fallback) {
  const toml::node* n = get(key);
  if (!n) return fallback;
  auto b = n->as_boolean();
  if (!b) fail(key, fmt::format("is {}, expected true or false", type_name(*n)));
  return b->get();
}

std::string ConfigReader::string(std::string_view key) {
  const toml::node* n = get(key);
  if (!n) fail(key, "required key is missing (a string)");
  auto s = n->as_string();
  if (!s) fail(key, fmt::format("is {}, expected a string", type_name(*n)));
  return s->get();
}

std::string ConfigReader::string_or(std::string_view key, std::string fallback) {
  if (!has(key)) {
    seen_.insert(std::string(key));
    return fallback;
  }
  return string(key);
}

std::string ConfigReader::choice(std::string_view key, const std::vector<std::string>& allowed) {
  std::string s = string(key);
  if (std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
    fail(key, fmt::format("= \"{}\": must be one of {}", s, fmt::join(allowed, ", ")));
  }
  return s;
}

std::string ConfigReader::choice_or(std::string_view key, const std::vector<std::string>& allowed,
                                    std::string fallback) {
  if (!has(key)) {
    seen_.insert(std::string(key));
    return fallback;
  }
  return choice(key, allowed);
}

std::vector<double> ConfigReader::numbers(std::string_view key, Range range) {
  const toml::node* n = get(key);
  if (!n) fail(key, "required key is missing (an array of numbers)");
  auto arr = n->as_array();
  if (!arr) fail(key, fmt::format("is {}, expected an array of numbers", type_name(*n)));
  std::vector<double> out;
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::node& e = (*arr)[i];
    double x;
    if (auto iv = e.as_integer()) {
      x = static_cast<double>(iv->get());
    } else if (auto f = e.as_floating_point()) {
      x = f->get();
    } else {
      fail(key, fmt::format("element {} is {}, expected a number", i, type_name(e)));
    }
    if (!range.contains(x)) {
      fail(key, fmt::format("element {} = {}: {}", i, node_text(e), range.describe()));
    }
    out.push_back(x);
  }
  return out;
}

std::vector<double> ConfigReader::numbers_or(std::string_view key, std::vector<double> fallback,
                                             Range range) {
  if (!has(key)) {
    seen_.insert(std::string(key));
    return fallback;
  }
  return numbers(key, range);
}

std::vector<std::string> ConfigReader::strings_or(std::string_view key,
                                                  std::vector<std::string> fallback) {
  const toml::node* n = get(key);
  if (!n) return fallback;
  auto arr = n->as_array();
  if (!arr) fail(key, fmt::format("is {}, expected an array of strings", type_name(*n)));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < arr->size(); ++i) {
    auto s = (*arr)[i].as_string();
    if (!s) fail(key, fmt::format("element {} is {}, expected a string", i, type_name((*arr)[i])));
    out.push_back(s->get());
  }
  return out;
}

ConfigReader ConfigReader::table(std::string_view key) {
  const toml::node* n = get(key);
  if (!n) fail(key, "required table is missing");
  auto t = n->as_table();
  if (!t) fail(key, fmt::format("is {}, expected a table", type_name(*n)));
  return ConfigReader(*t, source_, key_path(key));
}

std::optional<ConfigReader> ConfigReader::optional_table(std::string_view key) {
  if (!has(key)) {
    seen_.insert(std::string(key));
    return std::nullopt;
  }
  return table(key);
}

std::vector<ConfigReader> ConfigReader::tables(std::string_view key) {
  const toml::node* n = get(key);
  std::vector<ConfigReader> out;
  if (!n) return out;
  auto arr = n->as_array();
  if (!arr) fail(key, fmt::format("is {}, expected an array of tables ([[{}]])", type_name(*n), key));
  for (std::size_t i = 0; i < arr->size(); ++i) {
    auto t = (*arr)[i].as_table();
    if (!t) fail(key, fmt::format("element {} is {}, expected a table", i, type_name((*arr)[i])));
    out.emplace_back(*t, source_, fmt::format("{}[{}]", key_path(key), i));
  }
  return out;
}

void ConfigReader::finish(const std::vector<std::string>& also_allowed) const {
  for (const auto& [k, node] : *table_) {
    const std::string_view key = k.str();
    if (seen_.count(key) ||
        std::find(also_allowed.begin(), also_allowed.end(), key) != also_allowed.end()) {
      continue;
    }
    // Suggest the nearest key that was asked for, if it is plausibly a typo.
    std::string best;
    std::size_t best_d = std::string::npos;
    for (const auto& s : seen_) {
      const std::size_t d = edit_distance(key, s);
      if (d < best_d) {
        best_d = d;
        best = s;
      }
    }
    std::string hint;
    if (!best.empty() && best_d <= std::max<std::size_t>(2, key.size() / 3)) {
      hint = fmt::format("; did you mean '{}'?", best);
    } else if (!seen_.empty()) {
      hint = fmt::format("; valid keys here: {}", fmt::join(seen_, ", "));
    }
    throw ConfigError(fmt::format("{}: {}: unknown key{}", where(&node), key_path(key), hint));
  }
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace damprig
