#include "damprig/report/report_speed_error.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "damprig/common/errors.hpp"

namespace damprig::report {

namespace {

// Insertion order matters here: columns derived from a row keep the order they were written.
using ojson = nlohmann::ordered_json;

[[noreturn]] void fail(const std::string& source, const std::string& path, const std::string& m) {
  throw DataError(fmt::format("{}: {}: {}", source, path, m));
}

std::string read_text(const std::filesystem::path& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(fmt::format("{}: cannot open {}", path.string(), what));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

// A cell that reads entirely as a number is a number; anything else stays text.
SpeedErrorCell text_cell(const std::string& t) {
  SpeedErrorCell c;
  c.text = t;
  double v = 0;
  const auto* end = t.data() + t.size();
  const auto res = std::from_chars(t.data(), end, v);
  if (!t.empty() && res.ec == std::errc() && res.ptr == end) {
    c.is_number = true;
    c.number = v;
  }
  return c;
}

std::vector<std::string> split_row(std::string_view line) {
  std::string s = trim(line);
  if (!s.empty() && s.front() == '|') s.erase(0, 1);
  if (!s.empty() && s.back() == '|') s.pop_back();
  std::vector<std::string> cells;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i) {
    if (i == s.size() || (s[i] == '|' && (i == 0 || s[i - 1] != '\\'))) {
      cells.push_back(trim(std::string_view(s).substr(start, i - start)));
      start = i + 1;
    }
  }
  return cells;
}

bool is_separator(const std::vector<std::string>& cells) {
  return std::all_of(cells.begin(), cells.end(), [](const std::string& c) {
    return !c.empty() && c.find_first_not_of(":- ") == std::string::npos &&
           c.find('-') != std::string::npos;
  });
}

}  // namespace

SpeedErrorTable parse_speed_error_json(std::string_view text, const std::string& source) {
  ojson doc;
  try {
    doc = ojson::parse(text);
  } catch (const ojson::parse_error& e) {
    throw DataError(fmt::format("{}: not valid JSON: {}", source, e.what()));
  }
  if (!doc.is_object()) fail(source, "$", "must be a JSON object");
  SpeedErrorTable t;
  t.source = source;
  if (doc.contains("title")) {
    if (!doc["title"].is_string()) fail(source, "$.title", "must be a string");
    t.title = doc["title"].get<std::string>();
  }
  if (!doc.contains("rows") || !doc["rows"].is_array()) {
    fail(source, "$.rows", "required array of row objects missing");
  }
  const auto& rows = doc["rows"];
  if (doc.contains("columns")) {
    const auto& cols = doc["columns"];
    if (!cols.is_array()) fail(source, "$.columns", "must be an array");
    for (std::size_t i = 0; i < cols.size(); ++i) {
      const std::string p = fmt::format("$.columns[{}]", i);
      if (!cols[i].is_object() || !cols[i].contains("key") || !cols[i]["key"].is_string()) {
        fail(source, p, "must be an object with a string key");
      }
      SpeedErrorColumn c;
      c.key = cols[i]["key"].get<std::string>();
      c.label = cols[i].value("label", c.key);
      c.unit = cols[i].value("unit", std::string());
      t.columns.push_back(std::move(c));
    }
  } else if (!rows.empty() && rows[0].is_object()) {
    for (const auto& [k, v] : rows[0].items()) t.columns.push_back({k, k, ""});
  }
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string p = fmt::format("$.rows[{}]", i);
    if (!rows[i].is_object()) fail(source, p, "must be an object");
    std::vector<SpeedErrorCell> row;
    for (const auto& c : t.columns) {
      SpeedErrorCell cell;
      if (const auto it = rows[i].find(c.key); it != rows[i].end()) {
        if (it->is_number()) {
          cell.is_number = true;
          cell.number = it->get<double>();
          cell.text = fmt::format("{:g}", cell.number);
        } else if (it->is_string()) {
          cell.text = it->get<std::string>();
        } else if (it->is_boolean()) {
          cell.text = it->get<bool>() ? "true" : "false";
        } else if (!it->is_null()) {
          fail(source, p + "." + c.key, "must be a number, string, boolean or null");
        }
      }
      row.push_back(std::move(cell));
    }
    t.rows.push_back(std::move(row));
  }
  if (doc.contains("plot")) {
    const auto& pl = doc["plot"];
    if (!pl.is_object()) fail(source, "$.plot", "must be an object");
    t.plot_x = pl.value("x", std::string());
    t.plot_y = pl.value("y", std::string());
    t.plot_series = pl.value("series", std::string());
    t.log_x = pl.value("log_x", false);
    t.log_y = pl.value("log_y", false);
    auto known = [&](const std::string& key, const char* what) {
      if (key.empty()) return;
      const bool ok = std::any_of(t.columns.begin(), t.columns.end(),
                                  [&](const SpeedErrorColumn& c) { return c.key == key; });
      if (!ok) fail(source, fmt::format("$.plot.{}", what), "'" + key + "' is not a column key");
    };
    if (t.plot_x.empty() || t.plot_y.empty()) fail(source, "$.plot", "needs both x and y keys");
    known(t.plot_x, "x");
    known(t.plot_y, "y");
    known(t.plot_series, "series");
  }
  return t;
}

