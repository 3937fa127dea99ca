// UFF dataset 58 / 58b reader and the recording built from its time histories. The record
// layouts are those of the SDRC "Universal Dataset Number: 58" description and the UC-SDRL
// description of 58b; docs/file-format.md "UFF dataset 58" says what is read and refused.
#include "damprig/acquisition/uff.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <span>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "formats.hpp"

namespace damprig::acquisition {
// A named namespace of its own: the library compiles in unity batches, where the helpers of
// the other readers (trim, lower, normalised_unit, ...) share the translation unit.
namespace uff_format {
namespace {

bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

std::string_view rtrim(std::string_view s) {
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// A line quoted in a message: short, and without the control bytes of a damaged file.
std::string quote(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 48)) {
    out.push_back(std::isprint(static_cast<unsigned char>(c)) ? c : '?');
  }
  if (s.size() > 48) out += "...";
  return "'" + out + "'";
}

// Substring [pos, pos + n) clipped to the line: short lines have blank trailing fields.
std::string_view field(std::string_view line, std::size_t pos, std::size_t n) {
  if (pos >= line.size()) return {};
  return line.substr(pos, n);
}

bool parse_int(std::string_view s, long long& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// A Fortran real: E or D exponent, an optional '+', and the exponent without its letter that
// Ew.d writes for a three-digit exponent (0.12345-100).
bool parse_real(std::string_view s, double& out) {
  s = trim(s);
  if (s.empty() || s.size() > 64) return false;
  char buf[80];
  std::size_t n = 0;
  bool exponent = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    char c = s[i];
    if (c == 'D' || c == 'd') c = 'E';
    if (c == 'E' || c == 'e') exponent = true;
    if ((c == '+' || c == '-') && i > 0 && !exponent &&
        (std::isdigit(static_cast<unsigned char>(s[i - 1])) || s[i - 1] == '.')) {
      buf[n++] = 'E';
      exponent = true;
    }
    buf[n++] = c;
  }
  const char* b = buf;
  if (*b == '+') ++b;
  const auto r = std::from_chars(b, buf + n, out);
  return r.ec == std::errc() && r.ptr == buf + n;
}

// Fixed-width fields of `widths`, repeated along the line (each line is one Fortran READ, so
// the format starts again on every line). This is what separates touching fields such as
// "-1.23450E+00-2.34560E+00". False if a field is not a number.
bool split_fixed(std::string_view line, std::span<const std::size_t> widths,
                 std::vector<double>& out) {
  line = rtrim(line);
  const std::size_t start = out.size();
  std::size_t pos = 0;
  for (std::size_t k = 0; pos < line.size(); ++k) {
    const std::size_t w = widths[k % widths.size()];
    double v = 0;
    if (!parse_real(line.substr(pos, w), v)) {
      out.resize(start);
      return false;
    }
    out.push_back(v);
    pos += w;
  }
  return true;
}

// Free-format numbers: separated by blanks, or touching where a sign follows a digit (a
// writer that ignored the field widths of record 12).
bool split_tokens(std::string_view line, std::vector<double>& out) {
  const std::size_t start = out.size();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    if (i >= line.size()) break;
    const std::size_t b = i++;
    while (i < line.size() && !is_blank(line[i]) &&
           !((line[i] == '+' || line[i] == '-') &&
             (std::isdigit(static_cast<unsigned char>(line[i - 1])) || line[i - 1] == '.'))) {
      ++i;
    }
    double v = 0;
    if (!parse_real(line.substr(b, i - b), v)) {
      out.resize(start);
      return false;
    }
    out.push_back(v);
  }
  return true;
}

// Significant digits of a printed real: those of its mantissa after any leading zeros.
int significant_digits(std::string_view s) {
  s = trim(s);
  int n = 0;
  bool leading = true;
  for (char c : s) {
    if (c == 'E' || c == 'e' || c == 'D' || c == 'd') break;
    if ((c == '+' || c == '-') && n > 0) break;
    if (!std::isdigit(static_cast<unsigned char>(c))) continue;
    if (leading && c == '0') continue;
    leading = false;
    ++n;
  }
  return n;
}

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> w;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_blank(line[i])) ++i;
    const std::size_t b = i;
    while (i < line.size() && !is_blank(line[i])) ++i;
    if (i > b) w.push_back(line.substr(b, i - b));
  }
  return w;
}

