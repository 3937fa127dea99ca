#pragma once
// Strict loading of the TOML files a person edits (rigs, scenes, campaigns, analysis
// profiles). Every read is checked: an unknown key, a wrong type or a value out of range
// throws ConfigError naming the file, the line, the key path and the allowed range, and
// for a misspelt key the nearest valid one. Keys carry their unit (`sample_rate_hz`).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

namespace damprig {

/// A parsed configuration file: its TOML tree and the name it is reported under.
struct ConfigDocument {
  std::string source;  ///< file path (or a label for text parsed from memory)
  toml::table root;
};

/// Parses a TOML file. Throws IoError if it cannot be read, ConfigError with
/// file:line:column on a syntax error.
ConfigDocument load_config_file(const std::filesystem::path& path);
/// Parses TOML text; `source` is the name used in error messages.
ConfigDocument parse_config(std::string_view text, std::string source);

/// Applies one `key.path=value` override (the CLI's --set). The value is read as a TOML
/// value (number, bool, string in quotes, array); a bare word that is not TOML is taken as
/// a string. Path segments may index arrays of tables: `conditions[1].rpm=800`.
/// Missing tables are created, so a misspelt key is then reported by the strict reader.
/// Throws ConfigError on a malformed assignment.
void apply_override(ConfigDocument& doc, std::string_view assignment);

/// A closed, open or half-open interval for numeric keys, printed in error messages.
struct Range {
  double lo = -1e308;
  double hi = 1e308;
  bool lo_open = false;
  bool hi_open = false;

  static Range any() { return {}; }
  static Range positive() { return {0.0, 1e308, true, false}; }
  static Range non_negative() { return {0.0, 1e308, false, false}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }
  static Range at_least(double lo) { return {lo, 1e308, false, false}; }
  bool contains(double x) const noexcept;
  std::string describe() const;  ///< e.g. "must be > 0", "must be in [0, 1]"
};

/// Reads one table of a ConfigDocument and remembers which keys were read, so that
/// finish() can reject the ones nobody asked for. Every getter throws ConfigError.
class ConfigReader {
 public:
  ConfigReader(const toml::table& table, std::string source, std::string path_prefix);
  /// Reader over a document's root; `root_name` prefixes key paths in messages ("scene").
  static ConfigReader root(const ConfigDocument& doc, std::string root_name = "");

  bool has(std::string_view key) const;

  double number(std::string_view key, Range range = Range::any());
  double number_or(std::string_view key, double fallback, Range range = Range::any());
  std::int64_t integer(std::string_view key, Range range = Range::any());
  std::int64_t integer_or(std::string_view key, std::int64_t fallback,
                          Range range = Range::any());
  bool boolean_or(std::string_view key, bool fallback);
  std::string string(std::string_view key);
  std::string string_or(std::string_view key, std::string fallback);
  /// A string that must be one of `allowed`.
  std::string choice(std::string_view key, const std::vector<std::string>& allowed);
  std::string choice_or(std::string_view key, const std::vector<std::string>& allowed,
                        std::string fallback);
  std::vector<double> numbers(std::string_view key, Range range = Range::any());
  std::vector<double> numbers_or(std::string_view key, std::vector<double> fallback,
                                 Range range = Range::any());
  std::vector<std::string> strings_or(std::string_view key, std::vector<std::string> fallback);

  ConfigReader table(std::string_view key);
  std::optional<ConfigReader> optional_table(std::string_view key);
  /// Array of tables (`[[conditions]]`); empty if the key is absent.
  std::vector<ConfigReader> tables(std::string_view key);

  /// Throws ConfigError for the first key of this table that no getter asked for, with the
  /// nearest valid key when one is close. Call after reading a table completely.
  void finish(const std::vector<std::string>& also_allowed = {}) const;

  /// Throws ConfigError about `key` of this table with `message`, naming file and line.
  [[noreturn]] void fail(std::string_view key, std::string_view message) const;

  const std::string& source() const noexcept { return source_; }
  /// The underlying table, for free-form sub-tables whose keys are not a fixed set.
  const toml::table* raw() const noexcept { return table_; }
  std::string key_path(std::string_view key) const;

 private:
  const toml::node* get(std::string_view key);
  std::string where(const toml::node* node) const;

  const toml::table* table_;
  std::string source_;
  std::string prefix_;
  std::set<std::string, std::less<>> seen_;
};

/// Unit suffixes used to be spelt two ways. Quotients are now `_per_` (`_m_per_s2`,
/// `_m_per_s`, `_rad_per_s2`, `_rad_per_s`, `_kg_per_m3`) and torque is `_n_m`. Old spellings
/// keep working in config files, driver URIs, campaign placeholders and stored recordings, with
/// a deprecation warning naming the new key. Returns the current spelling of `key`
/// (`load_nm` -> `load_n_m`), or `key` itself when it is current.
std::string current_unit_spelling(std::string_view key);
/// The old spelling of a current key (`load_n_m` -> `load_nm`), or empty when it had none.
std::string old_unit_spelling(std::string_view key);

/// Levenshtein distance, used for "did you mean" suggestions.
std::size_t edit_distance(std::string_view a, std::string_view b);

}  // namespace damprig