SpeedErrorTable parse_speed_error_markdown(std::string_view text, const std::string& source) {
  std::vector<std::vector<std::string>> lines;
  std::istringstream in{std::string(text)};
  std::string line;
  std::size_t line_no = 0, header_line = 0;
  SpeedErrorTable t;
  t.source = source;
  bool in_table = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string s = trim(line);
    if (s.empty() || s.front() != '|') {
      if (in_table) break;
      if (!s.empty() && s.front() == '#' && t.title.empty()) {
        t.title = trim(std::string_view(s).substr(s.find_first_not_of('#')));
      }
      continue;
    }
    if (!in_table) header_line = line_no;
    in_table = true;
    lines.push_back(split_row(s));
  }
  if (lines.size() < 2 || !is_separator(lines[1])) {
    fail(source, "markdown", "no pipe table (header row, then a |---| separator row) found");
  }
  for (const auto& h : lines[0]) t.columns.push_back({h, h, ""});
  for (std::size_t i = 2; i < lines.size(); ++i) {
    if (lines[i].size() != t.columns.size()) {
      fail(source, fmt::format("line {}", header_line + i),
           fmt::format("{} cells, the header has {}", lines[i].size(), t.columns.size()));
    }
    std::vector<SpeedErrorCell> row;
    for (const auto& c : lines[i]) row.push_back(text_cell(c));
    t.rows.push_back(std::move(row));
  }
  return t;
}

SpeedErrorTable load_speed_error_table(const std::filesystem::path& path) {
  const auto ext = path.extension().string();
  if (ext != ".json" && ext != ".md") {
    throw IoError(fmt::format("{}: speed-vs-error table must be .json or .md", path.string()));
  }
  const std::string text = read_text(path, "the speed-vs-error table");
  return ext == ".json" ? parse_speed_error_json(text, path.string())
                        : parse_speed_error_markdown(text, path.string());
}

namespace {

SpeedErrorCell number_cell(const ojson& v, int precision) {
  SpeedErrorCell c;
  if (v.is_number()) {
    c.is_number = true;
    c.number = v.get<double>();
    c.text = fmt::format("{:.{}f}", c.number, precision);
  } else {
    c.text = "—";
  }
  return c;
}

}  // namespace

