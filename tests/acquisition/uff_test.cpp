// UFF dataset 58 / 58b: files written here by a small writer that follows the SDRC record
// formats on its own (fixed-width Fortran fields, 58b bytes packed by hand), read back through
// read_recording and parse_uff.
#include "damprig/acquisition/uff.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/errors.hpp"
#include "test_support.hpp"

namespace uff_test {

using damprig::DataError;
using damprig::Recording;
using damprig::acquisition::UffFunction;

// printf into a std::string: the Fortran edit descriptors map onto fixed-width C formats.
template <typename... A>
std::string f(const char* format, A... a) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, a...);
  return buf;
}

// One dataset 58 as the SDRC description lays it out.
struct Function {
  std::string id1 = "NONE", id3 = "NONE";
  int type = 1;  // time response
  int node = 1, dir = 1, ref_node = 0, ref_dir = 0;
  int ordinate = 2;  // 2 real single, 4 real double, 5 complex single, 6 complex double
  bool even = true;
  double x0 = 0.0, dx = 1.0 / 5120;
  int abscissa_type = 17;  // time
  std::string abscissa_unit = "s";
  int ordinate_type = 12;  // acceleration
  std::string unit = "g";
  int denominator_type = 0;
  std::string denominator_unit = "NONE";
  std::vector<double> x, re, im;
};

std::string header(const Function& fn, std::size_t n, const std::string& eol) {
  std::string s;
  s += fn.id1 + eol + "NONE" + eol + fn.id3 + eol + "NONE" + eol + "NONE" + eol;
  // Record 6: Format(2(I5,I10),2(1X,10A1,I10,I4))
  s += f("%5d%10d%5d%10d %-10s%10d%4d %-10s%10d%4d", fn.type, 1, 0, 0, "NONE", fn.node, fn.dir,
         "NONE", fn.ref_node, fn.ref_dir) +
       eol;
  // Record 7: Format(3I10,3E13.5)
  s += f("%10d%10d%10d%13.5E%13.5E%13.5E", fn.ordinate, static_cast<int>(n), fn.even ? 1 : 0,
         fn.even ? fn.x0 : 0.0, fn.even ? fn.dx : 0.0, 0.0) +
       eol;
  // Records 8-11: Format(I10,3I5,2(1X,20A1))
  auto axis = [&](int type, const char* label, const std::string& unit) {
    return f("%10d%5d%5d%5d %-20s %-20s", type, 0, 0, 0, label, unit.c_str()) + eol;
  };
  s += axis(fn.abscissa_type, "Time", fn.abscissa_unit);
  s += axis(fn.ordinate_type, "Acceleration", fn.unit);
  s += axis(fn.denominator_type, "NONE", fn.denominator_unit);
  s += axis(0, "NONE", "NONE");
  return s;
}

// ASCII dataset 58, record 12 in the format of the SDRC table for the ordinate type.
std::string ascii58(const Function& fn, const std::string& eol = "\n") {
  const std::size_t n = fn.re.size();
  std::string s = "    -1" + eol + "    58" + eol + header(fn, n, eol);
  const bool single = fn.ordinate == 2 || fn.ordinate == 5;
  const bool complex = fn.ordinate == 5 || fn.ordinate == 6;
  std::vector<double> flat;
  for (std::size_t i = 0; i < n; ++i) {
    if (!fn.even) flat.push_back(fn.x[i]);
    flat.push_back(fn.re[i]);
    if (complex) flat.push_back(fn.im[i]);
  }
  std::string line;
  if (single) {  // 6E13.5
    for (std::size_t k = 0; k < flat.size(); ++k) {
      line += f("%13.5E", flat[k]);
      if (k % 6 == 5 || k + 1 == flat.size()) s += line + eol, line.clear();
    }
  } else if (fn.even) {  // 4E20.12
    for (std::size_t k = 0; k < flat.size(); ++k) {
      line += f("%20.12E", flat[k]);
      if (k % 4 == 3 || k + 1 == flat.size()) s += line + eol, line.clear();
    }
  } else if (!complex) {  // 2(E13.5,E20.12)
    for (std::size_t k = 0; k < flat.size(); ++k) {
      line += f(k % 2 == 0 ? "%13.5E" : "%20.12E", flat[k]);
      if (k % 4 == 3 || k + 1 == flat.size()) s += line + eol, line.clear();
    }
  } else {  // E13.5,2E20.12
    for (std::size_t i = 0; i < n; ++i) {
      s += f("%13.5E%20.12E%20.12E", flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]) + eol;
    }
  }
  return s + "    -1" + eol;
}

