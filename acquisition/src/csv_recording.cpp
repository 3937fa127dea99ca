// CSV import/export. Export: comment lines, a header row, an optional time column t_s and
// samples printed exactly (%.9g for float32, shortest round trip for float64). Import also
// takes the exports of common DAQ software: `,` `;` tab or whitespace delimiters, decimal
// commas (with any delimiter but `,`), comment lines, title and metadata lines above the
// header (detected, or skipped with --skip-rows), a units row under the names, empty cells
// (lost samples, NaN), and a time column named like Time / t_s / Time (s) that gives the
// sample rate.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/numbers.hpp"
#include "formats.hpp"
#include "sidecar.hpp"

namespace damprig::acquisition::formats {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

bool is_comment(std::string_view line) {
  const auto t = trim(line);
  return t.starts_with('#') || t.starts_with('%') || t.starts_with("//");
}

// 0 means "runs of whitespace".
char detect_delimiter(std::string_view line) {
  if (line.find('\t') != std::string_view::npos) return '\t';
  if (line.find(';') != std::string_view::npos) return ';';
  if (line.find(',') != std::string_view::npos) return ',';
  return 0;
}

void split(std::string_view line, char delim, std::vector<std::string_view>& cells) {
  cells.clear();
  if (delim == 0) {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      const std::size_t b = i;
      while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      if (i > b) cells.push_back(line.substr(b, i - b));
    }
    return;
  }
  std::size_t b = 0;
  for (;;) {
    const std::size_t e = line.find(delim, b);
    cells.push_back(trim(line.substr(b, e == std::string_view::npos ? e : e - b)));
    if (e == std::string_view::npos) break;
    b = e + 1;
  }
}

bool parse_number(std::string_view cell, bool decimal_comma, double& out) {
  std::string tmp;
  if (decimal_comma && cell.find(',') != std::string_view::npos) {
    tmp.assign(cell);
    std::replace(tmp.begin(), tmp.end(), ',', '.');
    cell = tmp;
  }
  if (!cell.empty() && cell.front() == '+') cell.remove_prefix(1);
  if (cell.empty()) return false;
  const auto r = std::from_chars(cell.data(), cell.data() + cell.size(), out);
  return r.ec == std::errc() && r.ptr == cell.data() + cell.size();
}

bool is_time_name(std::string_view name) {
  std::string n;
  for (char ch : lower(name)) {
    if (!std::isspace(static_cast<unsigned char>(ch))) n.push_back(ch);
  }
  static const char* kNames[] = {"t",           "t_s",     "t[s]",    "t(s)",    "time",
                                 "time_s",      "time(s)", "time[s]", "times",   "time/s",
                                 "timestamp_s", "zeit",    "zeit(s)", "zeit[s]", "seconds"};
  for (const char* k : kNames) {
    if (n == k) return true;
  }
  return false;
}

// "acc_x (m/s^2)" -> name "acc_x", unit "m/s^2".
void parse_column(std::string_view header, ChannelInfo& ci) {
  std::string h(trim(header));
  std::string unit;
  for (auto [open, close] : {std::pair{'(', ')'}, std::pair{'[', ']'}}) {
    const auto b = h.rfind(open);
    if (b != std::string::npos && h.back() == close) {
      unit = std::string(trim(std::string_view(h).substr(b + 1, h.size() - b - 2)));
      h = std::string(trim(std::string_view(h).substr(0, b)));
      break;
    }
  }
  ci.name = h;
  if (!unit.empty()) ci.unit = unit;
  const std::string l = lower(h);
  if (!l.empty()) {
    const char last = l.back();
    const std::string stem = l.substr(0, l.size() - 1);
    const bool alone = stem.empty() || !std::isalpha(static_cast<unsigned char>(stem.back())) ||
                       stem == "a" || stem == "acc" || stem == "accel";
    if ((last == 'x' || last == 'y' || last == 'z') && alone) ci.axis = last;
  }
}