SpeedErrorTable parse_validation_json(std::string_view text, const std::string& source) {
  ojson j;
  try {
    j = ojson::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail(source, "$", fmt::format("not JSON ({})", e.what()));
  }
  if (!j.is_object() || !j.contains("rows") || !j["rows"].is_array()) {
    fail(source, "$.rows", "a validation result has an array of rows (damprig validate -o)");
  }
  SpeedErrorTable t;
  t.source = source;
  t.title = fmt::format("Model against the published rig: {}", j.value("validation", "?"));
  t.columns = {{"row", "row", ""},     {"quantity", "quantity", ""}, {"unit", "unit", ""},
               {"paper", "paper", ""}, {"model", "model", ""},       {"ratio", "model / paper", ""},
               {"kind", "kind", ""},   {"level", "level", ""}};
  t.plot_x = "paper";
  t.plot_y = "model";
  t.plot_series = "quantity";
  std::vector<std::string> slip;
  for (std::size_t i = 0; i < j["rows"].size(); ++i) {
    const ojson& r = j["rows"][i];
    const std::string path = fmt::format("$.rows[{}]", i);
    if (!r.is_object() || !r.contains("id") || !r["id"].is_string() || !r.contains("paper") ||
        !r["paper"].is_number()) {
      fail(source, path, "a row has a string id and a numeric paper value");
    }
    const std::string q = r.value("quantity", "metric");
    const int prec = q == "reduction" ? 1 : (q == "ratio" ? 3 : 2);
    std::vector<SpeedErrorCell> row;
    row.push_back({false, 0.0, r["id"].get<std::string>()});
    row.push_back({false, 0.0, q == "metric" ? r.value("metric", "metric") : q});
    row.push_back({false, 0.0, r.value("unit", "")});
    row.push_back(number_cell(r["paper"], prec));
    row.push_back(number_cell(r.contains("model") ? r["model"] : ojson(), prec));
    row.push_back(number_cell(r.contains("ratio") ? r["ratio"] : ojson(), 3));
    row.push_back({false, 0.0, r.value("kind", "")});
    row.push_back({false, 0.0, r.value("level", "")});
    t.rows.push_back(std::move(row));
    if (r.contains("slip_number") && r["slip_number"].is_number() && r.value("damper", false)) {
      std::string b = fmt::format("{} S {:.3g} L {:.3g}", r["id"].get<std::string>(),
                                  r["slip_number"].get<double>(),
                                  r.contains("lift_number") && r["lift_number"].is_number()
                                      ? r["lift_number"].get<double>()
                                      : std::nan(""));
      if (r.contains("mechanism_bound_pct") && r["mechanism_bound_pct"].is_number()) {
        b += fmt::format(" bound {:.3g} %", r["mechanism_bound_pct"].get<double>());
      }
      if (r.contains("verdict") && r["verdict"].is_string()) {
        b += " (" + r["verdict"].get<std::string>() + ")";
      }
      slip.push_back(std::move(b));
    }
    if (r.contains("note") && r["note"].is_string()) {
      t.notes.push_back(fmt::format("{}: {}", r["id"].get<std::string>(),
                                    r["note"].get<std::string>()));
    }
  }
  std::vector<std::string> identified;
  if (j.contains("identified_from") && j["identified_from"].is_array()) {
    for (const auto& id : j["identified_from"]) {
      if (id.is_string()) identified.push_back(id.get<std::string>());
    }
  }
  t.notes.insert(t.notes.begin(),
                 identified.empty()
                     ? std::string("Every row is predicted: the scene's structure is assumed, "
                                   "not identified from the baseline rows.")
                     : fmt::format("Identified from: {}.", fmt::join(identified, ", ")));
  if (!slip.empty()) {
    t.notes.push_back("Beads (slip S and lift L numbers of the selector's probe: the bed slips when "
                      "S > 1, lifts when L > 1; bound: the largest reduction the beads' share of "
                      "the dissipation gives one resonant mode, an estimate): " +
                      fmt::format("{}", fmt::join(slip, "; ")) + ".");
  }
  return t;
}

SpeedErrorTable load_validation_table(const std::filesystem::path& path) {
  return parse_validation_json(read_text(path, "the validation result"), path.string());
}

}  // namespace damprig::report