// The bytes of a file as lines for the ASCII records and as raw bytes for a 58b block.
class Cursor {
 public:
  explicit Cursor(std::string_view text) : text_(text) {
    if (text_.starts_with("\xEF\xBB\xBF")) pos_ = 3;
  }
  // The next line without its LF or CRLF; false at the end of the bytes.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t e = text_.find('\n', pos_);
    if (e == std::string_view::npos) e = text_.size();
    line = text_.substr(pos_, e - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = std::min(e + 1, text_.size());
    // After a binary block the next line is the rest of the line the block ended on.
    if (!mid_line_) ++line_;
    mid_line_ = false;
    return true;
  }
  // `n` raw bytes; the caller has checked n <= left().
  std::string_view take(std::size_t n) {
    const std::string_view b = text_.substr(pos_, n);
    pos_ += n;
    line_ += static_cast<std::size_t>(std::count(b.begin(), b.end(), '\n'));
    mid_line_ = !b.empty() && b.back() != '\n';
    return b;
  }
  std::string_view rest() const { return text_.substr(pos_); }
  std::size_t left() const { return text_.size() - pos_; }
  // Number of the line last returned, from 1 (as an editor counts, binary blocks included).
  std::size_t line() const { return line_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
  bool mid_line_ = false;
};

// The delimiter is -1 in columns 1-6 (Format(I6)). Datasets such as 2411 end their own lists
// with a -1 in a wider field ("        -1", I10), which is data, not the dataset's end.
bool is_delimiter(std::string_view line) {
  while (!line.empty() && (line.back() == ' ' || line.back() == '\r' || line.back() == '\t')) {
    line.remove_suffix(1);
  }
  return line.size() <= 6 && trim(line) == "-1";
}

// The header line of a binary dataset (Format(I6,1A1,I6,I6,I12,I12,I6,I6,I12,I12)): byte
// ordering, floating-point format, ASCII lines and bytes that follow.
struct BinaryHeader {
  long long byte_order = 0;    // 1 little endian, 2 big endian
  long long float_format = 0;  // 1 DEC VMS, 2 IEEE 754, 3 IBM 5/370
  long long ascii_lines = 0;
  long long bytes = 0;
};

bool parse_binary_header(std::string_view after_b, BinaryHeader& h) {
  // The fixed fields first (I6, I6, I12, I12 after the 'b'): a full field touches its
  // neighbour ("          11100000000000" is 11 lines and 1e11 bytes); then free format, for
  // writers that separate the fields by blanks at other widths.
  if (after_b.size() >= 36 && parse_int(after_b.substr(0, 6), h.byte_order) &&
      parse_int(after_b.substr(6, 6), h.float_format) &&
      parse_int(after_b.substr(12, 12), h.ascii_lines) &&
      parse_int(after_b.substr(24, 12), h.bytes)) {
    return true;
  }
  const auto w = words(after_b);
  if (w.size() < 4) return false;
  return parse_int(w[0], h.byte_order) && parse_int(w[1], h.float_format) &&
         parse_int(w[2], h.ascii_lines) && parse_int(w[3], h.bytes);
}

struct Parser {
  Cursor cur;
  const std::string& where;
  std::vector<UffFunction> out;

  [[noreturn]] void fail(const std::string& what) const {
    throw DataError(fmt::format("{}:{}: {}", where, cur.line(), what));
  }

  // The next header line of the dataset opened at `open`; a -1 or the end of the file
  // there means the dataset was cut short.
  std::string_view header_line(std::size_t open, const char* record) {
    std::string_view line;
    if (!cur.next(line)) {
      fail(fmt::format("the file ends inside dataset 58 opened at line {}: {} missing", open,
                       record));
    }
    if (is_delimiter(line)) {
      fail(fmt::format("dataset 58 opened at line {} ends before its {}", open, record));
    }
    return line;
  }

  // Skips blank lines and requires the closing -1 of the dataset opened at `open`.
  void close(std::size_t open, long long number, const char* what_else) {
    std::string_view line;
    while (cur.next(line)) {
      if (trim(line).empty()) continue;
      if (is_delimiter(line)) return;
      fail(fmt::format("dataset {} opened at line {}: {} {} where its closing -1 belongs", number,
                       open, what_else, quote(line)));
    }
    fail(fmt::format("the file ends inside dataset {} opened at line {} (no closing -1)", number,
                     open));
  }

  void run() {
    std::string_view line;
    while (cur.next(line)) {
      if (trim(line).empty()) continue;
      if (!is_delimiter(line)) {
        fail(fmt::format("{} where a dataset begins: a UFF dataset opens with a line holding -1",
                         quote(line)));
      }
      const std::size_t open = cur.line();
      if (!cur.next(line)) fail(fmt::format("the file ends after the -1 opening a dataset"));
      const std::string_view id = trim(line);
      std::size_t digits = 0;
      while (digits < id.size() && digits < 9 &&
             std::isdigit(static_cast<unsigned char>(id[digits]))) {
        ++digits;
      }
      long long number = 0;
      if (digits == 0 || !parse_int(id.substr(0, digits), number)) {
        fail(fmt::format("{} where the dataset number of the dataset opened at line {} belongs",
                         quote(line), open));
      }
      const bool binary = digits < id.size() && (id[digits] == 'b' || id[digits] == 'B');
      BinaryHeader bh;
      const bool has_binary_header = binary && parse_binary_header(id.substr(digits + 1), bh);
      if (number == 58) {
        if (binary && !has_binary_header) {
          fail(fmt::format("dataset 58b header {}: expected byte ordering, floating-point format, "
                           "ASCII lines and bytes (Format(I6,1A1,I6,I6,I12,I12,I6,I6,I12,I12))",
                           quote(line)));
        }
        read_58(open, binary ? &bh : nullptr);
      } else {
        skip(open, number, has_binary_header ? &bh : nullptr);
      }
    }
  }