void put(std::string& s, const void* p, std::size_t bytes, bool big) {
  unsigned char b[8];
  std::memcpy(b, p, bytes);
  bool host_little = true;
  {
    const std::uint16_t one = 1;
    unsigned char c;
    std::memcpy(&c, &one, 1);
    host_little = c == 1;
  }
  if (big == host_little) {
    for (std::size_t i = 0; i < bytes / 2; ++i) std::swap(b[i], b[bytes - 1 - i]);
  }
  s.append(reinterpret_cast<const char*>(b), bytes);
}

// Binary 58b: the 58b id line, the 11 ASCII records, the raw values, the closing -1.
std::string binary58(const Function& fn, bool big_endian, std::size_t x_bytes = 4,
                     long long announced = -1) {
  const std::size_t n = fn.re.size();
  const bool single = fn.ordinate == 2 || fn.ordinate == 5;
  const bool complex = fn.ordinate == 5 || fn.ordinate == 6;
  std::string data;
  for (std::size_t i = 0; i < n; ++i) {
    if (!fn.even) {
      if (x_bytes == 4) {
        const float v = static_cast<float>(fn.x[i]);
        put(data, &v, 4, big_endian);
      } else {
        put(data, &fn.x[i], 8, big_endian);
      }
    }
    for (int p = 0; p < (complex ? 2 : 1); ++p) {
      const double v = p == 0 ? fn.re[i] : fn.im[i];
      if (single) {
        const float g = static_cast<float>(v);
        put(data, &g, 4, big_endian);
      } else {
        put(data, &v, 8, big_endian);
      }
    }
  }
  const long long bytes = announced >= 0 ? announced : static_cast<long long>(data.size());
  // Format(I6,1A1,I6,I6,I12,I12,I6,I6,I12,I12)
  std::string s = "    -1\n" +
                  f("%6d%c%6d%6d%12d%12lld%6d%6d%12d%12d", 58, 'b', big_endian ? 2 : 1, 2, 11,
                    bytes, 0, 0, 0, 0) +
                  "\n" + header(fn, n, "\n");
  return s + data + "    -1\n";
}

// Datasets a Test.Lab export carries besides the functions: 151 (header) and 164 (units).
std::string other_datasets() {
  return "    -1\n   151\nproject\nmodel\nNONE\nNONE\nNONE\nNONE\n    -1\n"
         "    -1\n   164\n         1SI - mks (Newton)  2\n"
         "  1.00000000000000E+00  1.00000000000000E+00  1.00000000000000E+00\n"
         "  2.73150000000000E+02\n    -1\n";
}

std::string nodes_2411() {
  return "    -1\n  2411\n         1         1         1        11\n"
         "   0.0000000000000000D+00   0.0000000000000000D+00   0.0000000000000000D+00\n"
         "        -1\n    -1\n";
}