// "# sample_rate_hz = 5120", "% Sample Rate: 5120 Hz", "# sampling rate 25600".
bool rate_from_comment(std::string_view line, double& rate) {
  const std::string l = lower(line);
  for (const char* key : {"sample_rate_hz", "sample rate", "sampling rate", "samplerate",
                          "sampling_rate", "sample_rate"}) {
    const auto k = l.find(key);
    if (k == std::string::npos) continue;
    std::size_t i = k + std::string_view(key).size();
    while (i < l.size() && (std::isspace(static_cast<unsigned char>(l[i])) || l[i] == '=' ||
                            l[i] == ':' || l[i] == ',' || l[i] == ';' || l[i] == '\t')) {
      ++i;
    }
    std::size_t j = i;
    while (j < l.size() && (std::isdigit(static_cast<unsigned char>(l[j])) || l[j] == '.' ||
                            l[j] == 'e' || l[j] == '+' || l[j] == '-')) {
      ++j;
    }
    double v = 0;
    if (j > i && parse_number(std::string_view(l).substr(i, j - i), false, v) && v > 0) {
      rate = v;
      return true;
    }
  }
  return false;
}

}  // namespace

std::string write_csv(const std::filesystem::path& tmp_csv, const Recording& rec,
                      const WriteOptions& options) {
  const SignalBlock& d = rec.data;
  const std::size_t nc = d.n_channels();
  std::ofstream out(tmp_csv, std::ios::binary | std::ios::trunc);
  if (!out) throw IoError(fmt::format("{}: cannot create", tmp_csv.string()));
  // float32 samples print exactly with 9 significant digits, float64 with the shortest text
  // that reads back to the same double.
  const bool f64 = resolved_sample_type(options, rec) == SampleType::kFloat64;
  std::string buf;
  buf += "# damprig recording; metadata in the .json sidecar\n";
  buf += fmt::format("# sample_rate_hz = {}\n", d.sample_rate_hz());
  if (options.csv_time_column) buf += "t_s";
  for (std::size_t c = 0; c < nc; ++c) {
    if (c > 0 || options.csv_time_column) buf += ',';
    buf += d.info(c).name;
  }
  buf += '\n';
  for (std::size_t i = 0; i < d.n_samples(); ++i) {
    // Shortest round-trip time, exact float32 samples.
    if (options.csv_time_column) fmt::format_to(std::back_inserter(buf), "{}", d.time_s(i));
    for (std::size_t c = 0; c < nc; ++c) {
      if (c > 0 || options.csv_time_column) buf += ',';
      if (f64) {
        fmt::format_to(std::back_inserter(buf), "{}", d.channel(c)[i]);
      } else {
        fmt::format_to(std::back_inserter(buf), "{:.9g}", d.channel(c)[i]);
      }
    }
    buf += '\n';
    if (buf.size() > (1u << 20)) {
      out << buf;
      buf.clear();
    }
  }
  out << buf;
  out.flush();
  if (!out) throw IoError(fmt::format("{}: write failed", tmp_csv.string()));
  return sidecar::to_json(sidecar::contents_of(rec, "text", f64 ? "float64" : "float32")).dump(2);
}

namespace {

struct TextLine {
  std::string_view text;
  std::size_t number = 0;  // 1-based, as an editor shows it
};

// Cells of a data row as numbers: an empty cell is a lost sample (NaN). False when a cell
// is not a number or every cell is empty.
bool numeric_cells(const std::vector<std::string_view>& cells, bool decimal_comma) {
  bool any = false;
  for (auto c : cells) {
    if (c.empty()) continue;
    double v;
    if (!parse_number(c, decimal_comma, v)) return false;
    any = true;
  }
  return any;
}

// A units row under the names: short cells like "s", "g", "m/s^2", "[V]", or empty ones.
bool looks_like_units(const std::vector<std::string_view>& cells) {
  for (auto c : cells) {
    if (c.size() > 12) return false;
    for (char ch : c) {
      if (std::isspace(static_cast<unsigned char>(ch))) return false;
    }
  }
  return true;
}

std::string strip_brackets(std::string_view u) {
  u = trim(u);
  if (u.size() >= 2 && ((u.front() == '(' && u.back() == ')') || (u.front() == '[' && u.back() == ']'))) {
    u = trim(u.substr(1, u.size() - 2));
  }
  return std::string(u);
}

}  // namespace