  // Datasets other than 58: up to their closing -1 (a binary one by its byte count).
  void skip(std::size_t open, long long number, const BinaryHeader* bh) {
    std::string_view line;
    if (bh != nullptr && bh->ascii_lines >= 0 && bh->bytes >= 0) {
      for (long long i = 0; i < bh->ascii_lines; ++i) {
        if (!cur.next(line)) {
          fail(fmt::format("the file ends inside the header of dataset {}b opened at line {}",
                           number, open));
        }
      }
      if (static_cast<unsigned long long>(bh->bytes) > cur.left()) {
        fail(fmt::format("dataset {}b opened at line {} announces {} bytes, {} are left", number,
                         open, bh->bytes, cur.left()));
      }
      cur.take(static_cast<std::size_t>(bh->bytes));
      close(open, number, "found");
      return;
    }
    while (cur.next(line)) {
      if (is_delimiter(line)) return;
    }
    fail(fmt::format("the file ends inside dataset {} opened at line {} (no closing -1)", number,
                     open));
  }

  // Record 6, Format(2(I5,I10),2(1X,10A1,I10,I4)).
  void record6(std::string_view line, UffFunction& f) {
    long long v[8] = {};
    auto valid = [&] {
      return v[0] >= 0 && v[0] <= 1000 && v[5] >= -6 && v[5] <= 6 && v[7] >= -6 && v[7] <= 6 &&
             std::abs(v[4]) <= 2147483647LL && std::abs(v[6]) <= 2147483647LL &&
             std::abs(v[1]) <= 2147483647LL && std::abs(v[2]) <= 2147483647LL &&
             std::abs(v[3]) <= 2147483647LL;
    };
    auto int_or_blank = [](std::string_view s, long long& x) {
      if (trim(s).empty()) {
        x = 0;
        return true;
      }
      return parse_int(s, x);
    };
    std::string_view rsp = trim(field(line, 31, 10)), ref = trim(field(line, 56, 10));
    bool ok = !trim(field(line, 0, 5)).empty() && parse_int(field(line, 0, 5), v[0]) &&
              int_or_blank(field(line, 5, 10), v[1]) && int_or_blank(field(line, 15, 5), v[2]) &&
              int_or_blank(field(line, 20, 10), v[3]) && int_or_blank(field(line, 41, 10), v[4]) &&
              int_or_blank(field(line, 51, 4), v[5]) && int_or_blank(field(line, 66, 10), v[6]) &&
              int_or_blank(field(line, 76, 4), v[7]) && valid();
    if (!ok) {
      // Writers that ignore the columns: ten blank-separated fields, names without blanks.
      const auto w = words(line);
      ok = w.size() == 10 && parse_int(w[0], v[0]) && parse_int(w[1], v[1]) &&
           parse_int(w[2], v[2]) && parse_int(w[3], v[3]) && parse_int(w[5], v[4]) &&
           parse_int(w[6], v[5]) && parse_int(w[8], v[6]) && parse_int(w[9], v[7]) && valid();
      if (ok) {
        rsp = w[4];
        ref = w[7];
      }
    }
    if (!ok) {
      fail(fmt::format("record 6 (DOF identification) {}: expected function type, id, "
                       "version, load case, response entity, node, direction (-6..6), reference "
                       "entity, node, direction in Format(2(I5,I10),2(1X,10A1,I10,I4))",
                       quote(line)));
    }
    f.function_type = static_cast<int>(v[0]);
    f.function_id = static_cast<int>(v[1]);
    f.version = static_cast<int>(v[2]);
    f.load_case = static_cast<int>(v[3]);
    f.response_entity = std::string(rsp);
    f.response_node = static_cast<int>(v[4]);
    f.response_direction = static_cast<int>(v[5]);
    f.reference_entity = std::string(ref);
    f.reference_node = static_cast<int>(v[6]);
    f.reference_direction = static_cast<int>(v[7]);
  }

  // Record 7, Format(3I10,3E13.5).
  void record7(std::string_view line, UffFunction& f, long long& n_points) {
    long long type = 0, spacing = 0;
    double r[3] = {};
    auto real_or_blank = [](std::string_view s, double& x) {
      if (trim(s).empty()) {
        x = 0;
        return true;
      }
      return parse_real(s, x);
    };
    bool ok = parse_int(field(line, 0, 10), type) && parse_int(field(line, 10, 10), n_points) &&
              parse_int(field(line, 20, 10), spacing) && real_or_blank(field(line, 30, 13), r[0]) &&
              real_or_blank(field(line, 43, 13), r[1]) && real_or_blank(field(line, 56, 13), r[2]) &&
              rtrim(line).size() <= 69;
    if (ok) f.increment_digits = significant_digits(field(line, 43, 13));
    if (!ok) {
      // Wider real fields than E13.5 (more digits): blank-separated.
      const auto w = words(line);
      ok = (w.size() == 5 || w.size() == 6) && parse_int(w[0], type) &&
           parse_int(w[1], n_points) && parse_int(w[2], spacing) && parse_real(w[3], r[0]) &&
           parse_real(w[4], r[1]) && (w.size() == 5 || parse_real(w[5], r[2]));
      if (w.size() == 5) r[2] = 0;
      if (ok) f.increment_digits = significant_digits(w[4]);
    }
    if (!ok) {
      fail(fmt::format("record 7 (data form) {}: expected ordinate type, number of points, "
                       "spacing, abscissa minimum, increment, z value in Format(3I10,3E13.5)",
                       quote(line)));
    }
    if (type != 2 && type != 4 && type != 5 && type != 6) {
      fail(fmt::format("record 7: ordinate data type {}: must be 2 (real single), 4 (real "
                       "double), 5 (complex single) or 6 (complex double)",
                       type));
    }
    if (spacing != 0 && spacing != 1) {
      fail(fmt::format("record 7: abscissa spacing {}: must be 0 (uneven) or 1 (even)", spacing));
    }
    if (n_points < 1) fail(fmt::format("record 7: {} data points: must be >= 1", n_points));
    if (!std::isfinite(r[0]) || !std::isfinite(r[1]) || !std::isfinite(r[2])) {
      fail("record 7: abscissa minimum, increment and z value must be finite");
    }
    if (spacing == 1 && !(r[1] > 0)) {
      fail(fmt::format("record 7: abscissa increment {:g}: an even abscissa needs one > 0", r[1]));
    }
    f.ordinate_type = static_cast<int>(type);
    f.even = spacing == 1;
    f.abscissa_min = f.even ? r[0] : 0.0;
    f.abscissa_increment = f.even ? r[1] : 0.0;
    f.z_value = r[2];
  }