void write(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

// Sample i of a three-tone test signal; c selects a channel.
double signal(int c, std::size_t i) {
  const double t = static_cast<double>(i) / 5120.0;
  return (0.3 + 0.2 * c) * std::sin(2 * M_PI * 310 * t + c) + 0.05 * std::cos(2 * M_PI * 17 * t);
}

Function time_record(int node, int dir, std::size_t n, int ordinate = 2) {
  Function fn;
  fn.node = node;
  fn.dir = dir;
  fn.ordinate = ordinate;
  for (std::size_t i = 0; i < n; ++i) fn.re.push_back(signal(std::abs(dir), i));
  return fn;
}

// The DataError message of reading `path`, or "" if it read.
std::string refusal(const std::filesystem::path& path) {
  try {
    damprig::acquisition::read_recording(path);
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

std::string parse_refusal(const std::string& bytes) {
  try {
    damprig::acquisition::parse_uff(bytes, "t.uff");
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace uff_test

TEST_CASE("uff: three axes in g read as m/s^2 channels at the file's rate", "[uff][io]") {
  namespace u = uff_test;
  damprig::test::TempDir dir;
  const std::size_t n = 1000;
  std::string text = u::other_datasets();
  for (int axis = 1; axis <= 3; ++axis) {
    u::Function fn = u::time_record(7, axis, n);
    fn.id1 = "Point7 accel";
    fn.id3 = "06-Mar-15 10:23:45";
    fn.x0 = 0.5;
    text += u::ascii58(fn);
  }
  text += u::nodes_2411();
  u::write(dir / "rig.uff", text);
  const Recording rec = damprig::acquisition::read_recording(dir / "rig.uff");
  const auto& d = rec.data;
  // 1/5120 s is printed 1.95312E-04 (3.2 ppm off): the rate snaps to the integer.
  CHECK(d.sample_rate_hz() == 5120.0);
  REQUIRE(d.n_channels() == 3);
  CHECK(d.n_samples() == n);
  CHECK(d.first_sample_index() == 2560);  // abscissa minimum 0.5 s
  const char axes[] = {'x', 'y', 'z'};
  const char* names[] = {"n7_+x", "n7_+y", "n7_+z"};
  for (std::size_t c = 0; c < 3; ++c) {
    CHECK(d.info(c).axis == axes[c]);
    CHECK(d.info(c).name == names[c]);
    CHECK(d.info(c).unit == "m/s^2");
    for (std::size_t i = 0; i < n; ++i) {
      // E13.5 keeps 6 significant digits: 5e-6 relative, plus the absolute rounding of the
      // smallest printed values near the zero crossings.
      REQUIRE(d.channel(c)[i] == Approx(9.80665 * u::signal(static_cast<int>(c) + 1, i))
                                     .epsilon(1e-5)
                                     .margin(1e-9));
    }
  }
  CHECK(rec.meta.source == "file://" + (dir / "rig.uff").string());
  CHECK(rec.meta.extra.at("import.format") == "UFF58");
  CHECK(rec.meta.extra.at("import.id") == "Point7 accel");
  CHECK(u::has(rec.meta.extra.at("import.converted"), "from g (x 9.80665)"));
  CHECK(rec.meta.start_time_utc == "2015-03-06T10:23:45.000000Z");
  CHECK(rec.meta.start_time_unix_ns == 1425637425LL * 1000000000LL);
}

TEST_CASE("uff: real double values keep 12 digits, negative directions are negated",
          "[uff][io]") {
  namespace u = uff_test;
  damprig::test::TempDir dir;
  const std::size_t n = 257;
  u::Function y = u::time_record(3, -2, n, 4);
  y.unit = "m/s**2";
  u::Function z = u::time_record(3, 3, n, 4);
  z.unit = "m/s2";
  u::write(dir / "d.unv", u::ascii58(y) + u::ascii58(z));
  const Recording rec = damprig::acquisition::read_recording(dir / "d.unv");
  REQUIRE(rec.data.n_channels() == 2);
  CHECK(rec.data.info(0).name == "n3_+y");
  CHECK(rec.data.info(0).axis == 'y');
  CHECK(rec.data.info(0).unit == "m/s^2");
  CHECK(rec.data.info(1).unit == "m/s^2");
  CHECK(u::has(rec.meta.extra.at("import.directions"), "n3_+y (the file's direction n3_-y)"));
  for (std::size_t i = 0; i < n; ++i) {
    // E20.12: 13 significant digits, 5e-13 relative.
    REQUIRE(rec.data.channel(0)[i] == Approx(-u::signal(2, i)).epsilon(1e-12).margin(1e-15));
    REQUIRE(rec.data.channel(1)[i] == Approx(u::signal(3, i)).epsilon(1e-12).margin(1e-15));
  }
  CHECK(rec.meta.extra.count("import.converted") == 0);
}

TEST_CASE("uff: CRLF line ends, D exponents and touching fields are read", "[uff][io]") {
  namespace u = uff_test;
  damprig::test::TempDir dir;
  u::Function fn = u::time_record(1, 1, 12);
  std::string text = u::ascii58(fn, "\r\n");
  u::write(dir / "crlf.uff", text);
  const Recording rec = damprig::acquisition::read_recording(dir / "crlf.uff");
  CHECK(rec.data.n_samples() == 12);
  CHECK(rec.data.channel(0)[11] == Approx(9.80665 * u::signal(1, 11)).epsilon(1e-5));

  // Hand-made record 12 lines: fixed-width E13.5 fields whose three-digit exponents leave no
  // blank between them, a line of touching 12-character numbers from a writer that ignored
  // the widths, D exponents, and Fortran's exponent without its letter.
  u::Function g;
  g.re.assign(12, 0.0);
  g.unit = "m/s^2";
  const std::string h = "    -1\n    58\n" + u::header(g, 12, "\n");
  const std::string data = "-1.23450E-100-2.34560E+100  3.00000E+00 -4.00000E+00 -5.00000E+00"
                           "  6.00000E+00\n"
                           "-1.23450E+00-2.34560E+00 3.5D+01\n"
                           "  0.12345D+01  0.12345-100 -0.50000E+00\n";
  const auto fns = damprig::acquisition::parse_uff(h + data + "    -1\n", "t.uff");
  REQUIRE(fns.size() == 1);
  const std::vector<double> expect = {-1.2345e-100, -2.3456e100, 3, -4, -5, 6,
                                      -1.2345,      -2.3456,     35, 1.2345, 0.12345e-100, -0.5};
  REQUIRE(fns[0].re.size() == expect.size());
  for (std::size_t i = 0; i < expect.size(); ++i) {
    CHECK(fns[0].re[i] == Approx(expect[i]).epsilon(1e-12));
  }
}

TEST_CASE("uff: spectra, FRFs, uneven abscissas and complex values parse", "[uff]") {
  namespace u = uff_test;
  // Complex double, uneven abscissa (E13.5,2E20.12): an FRF at 5 frequencies.
  u::Function frf;
  frf.type = 4;
  frf.ordinate = 6;
  frf.even = false;
  frf.node = 2, frf.dir = 3, frf.ref_node = 9, frf.ref_dir = -3;
  frf.abscissa_type = 18, frf.abscissa_unit = "Hz";
  frf.unit = "m/s^2", frf.denominator_type = 13, frf.denominator_unit = "N";
  frf.x = {10, 12.5, 20, 40, 80};
  frf.re = {0.1, -0.2, 0.3, -0.4, 0.5};
  frf.im = {-1e-3, 2e-3, -3e-3, 4e-3, -5e-3};
  // Complex single, even (6E13.5): 7 bins.
  u::Function cs = frf;
  cs.ordinate = 5, cs.even = true, cs.x0 = 0.0, cs.dx = 0.5;
  cs.re = {1, 2, 3, 4, 5, 6, 7};
  cs.im = {-1, -2, -3, -4, -5, -6, -7};
  // Real double, uneven (2(E13.5,E20.12)): 3 pairs.
  u::Function ru;
  ru.type = 6, ru.ordinate = 4, ru.even = false;
  ru.x = {1, 2, 4};
  ru.re = {0.25, 0.5, 0.75};
  const auto fns =
      damprig::acquisition::parse_uff(u::ascii58(frf) + u::ascii58(cs) + u::ascii58(ru), "t.uff");
  REQUIRE(fns.size() == 3);
  const UffFunction& a = fns[0];
  CHECK(a.function_type == 4);
  CHECK(a.response_node == 2);
  CHECK(a.response_direction == 3);
  CHECK(a.reference_node == 9);
  CHECK(a.reference_direction == -3);
  CHECK(a.ordinate_type == 6);
  CHECK_FALSE(a.even);
  CHECK(a.n_points == 5);
  CHECK(a.x == frf.x);
  CHECK(a.ordinate.unit == "m/s^2");
  CHECK(a.denominator.data_type == 13);
  CHECK(a.denominator.unit == "N");
  CHECK(a.abscissa.unit == "Hz");
  for (std::size_t i = 0; i < 5; ++i) {
    CHECK(a.re[i] == Approx(frf.re[i]).epsilon(1e-12));
    CHECK(a.im[i] == Approx(frf.im[i]).epsilon(1e-12));
  }
  const UffFunction& b = fns[1];
  CHECK(b.even);
  CHECK(b.abscissa_increment == 0.5);
  CHECK(b.x.empty());
  CHECK(b.re == cs.re);
  CHECK(b.im == cs.im);
  const UffFunction& c = fns[2];
  CHECK(c.im.empty());
  CHECK(c.x == ru.x);
  CHECK(c.re == ru.re);
  CHECK(damprig::acquisition::uff_dof_name(4, -5) == "n4_-ry");
  CHECK(damprig::acquisition::uff_dof_name(4, 0) == "n4");
}

TEST_CASE("uff: binary 58b in either byte order", "[uff]") {
  namespace u = uff_test;
  u::Function d = u::time_record(1, 1, 33, 4);
  u::Function s = u::time_record(1, 2, 33, 2);
  u::Function frf;
  frf.type = 4, frf.ordinate = 6, frf.even = false;
  frf.x = {5, 10, 15};
  frf.re = {1.5, -2.5, 3.5};
  frf.im = {0.125, 0.25, -0.5};
  for (bool big : {false, true}) {
    INFO("big endian " << big);
    const std::string text = u::other_datasets() + u::binary58(d, big) + u::binary58(s, big) +
                             u::binary58(frf, big) + u::binary58(frf, big, 8) +
                             u::nodes_2411();
    const auto fns = damprig::acquisition::parse_uff(text, "b.uff");
    REQUIRE(fns.size() == 4);
    CHECK(fns[0].binary);
    CHECK(fns[0].re == d.re);  // double values are bit-exact
    for (std::size_t i = 0; i < s.re.size(); ++i) {
      CHECK(fns[1].re[i] == static_cast<float>(s.re[i]));
    }
    // Uneven abscissa in single precision (SDRC) or double (some writers): the byte count
    // tells which.
    for (int k : {2, 3}) {
      CHECK(fns[k].x == frf.x);
      CHECK(fns[k].re == frf.re);
      CHECK(fns[k].im == frf.im);
    }
  }
  // A byte count that disagrees with record 7 is accepted only when the -1 follows the data.
  u::Function c = d;
  c.type = 4, c.ordinate = 6, c.im = c.re;
  CHECK(damprig::acquisition::parse_uff(u::binary58(c, false, 4, 33 * 8), "b.uff")[0].im == c.re);
  std::string floats_as_doubles = u::binary58(s, false);
  floats_as_doubles.replace(floats_as_doubles.find("\n         2") + 10, 1, "4");
  CHECK(u::has(u::parse_refusal(floats_as_doubles),
               "announces 132 bytes of data; its 33 points of ordinate type 4 take 264"));
  // 1e11 bytes: the widest count the I12 field holds, far beyond the file.
  const std::string huge = u::parse_refusal(u::binary58(d, false, 4, 100000000000LL));
  INFO(huge);
  CHECK(u::has(huge, "truncated"));
  // DEC VMS floating point is not IEEE.
  std::string vms = u::binary58(d, false);
  vms.replace(vms.find("58b") + 14, 1, "1");
  CHECK(u::has(u::parse_refusal(vms), "floating-point format 1 (DEC VMS)"));
}

TEST_CASE("uff: a force record in N and a record without units label", "[uff][io]") {
  namespace u = uff_test;
  damprig::test::TempDir dir;
  u::Function force = u::time_record(100, -3, 64);
  force.ordinate_type = 13, force.unit = "N";
  u::Function acc = u::time_record(1, 2, 64);
  acc.unit = "NONE";
  u::write(dir / "hammer.uff", u::ascii58(force) + u::ascii58(acc));
  const Recording rec = damprig::acquisition::read_recording(dir / "hammer.uff");
  REQUIRE(rec.data.n_channels() == 2);
  CHECK(rec.data.info(0).unit == "N");
  CHECK(rec.data.info(0).axis == '-');
  CHECK(rec.data.info(0).name == "n100_+z");
  CHECK(rec.data.channel(0)[5] == Approx(-u::signal(3, 5)).epsilon(1e-5));
  CHECK(rec.data.info(1).unit == "m/s^2");
  CHECK(rec.data.info(1).axis == 'y');
  CHECK(u::has(rec.meta.extra.at("import.unit"), "m/s^2 assumed for n1_+y"));
}

TEST_CASE("uff: what is refused, and where", "[uff][io]") {
  namespace u = uff_test;
  damprig::test::TempDir dir;
  const auto path = dir / "bad.uff";
  {
    // Records of different lengths are not one recording.
    u::write(path, u::ascii58(u::time_record(1, 1, 100)) + u::ascii58(u::time_record(1, 2, 90)));
    const std::string e = u::refusal(path);
    CHECK(u::has(e, "differ in length, sample rate or start"));
    CHECK(u::has(e, "n1_+x (line 1): 100 points at 5120 Hz"));
    CHECK(u::has(e, "n1_+y (line 32): 90 points at 5120 Hz"));
  }
  {
    // A different increment.
    u::Function b = u::time_record(1, 2, 100);
    b.dx = 1.0 / 2560;
    u::write(path, u::ascii58(u::time_record(1, 1, 100)) + u::ascii58(b));
    CHECK(u::has(u::refusal(path), "100 points at 2560 Hz"));
  }
  {
    // FRFs only: refused with the commands that read them.
    u::Function frf;
    frf.type = 4, frf.ordinate = 6, frf.dx = 1.0;
    frf.re = {1, 2}, frf.im = {0, 0};
    u::write(path, u::ascii58(frf));
    const std::string e = u::refusal(path);
    CHECK(u::has(e, "the file holds FRFs"));
    CHECK(u::has(e, "damprig frf " + path.string()));
    CHECK(u::has(e, "identify --frf"));
  }
  {
    // A complex time record.
    u::Function t = u::time_record(1, 1, 4, 5);
    t.im = t.re;
    u::write(path, u::ascii58(t));
    CHECK(u::has(u::refusal(path), "is a spectrum, not a time history"));
  }
  {
    // Truncated in record 12: 100 values announced, the file stops after the first 8 lines.
    std::string text = u::ascii58(u::time_record(1, 1, 100));
    std::size_t cut = 0;
    for (int i = 0; i < 13 + 8; ++i) cut = text.find('\n', cut) + 1;
    u::write(path, text.substr(0, cut));
    const std::string e = u::refusal(path);
    CHECK(u::has(e, path.string() + ":21: the file ends inside dataset 58 opened at line 1: 48 of "
                                    "the 100 values"));
    // ... or closed early.
    u::write(path, text.substr(0, cut) + "    -1\n");
    CHECK(u::has(u::refusal(path), path.string() + ":22: dataset 58 opened at line 1 ends after 48"));
    // ... or in the header.
    cut = 0;
    for (int i = 0; i < 9; ++i) cut = text.find('\n', cut) + 1;
    u::write(path, text.substr(0, cut));
    CHECK(u::has(u::refusal(path), ":9: the file ends inside dataset 58 opened at line 1: "
                                   "record 8 (abscissa) missing"));
  }
  {
    // A huge point count is refused before anything is allocated for it.
    u::Function t = u::time_record(1, 1, 6);
    std::string text = u::ascii58(t);
    const std::size_t r7 = text.find("\n         2") + 1;
    text.replace(r7, 30, u::f("%10d%10lld%10d", 2, 999999999LL, 1));
    CHECK(u::has(u::parse_refusal(text), "t.uff:9: record 7 announces 999999999 points"));
    text = u::ascii58(t);
    text.replace(r7, 30, u::f("%10d", 2) + " 9223372036854775807" + u::f("%10d", 1));
    CHECK(u::has(u::parse_refusal(text), "announces 9223372036854775807 points"));
  }
  // More values than announced, a missing closing -1, a bad ordinate type, junk between datasets.
  std::string text = u::ascii58(u::time_record(1, 1, 6));
  CHECK(u::has(u::parse_refusal(text.substr(0, text.size() - 7) + "  1.0\n    -1\n"),
               "more data after its last value"));
  CHECK(u::has(u::parse_refusal(text.substr(0, text.size() - 7)), "no closing -1"));
  std::string bad_type = text;
  bad_type.replace(bad_type.find("\n         2") + 10, 1, "3");
  CHECK(u::has(u::parse_refusal(bad_type), "t.uff:9: record 7: ordinate data type 3"));
  CHECK(u::has(u::parse_refusal(text + "hello\n"), "t.uff:16: 'hello' where a dataset begins"));
  CHECK(u::has(u::parse_refusal("    -1\n   151\nx\n"), "dataset 151 opened at line 1"));
  // No dataset 58 at all, and an empty file.
  u::write(path, u::other_datasets());
  CHECK(u::has(u::refusal(path), "no dataset 58"));
  u::write(path, "");
  CHECK(u::has(u::refusal(path), "no dataset 58"));
  CHECK_THROWS_AS(damprig::acquisition::read_uff_functions(dir / "missing.uff"), damprig::IoError);
}