Recording read_csv(const std::filesystem::path& path, const ReadOptions& options) {
  const std::string where = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(fmt::format("{}: cannot open", where));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const auto sc = sidecar::read(path);

  // Lines that carry content: comments are read for a rate and dropped, blank lines dropped,
  // and with --skip-rows the first lines are a preamble whatever they hold.
  std::vector<TextLine> rows;
  std::vector<std::string> preamble;
  double comment_rate = 0.0;
  {
    std::size_t line_no = 0;
    std::size_t pos = 0;
    while (pos < text.size()) {
      std::size_t e = text.find('\n', pos);
      if (e == std::string::npos) e = text.size();
      std::string_view line(text.data() + pos, e - pos);
      pos = e + 1;
      ++line_no;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (line_no == 1 && line.starts_with("\xEF\xBB\xBF")) line.remove_prefix(3);
      if (options.skip_rows >= 0 && line_no <= static_cast<std::size_t>(options.skip_rows)) {
        rate_from_comment(line, comment_rate);
        if (!trim(line).empty()) preamble.emplace_back(trim(line));
        continue;
      }
      if (trim(line).empty()) continue;
      if (is_comment(line)) {
        rate_from_comment(line, comment_rate);
        continue;
      }
      rows.push_back({line, line_no});
    }
  }
  if (rows.empty()) throw DataError(fmt::format("{}: no data rows", where));

  // Where the data start: with --skip-rows, at the first row (after its header, if it has
  // one). Otherwise at the first numeric row under a header of its width, or the first of two
  // consecutive numeric rows of equal width: title and metadata lines that DAQ programs write
  // above the header (no comment mark) come before it.
  std::vector<std::string_view> cells, next;
  std::size_t data_row = rows.size();
  char delim = 0;
  bool decimal_comma = false;
  std::size_t n_cols = 0;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const char d = detect_delimiter(rows[r].text);
    split(rows[r].text, d, cells);
    // Whatever separates the cells, a ',' inside them can only be a decimal comma.
    const bool dc = d != ',';
    if (cells.size() > 1 && cells.back().empty()) cells.pop_back();
    if (!numeric_cells(cells, dc)) {
      if (options.skip_rows >= 0 && r > 0) break;  // a stated layout: the next check reports it
      continue;
    }
    bool ok = r + 1 == rows.size() || options.skip_rows >= 0;
    if (!ok && r > 0) {
      // A header of the same width right above: the data start here even if the next row is
      // damaged (its error then names that row).
      split(rows[r - 1].text, d, next);
      if (next.size() > 1 && next.back().empty()) next.pop_back();
      ok = next.size() == cells.size() && cells.size() > 1 && !numeric_cells(next, dc);
    }
    if (!ok) {
      split(rows[r + 1].text, d, next);
      if (next.size() > 1 && next.back().empty()) next.pop_back();
      ok = next.size() == cells.size() && numeric_cells(next, dc);
    }
    if (ok) {
      data_row = r;
      delim = d;
      decimal_comma = dc && rows[r].text.find(',') != std::string_view::npos;
      n_cols = cells.size();
      break;
    }
  }
  if (data_row == rows.size()) {
    throw DataError(fmt::format(
        "{}: no data rows found (two consecutive rows of numbers){}", where,
        options.skip_rows >= 0 ? "" : "; if title lines hide them, give --skip-rows N"));
  }
  // The header: the row above the data if it has the data's width; a units row may sit
  // between the names and the data.
  std::vector<std::string> header, units;
  std::size_t header_row = data_row;
  auto width_row = [&](std::size_t r, std::vector<std::string_view>& out) {
    split(rows[r].text, delim, out);
    if (out.size() == n_cols + 1 && out.back().empty()) out.pop_back();
    return out.size() == n_cols && !numeric_cells(out, decimal_comma);
  };
  const std::size_t first_header_row = options.skip_rows >= 0 ? 0 : data_row > 2 ? data_row - 2 : 0;
  if (data_row >= 1 && data_row - 1 >= first_header_row && width_row(data_row - 1, cells)) {
    header_row = data_row - 1;
    if (data_row >= 2 && data_row - 2 >= first_header_row && looks_like_units(cells) &&
        width_row(data_row - 2, next)) {
      header_row = data_row - 2;
      for (auto c : cells) units.push_back(strip_brackets(c));
      for (auto c : next) header.emplace_back(trim(c));
    } else {
      for (auto c : cells) header.emplace_back(trim(c));
    }
  } else {
    for (std::size_t c = 0; c < n_cols; ++c) header.push_back(fmt::format("ch{}", c));
  }
  if (options.skip_rows >= 0 && header_row > 0) {
    throw DataError(fmt::format("{}:{}: after --skip-rows {} a header and data rows were "
                                "expected; this row is neither",
                                where, rows[0].number, options.skip_rows));
  }
  for (std::size_t r = 0; r < header_row; ++r) {
    rate_from_comment(rows[r].text, comment_rate);
    preamble.emplace_back(trim(rows[r].text));
  }

  std::vector<std::vector<double>> columns(n_cols);
  std::size_t empty_cells = 0;
  for (std::size_t r = data_row; r < rows.size(); ++r) {
    split(rows[r].text, delim, cells);
    if (cells.size() == n_cols + 1 && cells.back().empty()) cells.pop_back();
    if (cells.size() != n_cols) {
      throw DataError(fmt::format("{}:{}: {} columns, expected {} as in the header", where,
                                  rows[r].number, cells.size(), n_cols));
    }
    for (std::size_t c = 0; c < n_cols; ++c) {
      double v;
      if (cells[c].empty()) {
        v = kNaN;
        ++empty_cells;
      } else if (!parse_number(cells[c], decimal_comma, v)) {
        throw DataError(fmt::format("{}:{}: column {} ('{}'): '{}' is not a number", where,
                                    rows[r].number, c + 1, header[c], std::string(cells[c])));
      }
      columns[c].push_back(v);
    }
  }
  const std::size_t n = columns[0].size();

  // Time column: as stated, else the first column with a time-like name.
  int time_col = -1;
  const std::string& tc = options.time_column;
  if (tc.empty()) {
    for (std::size_t c = 0; c < n_cols && time_col < 0; ++c) {
      if (is_time_name(header[c])) time_col = static_cast<int>(c);
    }
  } else if (tc != "none") {
    int number = 0;
    const auto r = std::from_chars(tc.data(), tc.data() + tc.size(), number);
    if (r.ec == std::errc() && r.ptr == tc.data() + tc.size()) {
      if (number < 1 || number > static_cast<int>(n_cols)) {
        throw ConfigError(fmt::format("{}: --time-column {}: the file has columns 1..{}", where,
                                      tc, n_cols));
      }
      time_col = number - 1;
    } else {
      for (std::size_t c = 0; c < n_cols && time_col < 0; ++c) {
        ChannelInfo named;
        parse_column(header[c], named);
        if (lower(header[c]) == lower(tc) || lower(named.name) == lower(tc)) {
          time_col = static_cast<int>(c);
        }
      }
      if (time_col < 0) {
        throw ConfigError(fmt::format("{}: --time-column {}: no such column (the header has {})",
                                      where, tc, fmt::join(header, ", ")));
      }
    }
  }
  double time_rate = 0.0;
  double t0 = 0.0;
  if (time_col >= 0) {
    const auto& t = columns[static_cast<std::size_t>(time_col)];
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(t[i])) {
        throw DataError(fmt::format("{}:{}: the time column '{}' has no value", where,
                                    rows[data_row + i].number,
                                    header[static_cast<std::size_t>(time_col)]));
      }
    }
  }
  if (time_col >= 0 && n >= 2) {
    const auto& t = columns[static_cast<std::size_t>(time_col)];
    t0 = t[0];
    const double span = t[n - 1] - t[0];
    if (!(span > 0)) {
      throw DataError(fmt::format("{}: time column '{}' does not increase", where,
                                  header[static_cast<std::size_t>(time_col)]));
    }
    time_rate = static_cast<double>(n - 1) / span;
    // A quarter period catches a single dropped or doubled sample but accepts the
    // rounding of time columns printed with few digits.
    const double tol = 0.25 / time_rate;
    for (std::size_t i = 1; i < n; ++i) {
      const double expect = t0 + static_cast<double>(i) / time_rate;
      if (!(std::abs(t[i] - expect) <= tol)) {
        throw DataError(fmt::format(
            "{}: sample-rate mismatch: time column '{}' is not uniform at data row {} "
            "(t = {} s, expected {} s for {} Hz from the first and last rows)",
            where, header[static_cast<std::size_t>(time_col)], i + 1, t[i], expect, time_rate));
      }
    }
    // Rates printed with limited digits come out within ~1 ppm of an integer: snap.
    if (std::abs(time_rate - std::round(time_rate)) <= 1e-6 * time_rate) {
      time_rate = std::round(time_rate);
    }
  }

  std::vector<ChannelInfo> channels;
  for (std::size_t c = 0; c < n_cols; ++c) {
    if (static_cast<int>(c) == time_col) continue;
    ChannelInfo ci;
    parse_column(header[c], ci);
    if (c < units.size() && !units[c].empty()) ci.unit = units[c];
    channels.push_back(ci);
  }
  if (channels.empty()) throw DataError(fmt::format("{}: no sample column", where));

  Recording rec;
  // Text from other software is read at the precision it was printed with.
  rec.sample_type = SampleType::kFloat64;
  double rate = 0.0;
  std::int64_t first = 0;
  if (sc) {
    const std::string sp = sidecar::path_for(path).string();
    if (!sc->channels.empty() && sc->channels.size() != channels.size()) {
      throw DataError(fmt::format("{}: sidecar {} lists {} channels, the file has {}", where, sp,
                                  sc->channels.size(), channels.size()));
    }
    if (sc->n_frames >= 0 && static_cast<std::size_t>(sc->n_frames) != n) {
      throw DataError(fmt::format("{}: the file holds {} rows, its sidecar {} says {}", where, n,
                                  sp, sc->n_frames));
    }
    if (time_rate > 0 && sc->sample_rate_hz > 0 &&
        std::abs(time_rate - sc->sample_rate_hz) > 1e-6 * sc->sample_rate_hz) {
      throw DataError(fmt::format(
          "{}: sample-rate mismatch: the time column gives {} Hz, the sidecar {} says {} Hz", where,
          time_rate, sp, sc->sample_rate_hz));
    }
    rate = sc->sample_rate_hz > 0 ? sc->sample_rate_hz
           : time_rate > 0        ? time_rate
           : comment_rate > 0     ? comment_rate
                                  : options.sample_rate_hz;
    if (!(rate > 0)) {
      throw DataError(fmt::format("{}: sample rate unknown: the sidecar {} gives none, nor does "
                                  "the file; give --rate or sample_rate_hz",
                                  where, sp));
    }
    first = sc->first_sample_index;
    if (sc->sample_rate_hz <= 0 && time_rate > 0) first = std::llround(t0 * rate);
    if (!sc->channels.empty()) channels = sc->channels;
    // damprig prints float32 samples with %.9g, which is exact for float32: a sidecar that says
    // float32 gets those values back bit for bit. Any other text is read as printed.
    if (sc->sample_type == "float32") {
      rec.sample_type = SampleType::kFloat32;
      for (auto& col : columns) {
        for (double& v : col) v = static_cast<float>(v);
      }
    }
    rec.meta = sc->meta;
    rec.gaps = sc->gaps;
  } else {
    if (time_rate > 0) {
      rate = time_rate;
      first = std::llround(t0 * rate);
    } else if (comment_rate > 0) {
      rate = comment_rate;
    } else if (options.sample_rate_hz > 0) {
      rate = options.sample_rate_hz;
    } else {
      throw DataError(fmt::format(
          "{}: sample rate unknown: no sidecar, no time column (Time, t_s, Time (s)) and no "
          "'# sample_rate_hz = ...' comment; give --rate",
          where));
    }
    rec.meta.source = "file://" + where;
    log_info(fmt::format(
        "{}: no sidecar: {} channels at {} Hz ({}), unit {}", where, channels.size(), rate,
        time_rate > 0          ? "from the time column"
        : comment_rate > 0     ? "from a comment or title line"
                               : "as given",
        channels[0].unit));
  }
  // Three unnamed columns (no sidecar, or one that lists no channels) are x, y, z in order.
  if (!(sc && !sc->channels.empty()) && channels.size() == 3 &&
      std::all_of(channels.begin(), channels.end(), [](const auto& c) { return c.axis == '-'; })) {
    channels[0].axis = 'x';
    channels[1].axis = 'y';
    channels[2].axis = 'z';
  }
  if (!preamble.empty()) {
    // Title and metadata lines are kept verbatim (bounded) so a report can show where the
    // numbers came from.
    std::string joined = fmt::format("{}", fmt::join(preamble, " | "));
    if (joined.size() > 2000) joined = joined.substr(0, 2000) + " ...";
    rec.meta.extra["import.preamble"] = joined;
    log_info(fmt::format("{}: {} title/metadata line(s) above the header were skipped{}", where,
                         preamble.size(),
                         options.skip_rows >= 0 ? " (--skip-rows)" : " (detected)"));
  }
  if (empty_cells > 0) {
    rec.meta.extra["import.empty_cells"] =
        fmt::format("{} empty cell(s) read as NaN", empty_cells);
    log_warning(fmt::format("{}: {} empty cell(s) read as NaN (lost samples; the analysis "
                            "applies its bad-sample policy)",
                            where, empty_cells));
  }
  rec.data = SignalBlock(channels, n, rate, first);
  std::size_t k = 0;
  for (std::size_t c = 0; c < n_cols; ++c) {
    if (static_cast<int>(c) == time_col) continue;
    std::copy(columns[c].begin(), columns[c].end(), rec.data.channel(k).begin());
    ++k;
  }
  return rec;
}

}  // namespace damprig::acquisition::formats