  // Records 8-11, Format(I10,3I5,2(1X,20A1)).
  void axis_record(std::string_view line, int record, UffAxis& a) {
    long long v[4] = {};
    bool ok = parse_int(field(line, 0, 10), v[0]) && parse_int(field(line, 10, 5), v[1]) &&
              parse_int(field(line, 15, 5), v[2]) && parse_int(field(line, 20, 5), v[3]);
    std::string label, unit;
    if (ok) {
      label = std::string(trim(field(line, 26, 20)));
      // Units labels longer than 20 characters are kept whole.
      unit = std::string(trim(field(line, 47, std::string_view::npos)));
    } else {
      const auto w = words(line);
      ok = w.size() >= 4 && parse_int(w[0], v[0]) && parse_int(w[1], v[1]) &&
           parse_int(w[2], v[2]) && parse_int(w[3], v[3]);
      if (ok && w.size() >= 5) {
        unit = std::string(w.back());
        if (w.size() == 5) {
          label = unit;
          unit.clear();
        } else {
          const auto b = w[4].data() - line.data();
          const auto e = w[w.size() - 2].data() + w[w.size() - 2].size() - line.data();
          label = std::string(line.substr(static_cast<std::size_t>(b), static_cast<std::size_t>(e - b)));
        }
      }
    }
    for (long long x : v) ok = ok && std::abs(x) <= 2147483647LL;
    if (!ok) {
      fail(fmt::format("record {} (axis data characteristics) {}: expected specific data type, "
                       "three units exponents, axis label, units label in "
                       "Format(I10,3I5,2(1X,20A1))",
                       record, quote(line)));
    }
    a.data_type = static_cast<int>(v[0]);
    a.length_exponent = static_cast<int>(v[1]);
    a.force_exponent = static_cast<int>(v[2]);
    a.temperature_exponent = static_cast<int>(v[3]);
    a.label = std::move(label);
    a.unit = std::move(unit);
  }

  void read_58(std::size_t open, const BinaryHeader* bh) {
    UffFunction f;
    f.line = open;
    f.binary = bh != nullptr;
    if (bh != nullptr) {
      if (bh->ascii_lines != 11) {
        fail(fmt::format("dataset 58b header: {} ASCII lines: dataset 58b has 11", bh->ascii_lines));
      }
      if (bh->byte_order != 1 && bh->byte_order != 2) {
        fail(fmt::format("dataset 58b header: byte ordering {}: must be 1 (little endian) or 2 "
                         "(big endian)",
                         bh->byte_order));
      }
      if (bh->float_format != 2) {
        fail(fmt::format("dataset 58b header: floating-point format {} ({}): only 2 (IEEE 754) is "
                         "read; export IEEE or ASCII 58",
                         bh->float_format,
                         bh->float_format == 1   ? "DEC VMS"
                         : bh->float_format == 3 ? "IBM 5/370"
                                                 : "unknown"));
      }
      if (bh->bytes < 0) fail(fmt::format("dataset 58b header: {} bytes", bh->bytes));
    }
    static const char* kIds[] = {"ID line 1 (record 1)", "ID line 2 (record 2)",
                                 "ID line 3 (record 3)", "ID line 4 (record 4)",
                                 "ID line 5 (record 5)"};
    for (std::size_t i = 0; i < 5; ++i) f.id[i] = std::string(rtrim(header_line(open, kIds[i])));
    record6(header_line(open, "record 6 (DOF identification)"), f);
    long long n_points = 0;
    record7(header_line(open, "record 7 (data form)"), f, n_points);
    const std::size_t record7_line = cur.line();
    axis_record(header_line(open, "record 8 (abscissa)"), 8, f.abscissa);
    axis_record(header_line(open, "record 9 (ordinate)"), 9, f.ordinate);
    axis_record(header_line(open, "record 10 (ordinate denominator)"), 10, f.denominator);
    axis_record(header_line(open, "record 11 (z axis)"), 11, f.z_axis);

    // Values per point: the ordinate's parts, and the abscissa when it is uneven.
    const std::size_t parts = f.is_complex() ? 2 : 1;
    const std::size_t per_point = parts + (f.even ? 0 : 1);
    const std::size_t left = cur.left();
    std::vector<double> values;
    if (bh != nullptr) {
      values = binary_values(open, *bh, f, n_points, per_point, record7_line);
    } else {
      // Each value takes at least one character and a separator: a count beyond that is a
      // crafted or damaged header, refused before anything is allocated for it.
      if (static_cast<unsigned long long>(n_points) > (left / 2 + 1) / per_point) {
        throw DataError(fmt::format(
            "{}:{}: record 7 announces {} points ({} values) but only {} bytes follow: "
            "truncated or corrupt",
            where, record7_line, n_points, static_cast<unsigned long long>(n_points) * per_point,
            left));
      }
      values = ascii_values(open, f, static_cast<std::size_t>(n_points), per_point);
    }
    const auto n = static_cast<std::size_t>(n_points);
    f.n_points = n;
    f.re.resize(n);
    if (parts == 2) f.im.resize(n);
    if (!f.even) f.x.resize(n);
    std::size_t k = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!f.even) f.x[i] = values[k++];
      f.re[i] = values[k++];
      if (parts == 2) f.im[i] = values[k++];
    }
    out.push_back(std::move(f));
  }

  // Record 12 in ASCII: the fixed-width layout of the SDRC table for the ordinate type and
  // spacing, with free-format lines accepted as well.
  std::vector<double> ascii_values(std::size_t open, const UffFunction& f, std::size_t n_points,
                                   std::size_t per_point) {
    const std::size_t need = n_points * per_point;
    static constexpr std::size_t kSingle[] = {13};            // 6E13.5
    static constexpr std::size_t kDouble[] = {20};            // 4E20.12
    static constexpr std::size_t kRealUneven[] = {13, 20};    // 2(E13.5,E20.12)
    static constexpr std::size_t kComplexUneven[] = {13, 20, 20};  // E13.5,2E20.12
    std::span<const std::size_t> widths = kSingle;
    if (f.ordinate_type == 4 || f.ordinate_type == 6) {
      widths = f.even ? std::span<const std::size_t>(kDouble)
               : f.ordinate_type == 4 ? std::span<const std::size_t>(kRealUneven)
                                      : std::span<const std::size_t>(kComplexUneven);
    }
    std::vector<double> values;
    values.reserve(need);
    std::string_view line;
    while (values.size() < need) {
      if (!cur.next(line)) {
        fail(fmt::format("the file ends inside dataset 58 opened at line {}: {} of the {} values "
                         "record 7 announces",
                         open, values.size(), need));
      }
      if (is_delimiter(line)) {
        fail(fmt::format("dataset 58 opened at line {} ends after {} of the {} values record 7 "
                         "announces ({} points, ordinate type {}{}): truncated",
                         open, values.size(), need, n_points, f.ordinate_type, f.even ? "" : ", uneven abscissa"));
      }
      if (trim(line).empty()) continue;
      if (!split_fixed(line, widths, values) && !split_tokens(line, values)) {
        fail(fmt::format("{} in the data values of dataset 58 opened at line {}: not a row of "
                         "numbers",
                         quote(line), open));
      }
      if (values.size() > need) {
        fail(fmt::format("dataset 58 opened at line {}: more data values than the {} record 7 "
                         "announces",
                         open, need));
      }
    }
    close(open, 58, "more data after its last value:");
    return values;
  }

  // Record 12 of a 58b: raw IEEE values in the file's byte order, in the ASCII order.
  std::vector<double> binary_values(std::size_t open, const BinaryHeader& bh,
                                    const UffFunction& f, long long n_points,
                                    std::size_t per_point, std::size_t record7_line) {
    const std::size_t left = cur.left();
    const std::size_t ordinate_bytes = (f.ordinate_type == 2 || f.ordinate_type == 5) ? 4 : 8;
    const std::size_t parts = per_point - (f.even ? 0 : 1);
    if (static_cast<unsigned long long>(bh.bytes) > left) {
      fail(fmt::format("dataset 58b opened at line {} announces {} bytes of data, {} are left: "
                       "truncated",
                       open, bh.bytes, left));
    }
    if (static_cast<unsigned long long>(n_points) > left / (per_point * 4)) {
      throw DataError(fmt::format(
          "{}:{}: record 7 announces {} points but only {} bytes follow: truncated or corrupt",
          where, record7_line, n_points, left));
    }
    const auto n = static_cast<std::size_t>(n_points);
    // The SDRC layout keeps the uneven abscissa in single precision ("the abscissa is always
    // real single precision"), some writers store it in the ordinate's precision: the byte
    // count tells which.
    std::size_t x_bytes = f.even ? 0 : 4;
    std::size_t size = n * (parts * ordinate_bytes + x_bytes);
    const auto announced = static_cast<std::size_t>(bh.bytes);
    if (!f.even && ordinate_bytes == 8 && announced != size &&
        announced == n * (parts * 8 + 8)) {
      x_bytes = 8;
      size = announced;
    }
    if (announced != size) {
      // Writers that count the bytes wrongly still put the closing -1 right after the data.
      const bool closes = size <= left && is_delimiter_after(cur.rest().substr(size));
      if (!closes) {
        fail(fmt::format("dataset 58b opened at line {} announces {} bytes of data; its {} "
                         "points of ordinate type {}{} take {}",
                         open, bh.bytes, n, f.ordinate_type, f.even ? "" : " (uneven)", size));
      }
    }
    const std::string_view raw = cur.take(size);
    const bool swap = (bh.byte_order == 1) != (std::endian::native == std::endian::little);
    std::vector<double> values;
    values.reserve(n * per_point);
    std::size_t pos = 0;
    auto get = [&](std::size_t bytes) {
      unsigned char b[8];
      std::memcpy(b, raw.data() + pos, bytes);
      pos += bytes;
      if (swap) std::reverse(b, b + bytes);
      if (bytes == 4) {
        float v;
        std::memcpy(&v, b, 4);
        return static_cast<double>(v);
      }
      double v;
      std::memcpy(&v, b, 8);
      return v;
    };
    for (std::size_t i = 0; i < n; ++i) {
      if (!f.even) values.push_back(get(x_bytes));
      for (std::size_t p = 0; p < parts; ++p) values.push_back(get(ordinate_bytes));
    }
    close(open, 58, "found");
    return values;
  }

  static bool is_delimiter_after(std::string_view rest) {
    const std::size_t e = rest.find('\n');
    std::string_view first = rest.substr(0, e);
    if (trim(first).empty() && e != std::string_view::npos) {
      const std::string_view next = rest.substr(e + 1);
      first = next.substr(0, next.find('\n'));
    }
    return is_delimiter(first);
  }
};

// ---- the recording from the time histories ----

bool is_none(std::string_view s) {
  const std::string l = lower(trim(s));
  return l.empty() || l == "none";
}

std::string unit_of(std::string_view label) {
  std::string u;
  for (char c : trim(label)) {
    if (c != ' ') u.push_back(c);
  }
  const std::string l = lower(u);
  if (l == "m/s^2" || l == "m/s2" || l == "m/s**2" || l == "m/s\xc2\xb2" || l == "ms^-2" ||
      l == "m/sec^2" || l == "m/sec2") {
    return "m/s^2";
  }
  if (l == "g") return "g";
  if (u == "N" || l == "newton") return "N";
  return u;
}

bool is_time_history(const UffFunction& f) {
  if (f.function_type == 1) return true;
  if (f.function_type != 0) return false;
  const std::string u = lower(trim(f.abscissa.unit));
  return f.abscissa.data_type == 17 || u == "s" || u == "sec" || u == "seconds";
}

const char* function_name(int type) {
  static const char* kNames[] = {"general",
                                 "time response",
                                 "auto spectrum",
                                 "cross spectrum",
                                 "FRF",
                                 "transmissibility",
                                 "coherence",
                                 "auto correlation",
                                 "cross correlation",
                                 "PSD",
                                 "ESD",
                                 "probability density",
                                 "spectrum",
                                 "cumulative frequency distribution",
                                 "peaks valley",
                                 "stress/cycles",
                                 "strain/cycles",
                                 "orbit",
                                 "mode indicator function",
                                 "force pattern",
                                 "partial power",
                                 "partial coherence",
                                 "eigenvalue",
                                 "eigenvector",
                                 "shock response spectrum",
                                 "FIR filter",
                                 "multiple coherence",
                                 "order function"};
  return type >= 0 && type < 28 ? kNames[type] : "unknown";
}

// Record 7 prints the increment as E13.5, six significant digits (five in Fortran's 0.ddddd
// form): 1/5120 s reads back as 1.95312E-04, 3.2 ppm off. A rate within the rounding of the
// printed digits (half a unit of the last, at least 1 ppm as for CSV time columns) of an
// integer is that integer.
double rate_from_increment(double increment, int digits) {
  double rate = 1.0 / increment;
  const double tol = std::max(1e-6, 0.5 * std::pow(10.0, 1 - std::clamp(digits, 1, 17)));
  if (std::abs(rate - std::round(rate)) <= tol * rate && std::round(rate) > 0) {
    rate = std::round(rate);
  }
  return rate;
}

// "DD-MMM-YY HH:MM:SS" (the SDRC form of ID line 3), with a four-digit year too, or
// "YYYY-MM-DD HH:MM:SS" / "YYYY-MM-DDTHH:MM:SS" at the start of an ID line.
bool parse_date(std::string_view s, int& y, int& mo, int& d, int& h, int& mi, int& sec) {
  s = trim(s);
  auto num = [&](std::size_t pos, std::size_t n, int& out) {
    if (pos + n > s.size()) return false;
    out = 0;
    for (std::size_t i = pos; i < pos + n; ++i) {
      if (!std::isdigit(static_cast<unsigned char>(s[i]))) return false;
      out = out * 10 + (s[i] - '0');
    }
    return true;
  };
  auto clock = [&](std::size_t pos) {
    return pos + 8 <= s.size() && s[pos + 2] == ':' && s[pos + 5] == ':' && num(pos, 2, h) &&
           num(pos + 3, 2, mi) && num(pos + 6, 2, sec) &&
           (pos + 8 == s.size() || !std::isdigit(static_cast<unsigned char>(s[pos + 8])));
  };
  bool ok = false;
  if (s.size() >= 19 && s[4] == '-' && s[7] == '-' && (s[10] == ' ' || s[10] == 'T')) {
    ok = num(0, 4, y) && num(5, 2, mo) && num(8, 2, d) && clock(11);
  } else if (s.size() >= 18 && s[2] == '-' && s[6] == '-') {
    static const char* kMonths[] = {"jan", "feb", "mar", "apr", "may", "jun",
                                    "jul", "aug", "sep", "oct", "nov", "dec"};
    const std::string m = lower(s.substr(3, 3));
    mo = 0;
    for (int i = 0; i < 12; ++i) {
      if (m == kMonths[i]) mo = i + 1;
    }
    if (mo > 0 && num(0, 2, d)) {
      if (num(7, 4, y) && s.size() >= 20 && s[11] == ' ') {
        ok = clock(12);
      } else if (num(7, 2, y) && s[9] == ' ') {
        // Two-digit years: 70-99 in the 1900s, as the SDRC-era software meant them.
        y += y >= 70 ? 1900 : 2000;
        ok = clock(10);
      }
    }
  }
  static const int kDays[] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return ok && mo >= 1 && mo <= 12 && d >= 1 && d <= kDays[mo - 1] && h < 24 && mi < 60 &&
         sec < 61;
}

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's days_from_civil).
std::int64_t days_from_civil(int y, int m, int d) {
  y -= m <= 2;
  const int era = (y >= 0 ? y : y - 399) / 400;
  const int yoe = y - era * 400;
  const int doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const int doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return static_cast<std::int64_t>(era) * 146097 + doe - 719468;
}

std::string dof_name(int node, int direction) {
  static const char kAxes[] = {'x', 'y', 'z'};
  const int a = std::abs(direction);
  if (a == 0 || a > 6) return fmt::format("n{}", node);
  return fmt::format("n{}_{}{}{}", node, direction < 0 ? '-' : '+', a > 3 ? "r" : "",
                     kAxes[(a - 1) % 3]);
}

std::vector<UffFunction> parse(std::string_view bytes, const std::string& where) {
  Parser p{Cursor(bytes), where, {}};
  p.run();
  return std::move(p.out);
}

Recording recording(const std::vector<UffFunction>& functions, const std::string& where) {
  std::vector<const UffFunction*> time;
  std::map<int, int> others;
  for (const auto& f : functions) {
    if (is_time_history(f)) {
      time.push_back(&f);
    } else {
      ++others[f.function_type];
    }
  }
  std::vector<std::string> held;
  for (const auto& [type, count] : others) {
    held.push_back(fmt::format("{} {} (type {})", count, function_name(type), type));
  }
  if (time.empty()) {
    if (functions.empty()) {
      throw DataError(fmt::format("{}: no dataset 58 (function at nodal DOF) in the file", where));
    }
    if (others.count(4) != 0) {
      throw DataError(fmt::format(
          "{}: the file holds FRFs ({}) and no time history: read them with `damprig frf {}` or "
          "`damprig identify --frf {}`",
          where, fmt::join(held, ", "), where, where));
    }
    throw DataError(fmt::format(
        "{}: no time history (dataset 58 function type 1) in the file; it holds {}", where,
        fmt::join(held, ", ")));
  }

  // Every record must be a real, evenly sampled history of one length, rate and start.
  std::vector<double> rates;
  for (const UffFunction* f : time) {
    const std::string dof = dof_name(f->response_node, f->response_direction);
    if (f->is_complex()) {
      throw DataError(fmt::format(
          "{}:{}: record '{}' ({}) is a spectrum, not a time history: its ordinate data type {} "
          "is complex",
          where, f->line, f->id[0], dof, f->ordinate_type));
    }
    if (!f->even) {
      throw DataError(fmt::format("{}:{}: time record '{}' ({}) has an uneven abscissa: a "
                                  "recording needs evenly spaced samples",
                                  where, f->line, f->id[0], dof));
    }
    const double rate = rate_from_increment(f->abscissa_increment, f->increment_digits);
    if (!std::isfinite(rate) || !(rate > 0)) {
      throw DataError(fmt::format("{}:{}: abscissa increment {:g} s gives no usable sample rate",
                                  where, f->line, f->abscissa_increment));
    }
    if (!(std::abs(f->abscissa_min * rate) < 9e15)) {
      throw DataError(fmt::format("{}:{}: abscissa minimum {:g} s is out of range", where,
                                  f->line, f->abscissa_min));
    }
    rates.push_back(rate);
  }
  const UffFunction& f0 = *time.front();
  const double rate = rates.front();
  const std::int64_t first = std::llround(f0.abscissa_min * rate);
  bool same = true;
  for (std::size_t i = 0; i < time.size(); ++i) {
    same = same && time[i]->n_points == f0.n_points &&
           std::abs(rates[i] - rate) <= 1e-9 * rate &&
           std::llround(time[i]->abscissa_min * rate) == first;
  }
  if (!same) {
    std::vector<std::string> list;
    for (std::size_t i = 0; i < time.size(); ++i) {
      list.push_back(fmt::format(
          "{} (line {}): {} points at {:.10g} Hz from {:g} s",
          dof_name(time[i]->response_node, time[i]->response_direction), time[i]->line,
          time[i]->n_points, rates[i], time[i]->abscissa_min));
    }
    throw DataError(fmt::format("{}: the time records differ in length, sample rate or start, so "
                                "they are not one recording: {}",
                                where, fmt::join(list, "; ")));
  }

  std::vector<ChannelInfo> channels;
  std::vector<double> sign;
  std::vector<std::string> negated, assumed;
  std::map<std::string, int> used;
  for (const UffFunction* f : time) {
    ChannelInfo ci;
    const int dir = f->response_direction;
    // A record measured along -axis is negated so that the channel points along +axis, the
    // sensor-frame convention every damprig channel follows.
    const int pos_dir = std::abs(dir);
    ci.name = dof_name(f->response_node, pos_dir);
    if (const int n = ++used[ci.name]; n > 1) ci.name += fmt::format("_{}", n);
    if (pos_dir >= 1 && pos_dir <= 3) ci.axis = static_cast<char>('x' + pos_dir - 1);
    if (!is_none(f->response_entity)) ci.sensor_id = f->response_entity;
    const std::string unit = unit_of(f->ordinate.unit);
    if (f->ordinate.data_type == 13 || unit == "N") {
      ci.unit = "N";
      ci.axis = '-';
    } else if (is_none(f->ordinate.unit)) {
      ci.unit = "m/s^2";
      assumed.push_back(ci.name);
    } else {
      ci.unit = unit;
    }
    sign.push_back(dir < 0 ? -1.0 : 1.0);
    if (dir < 0) {
      negated.push_back(fmt::format("{} (the file's direction {})", ci.name,
                                    dof_name(f->response_node, dir)));
    }
    channels.push_back(std::move(ci));
  }

  Recording rec;
  rec.data = SignalBlock(channels, f0.n_points, rate, first);
  for (std::size_t c = 0; c < time.size(); ++c) {
    auto out = rec.data.channel(c);
    const auto& re = time[c]->re;
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = sign[c] * re[i];
  }
  auto& extra = rec.meta.extra;
  rec.meta.source = "file://" + where;
  extra["import.format"] = "UFF58";
  extra["import.id"] = f0.id[0];
  extra["import.sample_rate"] =
      fmt::format("{:g} Hz from the abscissa increment {:g} s", rate, f0.abscissa_increment);
  if (!negated.empty()) {
    extra["import.directions"] = fmt::format(
        "negated to point along +axis: {}", fmt::join(negated, ", "));
  }
  if (!assumed.empty()) {
    extra["import.unit"] = fmt::format(
        "m/s^2 assumed for {} (no units label in record 9; give --unit)", fmt::join(assumed, ", "));
  }
  if (!held.empty()) {
    extra["import.skipped"] = fmt::format("records that are not time histories: {}",
                                          fmt::join(held, ", "));
  }
  // ID line 3 dates the function (SDRC), some writers use line 1 or 2. The clock is the lab's
  // local time, its zone unknown: taken as UTC and said so.
  for (std::size_t i : {2u, 1u, 0u}) {
    int y = 0, mo = 0, d = 0, h = 0, mi = 0, s = 0;
    if (!parse_date(f0.id[i], y, mo, d, h, mi, s)) continue;
    rec.meta.start_time_utc =
        fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.000000Z", y, mo, d, h, mi, s);
    rec.meta.start_time_unix_ns =
        ((days_from_civil(y, mo, d) * 86400) + h * 3600 + mi * 60 + s) * 1000000000LL;
    extra["import.start_time"] = fmt::format(
        "from ID line {} '{}', a local time of unknown zone taken as UTC", i + 1,
        std::string(trim(f0.id[i])));
    break;
  }
  return rec;
}

}  // namespace
}  // namespace uff_format

std::string uff_dof_name(int node, int direction) { return uff_format::dof_name(node, direction); }

const char* uff_function_name(int function_type) {
  return uff_format::function_name(function_type);
}

bool uff_is_time_history(const UffFunction& function) {
  return uff_format::is_time_history(function);
}

std::string uff_unit(std::string_view label) {
  return uff_format::is_none(label) ? std::string() : uff_format::unit_of(label);
}

std::vector<UffFunction> parse_uff(std::string_view bytes, const std::string& where) {
  return uff_format::parse(bytes, where);
}

std::vector<UffFunction> read_uff_functions(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw IoError(fmt::format("{}: {}", where, std::filesystem::exists(path, ec)
                                                   ? "not a regular file"
                                                   : "no such file"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(fmt::format("{}: cannot open", where));
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IoError(fmt::format("{}: read failed", where));
  const std::string bytes = ss.str();
  return parse_uff(bytes, where);
}

Recording uff_recording(const std::vector<UffFunction>& functions, const std::string& where) {
  return uff_format::recording(functions, where);
}

namespace formats {

Recording read_uff(const std::filesystem::path& path) {
  const std::string where = path.string();
  Recording rec = uff_recording(read_uff_functions(path), where);
  log_info(fmt::format("{}: UFF dataset 58: {} channels at {:g} Hz, {} samples", where,
                       rec.data.n_channels(), rec.data.sample_rate_hz(), rec.data.n_samples()));
  return rec;
}

}  // namespace formats
}  // namespace damprig::acquisition
