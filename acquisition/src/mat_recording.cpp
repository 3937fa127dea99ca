// MATLAB .mat files (v5 and v7.3) through libmatio. A damprig export holds `samples` (N x C,
// one column per channel: MATLAB's column-major order is damprig's channel-major order),
// `fs`, and a `damprig` struct whose fields a MATLAB user reads directly, plus the sidecar
// document as UTF-8 bytes so that a round trip keeps every key exactly. Any other .mat is read
// like a foreign HDF5 file: one 2-D numeric matrix (or equal-length vectors) and a rate from a
// scalar such as fs or dt, or a time vector.
#include <matio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "formats.hpp"
#include "h5_support.hpp"
#include "sidecar.hpp"

namespace damprig::acquisition::formats {
namespace {

struct MatCloser {
  void operator()(mat_t* m) const noexcept { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const noexcept { Mat_VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatCloser>;
using MatVar = std::unique_ptr<matvar_t, VarFreer>;

// libmatio prints its diagnostics to stderr unless given a log function: they are kept here
// and become part of damprig's own message instead.
thread_local std::string t_matio_message;
void matio_log(int /*level*/, char* message) {
  if (message != nullptr) t_matio_message = message;
}
void quiet_matio() {
  static std::once_flag once;
  std::call_once(once, [] { Mat_LogInitFunc("damprig", matio_log); });
}
std::string matio_cause() {
  std::string m = t_matio_message;
  t_matio_message.clear();
  return m.empty() ? std::string() : fmt::format(" ({})", m);
}

bool numeric_class(matio_classes c) {
  switch (c) {
    case MAT_C_DOUBLE:
    case MAT_C_SINGLE:
    case MAT_C_INT8:
    case MAT_C_UINT8:
    case MAT_C_INT16:
    case MAT_C_UINT16:
    case MAT_C_INT32:
    case MAT_C_UINT32:
    case MAT_C_INT64:
    case MAT_C_UINT64:
      return true;
    default:
      return false;
  }
}

// What a variable's values need to be kept exactly in a copy.
SampleType sample_type_of(matio_classes c) {
  switch (c) {
    case MAT_C_SINGLE:
    case MAT_C_INT8:
    case MAT_C_UINT8:
    case MAT_C_INT16:
    case MAT_C_UINT16:
      return SampleType::kFloat32;
    default:
      return SampleType::kFloat64;
  }
}

struct VarInfo {
  std::string name;
  matio_classes cls = MAT_C_EMPTY;
  std::size_t rows = 0, cols = 0;
  bool complex = false;
  bool rank2 = false;
  bool compressed = false;  // a v5 variable stored zlib-compressed
  bool numeric() const { return numeric_class(cls) && !complex && rank2; }
  std::size_t count() const { return rows * cols; }
  bool scalar() const { return numeric() && rows == 1 && cols == 1; }
  bool vector() const { return numeric() && (rows == 1) != (cols == 1) && count() > 1; }
  bool table() const { return numeric() && rows > 1 && cols > 1; }
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return s;
}

std::string describe(const VarInfo& v) { return fmt::format("{} ({} x {})", v.name, v.rows, v.cols); }

// The most values a variable of the file `where` can hold. Dimensions are what a variable's
// header claims, and libmatio 1.5 reads a v5 variable whose data is shorter than they say
// without an error (the rest comes from the bytes that follow, or zeros): a damaged header
// would have its values allocated for and then filled with whatever lies beyond. Every value
// takes at least a byte of the file (MATLAB may store small integers of a double matrix as
// 8-bit values), or of its inflated data when compressed, at most 1032 times the file
// (deflate's largest ratio; the HDF5 datasets of a v7.3 file may be compressed too).
double max_values(mat_t* mat, bool compressed, const std::string& where) {
  std::error_code ec;
  const std::uintmax_t file_bytes = std::filesystem::file_size(where, ec);
  if (ec) return std::numeric_limits<double>::infinity();
  const bool packed = compressed || Mat_GetVersion(mat) == MAT_FT_MAT73;
  return (packed ? 1032.0 : 1.0) * static_cast<double>(file_bytes);
}

[[noreturn]] void too_many_values(const std::string& name, std::size_t rows, std::size_t cols,
                                  const std::string& where) {
  std::error_code ec;
  throw IoError(fmt::format("{}: variable {} claims {} x {} values, more than the file ({} "
                            "bytes) can hold: its header is damaged",
                            where, name, rows, cols, std::filesystem::file_size(where, ec)));
}

// Values of a numeric variable as doubles, in MATLAB's column-major order. Refuses a variable
// whose stored size does not match its dimensions (a damaged file), so nothing reads past it.
std::vector<double> doubles_of(mat_t* mat, const matvar_t* v, const std::string& where) {
  std::size_t n = 1;
  for (int d = 0; d < v->rank; ++d) {
    if (v->dims[d] != 0 && n > (std::size_t{1} << 40) / v->dims[d]) {
      throw IoError(fmt::format("{}: variable {} is too large to be a recording", where,
                                v->name ? v->name : "?"));
    }
    n *= v->dims[d];
  }
  if (static_cast<double>(n) > max_values(mat, v->compression != MAT_COMPRESSION_NONE, where)) {
    too_many_values(v->name ? v->name : "?", v->rank > 0 ? v->dims[0] : 0,
                    v->rank > 1 ? v->dims[1] : 1, where);
  }
  const std::size_t elem = Mat_SizeOfClass(v->class_type);
  if (elem == 0 || v->data == nullptr || v->nbytes < n * elem) {
    throw IoError(fmt::format("{}: variable {} cannot be read (its data is missing or short)",
                              where, v->name ? v->name : "?"));
  }
  std::vector<double> out(n);
  auto copy = [&](const auto* p) {
    for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<double>(p[i]);
  };
  switch (v->class_type) {
    case MAT_C_DOUBLE: copy(static_cast<const double*>(v->data)); break;
    case MAT_C_SINGLE: copy(static_cast<const float*>(v->data)); break;
    case MAT_C_INT8: copy(static_cast<const std::int8_t*>(v->data)); break;
    case MAT_C_UINT8: copy(static_cast<const std::uint8_t*>(v->data)); break;
    case MAT_C_INT16: copy(static_cast<const std::int16_t*>(v->data)); break;
    case MAT_C_UINT16: copy(static_cast<const std::uint16_t*>(v->data)); break;
    case MAT_C_INT32: copy(static_cast<const std::int32_t*>(v->data)); break;
    case MAT_C_UINT32: copy(static_cast<const std::uint32_t*>(v->data)); break;
    case MAT_C_INT64: copy(static_cast<const std::int64_t*>(v->data)); break;
    case MAT_C_UINT64: copy(static_cast<const std::uint64_t*>(v->data)); break;
    default:
      throw IoError(fmt::format("{}: variable {} is not numeric", where, v->name ? v->name : "?"));
  }
  return out;
}

MatVar read_var(mat_t* mat, const std::string& name, const std::string& where) {
  h5::QuietErrors quiet;
  MatVar v(Mat_VarRead(mat, name.c_str()));
  if (!v) throw IoError(fmt::format("{}: cannot read variable {}{}", where, name, matio_cause()));
  return v;
}

std::vector<VarInfo> list_vars(mat_t* mat, const std::string& where) {
  h5::QuietErrors quiet;
  std::vector<VarInfo> out;
  // A damaged file can list garbage: a bound keeps the scan finite.
  for (int k = 0; k < 100000; ++k) {
    MatVar v(Mat_VarReadNextInfo(mat));
    if (!v) break;
    VarInfo i;
    i.name = v->name ? v->name : "";
    i.cls = v->class_type;
    i.complex = v->isComplex != 0;
    i.compressed = v->compression != MAT_COMPRESSION_NONE;
    i.rank2 = v->rank == 2 && v->dims != nullptr;
    if (i.rank2) {
      i.rows = v->dims[0];
      i.cols = v->dims[1];
    }
    if (!i.name.empty()) out.push_back(i);
  }
  if (out.empty()) {
    throw IoError(fmt::format("{}: the MAT file holds no variable{}", where, matio_cause()));
  }
  return out;
}

Recording read_damprig_mat(mat_t* mat, const std::string& where) {
  MatVar meta = read_var(mat, "damprig", where);
  {
    // libmatio 1.5 looks a field up without checking what a damaged file leaves it: no field
    // names, no field array (its size was absurd), or one shorter than the names. damprig
    // writes a 1 x 1 struct of named fields; anything else is refused before the lookup.
    const matvar_t* m = meta.get();
    const unsigned n_fields = Mat_VarGetNumberOfFields(meta.get());
    char* const* names = Mat_VarGetStructFieldnames(m);
    bool intact = m->class_type == MAT_C_STRUCT && m->rank == 2 && m->dims != nullptr &&
                  m->dims[0] == 1 && m->dims[1] == 1 && m->data != nullptr && names != nullptr &&
                  n_fields > 0 && m->nbytes == n_fields * sizeof(matvar_t*);
    for (unsigned i = 0; intact && i < n_fields; ++i) intact = names[i] != nullptr;
    if (!intact) {
      throw IoError(fmt::format("{}: the damprig struct is damaged: its fields cannot be read",
                                where));
    }
  }
  matvar_t* json = Mat_VarGetStructFieldByName(meta.get(), "sidecar_json_utf8", 0);
  if (json == nullptr || json->class_type != MAT_C_UINT8 || json->data == nullptr) {
    throw IoError(fmt::format("{}: the damprig struct lacks its sidecar_json_utf8 field", where));
  }
  const auto bytes = doubles_of(mat, json, where);
  std::string text(bytes.size(), '\0');
  for (std::size_t i = 0; i < bytes.size(); ++i) text[i] = static_cast<char>(static_cast<int>(bytes[i]));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw IoError(fmt::format("{}: damprig.sidecar_json_utf8 is not valid JSON: {}", where, e.what()));
  } catch (const nlohmann::json::exception& e) {
    // A number beyond a double's range is out_of_range, not a parse_error.
    throw IoError(fmt::format("{}: damprig.sidecar_json_utf8 is not valid JSON: {}", where, e.what()));
  }
  const sidecar::Contents sc = sidecar::from_json(j, where + ": damprig.sidecar_json_utf8");
  MatVar samples = read_var(mat, "samples", where);
  if (samples->rank != 2 || !numeric_class(samples->class_type) || samples->isComplex) {
    throw IoError(fmt::format("{}: samples must be a real N x C matrix", where));
  }
  const std::size_t n = samples->dims[0], nc = samples->dims[1];
  if (nc != sc.channels.size() || (sc.n_frames >= 0 && static_cast<std::size_t>(sc.n_frames) != n)) {
    throw DataError(fmt::format("{}: samples is {} x {}, its metadata describes {} x {}", where, n,
                                nc, sc.n_frames, sc.channels.size()));
  }
  if (!(sc.sample_rate_hz > 0)) throw DataError(fmt::format("{}: no sample rate in damprig", where));
  const auto values = doubles_of(mat, samples.get(), where);
  Recording rec;
  rec.meta = sc.meta;
  rec.gaps = sc.gaps;
  rec.sample_type = sample_type_of(samples->class_type);
  rec.data = SignalBlock(sc.channels, n, sc.sample_rate_hz, sc.first_sample_index);
  for (std::size_t c = 0; c < nc; ++c) {
    std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(c * n), n, rec.data.channel(c).begin());
  }
  return rec;
}

bool rate_name(const std::string& l) {
  return l == "fs" || l == "sample_rate" || l == "sample_rate_hz" || l == "sampling_rate" ||
         l == "samplerate" || l == "samplingrate" || l == "rate" || l == "sr" ||
         l == "sampling_frequency" || l == "sample_frequency";
}
bool interval_name(const std::string& l) {
  return l == "dt" || l == "sample_interval" || l == "sampling_interval" || l == "ts";
}
bool time_name(const std::string& l) { return l == "t" || l == "time" || l == "time_s"; }

Recording read_foreign_mat(mat_t* mat, const std::vector<VarInfo>& vars, const ReadOptions& options,
                           const std::string& where) {
  std::vector<std::string> numerics;
  for (const auto& v : vars) {
    if (v.numeric()) numerics.push_back(describe(v));
  }
  const std::string listing =
      numerics.empty() ? "none" : fmt::format("{}", fmt::join(numerics, ", "));
  // The samples: the named variable, else the one 2-D matrix, else equal-length vectors.
  std::vector<const VarInfo*> picks;
  if (!options.dataset.empty()) {
    for (const auto& v : vars) {
      if (v.name == options.dataset) picks.push_back(&v);
    }
    if (picks.empty() || !(picks[0]->table() || picks[0]->vector())) {
      throw IoError(fmt::format("{}: --dataset {}: no numeric matrix of that name (numeric "
                                "variables: {})",
                                where, options.dataset, listing));
    }
  } else {
    for (const auto& v : vars) {
      if (v.table()) picks.push_back(&v);
    }
    if (picks.size() > 1) {
      std::vector<std::string> names;
      for (const auto* p : picks) names.push_back(describe(*p));
      throw IoError(fmt::format("{}: several matrices could hold the samples: {}; name one with "
                                "--dataset",
                                where, fmt::join(names, ", ")));
    }
    if (picks.empty()) {
      for (const auto& v : vars) {
        if (v.vector() && !time_name(lower(v.name))) picks.push_back(&v);
      }
      for (const auto* p : picks) {
        if (p->count() != picks[0]->count()) {
          std::vector<std::string> names;
          for (const auto* q : picks) names.push_back(describe(*q));
          throw IoError(fmt::format("{}: the vectors differ in length ({}); name the samples "
                                    "with --dataset",
                                    where, fmt::join(names, ", ")));
        }
      }
      if (picks.empty()) {
        throw IoError(fmt::format("{}: no numeric matrix or vector to read as samples (numeric "
                                  "variables: {})",
                                  where, listing));
      }
    }
  }
  // Channels are the short dimension of a matrix (far more samples than channels).
  std::size_t n = 0, nch = 0;
  bool channels_in_rows = false;
  if (picks.size() == 1 && picks[0]->table()) {
    channels_in_rows = picks[0]->rows < picks[0]->cols;
    n = channels_in_rows ? picks[0]->cols : picks[0]->rows;
    nch = channels_in_rows ? picks[0]->rows : picks[0]->cols;
  } else {
    n = picks[0]->count();
    nch = picks.size();
  }
  if (nch > 256) {
    throw IoError(fmt::format("{}: {} is {} x {}: more than 256 channels either way; not a "
                              "recording",
                              where, picks[0]->name, picks[0]->rows, picks[0]->cols));
  }
  // Before the recording is allocated for what the headers claim (max_values says why).
  for (const auto* p : picks) {
    if (static_cast<double>(p->rows) * static_cast<double>(p->cols) >
        max_values(mat, p->compressed, where)) {
      too_many_values(p->name, p->rows, p->cols, where);
    }
  }

  double fs = options.sample_rate_hz;
  std::string rate_from = "the command line";
  if (!(fs > 0)) {
    std::vector<std::pair<std::string, double>> found;
    for (const auto& v : vars) {
      const std::string l = lower(v.name);
      if (!v.scalar() || !(rate_name(l) || interval_name(l))) continue;
      const double x = doubles_of(mat, read_var(mat, v.name, where).get(), where).at(0);
      if (!(std::isfinite(x) && x > 0)) continue;
      found.emplace_back(v.name, interval_name(l) ? 1.0 / x : x);
    }
    std::vector<double> distinct;
    for (const auto& [name, x] : found) {
      if (std::none_of(distinct.begin(), distinct.end(),
                       [&](double y) { return std::fabs(x - y) <= 1e-9 * x; }))
        distinct.push_back(x);
    }
    if (distinct.size() > 1) {
      std::vector<std::string> s;
      for (const auto& [name, x] : found) s.push_back(fmt::format("{} gives {:g} Hz", name, x));
      throw IoError(fmt::format("{}: the sample rate is ambiguous: {}; give --rate", where,
                                fmt::join(s, ", ")));
    }
    if (!distinct.empty()) {
      fs = distinct.front();
      rate_from = "variable " + found.front().first;
    }
  }
  if (!(fs > 0)) {
    for (const auto& v : vars) {
      if (!v.vector() || v.count() != n || !time_name(lower(v.name))) continue;
      const auto t = doubles_of(mat, read_var(mat, v.name, where).get(), where);
      if (!(t.back() > t.front())) continue;
      const double dt = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
      double worst = 0.0;
      for (std::size_t i = 1; i < t.size(); ++i) worst = std::max(worst, std::fabs(t[i] - t[i - 1] - dt));
      if (worst > 1e-3 * dt) {
        throw IoError(fmt::format("{}: time vector {} is not evenly spaced (a step differs from "
                                  "the mean {:g} s by {:g} s); give --rate",
                                  where, v.name, dt, worst));
      }
      fs = 1.0 / dt;
      rate_from = "time vector " + v.name;
      break;
    }
  }
  if (!(fs > 0)) {
    throw IoError(fmt::format("{}: no sample rate: no scalar fs, sample_rate, rate or dt and no "
                              "time vector t of {} values; give --rate",
                              where, n));
  }

  static const char kAxes[] = {'x', 'y', 'z'};
  std::vector<ChannelInfo> channels(nch);
  for (std::size_t c = 0; c < nch; ++c) {
    channels[c].name = picks.size() > 1 ? picks[c]->name : fmt::format("{}_{}", picks[0]->name, c);
    channels[c].axis = nch == 3 ? kAxes[c] : '-';
  }
  Recording rec;
  rec.data = SignalBlock(channels, n, fs);
  rec.sample_type = SampleType::kFloat32;
  for (std::size_t k = 0; k < picks.size(); ++k) {
    MatVar v = read_var(mat, picks[k]->name, where);
    if (sample_type_of(v->class_type) == SampleType::kFloat64) rec.sample_type = SampleType::kFloat64;
    const auto values = doubles_of(mat, v.get(), where);
    if (picks.size() > 1) {
      std::copy(values.begin(), values.end(), rec.data.channel(k).begin());
      continue;
    }
    // Column-major: (i, c) of an N x C matrix is values[c * N + i]; of a C x N one, values[i * C + c].
    for (std::size_t c = 0; c < nch; ++c) {
      auto x = rec.data.channel(c);
      for (std::size_t i = 0; i < n; ++i) x[i] = channels_in_rows ? values[i * nch + c] : values[c * n + i];
    }
  }
  rec.meta.source = "file://" + where;
  rec.meta.extra["import.variables"] =
      picks.size() == 1 ? fmt::format("{} ({} x {}, {})", picks[0]->name, picks[0]->rows,
                                      picks[0]->cols,
                                      channels_in_rows ? "channels in rows" : "channels in columns")
                        : fmt::format("{} vectors of {} values", picks.size(), n);
  rec.meta.extra["import.sample_rate"] = fmt::format("{:g} Hz from {}", fs, rate_from);
  rec.meta.extra["import.unit"] = "m/s^2 assumed (a MAT file names no unit; give --unit)";
  if (nch == 3) rec.meta.extra["import.axes"] = "x, y, z assumed in column order (give --channels)";
  return rec;
}

// Field variables for the damprig struct (the struct takes ownership of each).
matvar_t* char_var(const std::string& s) {
  // Characters outside ASCII are replaced: the readable fields are for people, the exact text
  // is in sidecar_json_utf8.
  std::string ascii = s;
  for (char& ch : ascii) {
    if (static_cast<unsigned char>(ch) > 127) ch = '?';
  }
  std::size_t dims[2] = {1, ascii.size()};
  return Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UINT8, 2, dims, ascii.data(), 0);
}
matvar_t* double_var(double x) {
  std::size_t dims[2] = {1, 1};
  return Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &x, 0);
}
matvar_t* bytes_var(const std::string& s) {
  std::size_t dims[2] = {1, s.size()};
  return Mat_VarCreate(nullptr, MAT_C_UINT8, MAT_T_UINT8, 2, dims, const_cast<char*>(s.data()), 0);
}

}  // namespace

Recording read_mat(const std::filesystem::path& path, const ReadOptions& options) {
  const std::string where = path.string();
  quiet_matio();
  MatFile mat;
  {
    h5::QuietErrors quiet;
    mat.reset(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  }
  if (!mat) {
    throw IoError(fmt::format("{}: not a readable MATLAB file (v4, v5 or v7.3){}", where,
                              matio_cause()));
  }
  const auto vars = list_vars(mat.get(), where);
  const bool ours = std::any_of(vars.begin(), vars.end(), [](const VarInfo& v) {
    return v.name == "damprig" && v.cls == MAT_C_STRUCT;
  });
  if (ours && options.dataset.empty()) return read_damprig_mat(mat.get(), where);
  Recording rec = read_foreign_mat(mat.get(), vars, options, where);
  log_info(fmt::format("{}: MAT {}: {} channels at {} Hz ({})", where,
                       Mat_GetVersion(mat.get()) == MAT_FT_MAT73 ? "v7.3" : "v5",
                       rec.data.n_channels(), rec.data.sample_rate_hz(),
                       rec.meta.extra["import.sample_rate"]));
  return rec;
}

void write_mat(const std::filesystem::path& path, const Recording& rec, const WriteOptions& options) {
  const std::string where = path.string();
  quiet_matio();
  const std::string& version = options.mat_version;
  if (version != "7.3" && version != "5") {
    throw ConfigError(fmt::format("{}: MAT version '{}': must be 5 or 7.3", where, version));
  }
  const SignalBlock& d = rec.data;
  const std::size_t n = d.n_samples(), nc = d.n_channels();
  const bool f64 = resolved_sample_type(options, rec) == SampleType::kFloat64;
  const std::size_t bytes = n * nc * (f64 ? 8 : 4);
  // A v5 variable's size is a 32-bit field.
  if (version == "5" && bytes >= (std::size_t{1} << 31) - 1024) {
    throw ConfigError(fmt::format("{}: {} MB of samples do not fit a MAT v5 variable (2 GB); "
                                  "write v7.3",
                                  where, bytes >> 20));
  }
  MatFile mat;
  {
    h5::QuietErrors quiet;
    mat.reset(Mat_CreateVer(path.c_str(), "damprig recording",
                            version == "7.3" ? MAT_FT_MAT73 : MAT_FT_MAT5));
  }
  if (!mat) throw IoError(fmt::format("{}: cannot create{}", where, matio_cause()));
  auto write = [&](matvar_t* raw, const char* what) {
    MatVar v(raw);
    if (!v) throw IoError(fmt::format("{}: cannot build {}{}", where, what, matio_cause()));
    h5::QuietErrors quiet;
    if (Mat_VarWrite(mat.get(), v.get(), MAT_COMPRESSION_NONE) != 0) {
      throw IoError(fmt::format("{}: cannot write {}{}", where, what, matio_cause()));
    }
  };
  {
    // N x C, column-major: the channel-major block as it is, or its float32 copy.
    std::size_t dims[2] = {n, nc};
    std::vector<float> f32;
    std::vector<double> all;
    for (std::size_t c = 0; c < nc; ++c) {
      const auto x = d.channel(c);
      if (f64) {
        all.insert(all.end(), x.begin(), x.end());
      } else {
        for (double v : x) f32.push_back(static_cast<float>(v));
      }
    }
    write(f64 ? Mat_VarCreate("samples", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, all.data(),
                              MAT_F_DONT_COPY_DATA)
              : Mat_VarCreate("samples", MAT_C_SINGLE, MAT_T_SINGLE, 2, dims, f32.data(),
                              MAT_F_DONT_COPY_DATA),
          "samples");
  }
  {
    double fs = d.sample_rate_hz();
    std::size_t dims[2] = {1, 1};
    write(Mat_VarCreate("fs", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &fs, 0), "fs");
  }
  const std::string json =
      sidecar::to_json(sidecar::contents_of(rec, f64 ? "double" : "float", f64 ? "float64" : "float32"))
          .dump();

  std::vector<std::string> names, units, axes;
  for (const auto& ci : d.channels()) {
    names.push_back(ci.name);
    units.push_back(ci.unit);
    axes.push_back(std::string(1, ci.axis));
  }
  const auto& m = rec.meta;
  const std::vector<std::pair<const char*, matvar_t*>> fields = {
      {"format", char_var("damprig-mat")},
      {"sample_rate_hz", double_var(d.sample_rate_hz())},
      {"first_sample_index", double_var(static_cast<double>(d.first_sample_index()))},
      {"channel_names", char_var(fmt::format("{}", fmt::join(names, ",")))},
      {"channel_units", char_var(fmt::format("{}", fmt::join(units, ",")))},
      {"channel_axes", char_var(fmt::format("{}", fmt::join(axes, ",")))},
      {"start_time_utc", char_var(m.start_time_utc)},
      {"rig_id", char_var(m.rig_id)},
      {"campaign", char_var(m.campaign)},
      {"condition_id", char_var(m.condition_id)},
      {"trial", double_var(m.trial)},
      {"rpm", double_var(m.operating_point.rpm)},
      {"rpm_shaft", char_var(m.gears.rpm_shaft)},
      {"load_n_m", double_var(m.operating_point.load_n_m)},
      {"pinion_teeth", double_var(m.gears.pinion_teeth)},
      {"gear_teeth", double_var(m.gears.gear_teeth)},
      {"damper_kind", char_var(m.damper.kind)},
      {"frames_lost", double_var(static_cast<double>(rec.frames_lost()))},
      {"source", char_var(m.source)},
      {"sidecar_json_utf8", bytes_var(json)},
  };
  std::vector<const char*> field_names;
  for (const auto& f : fields) field_names.push_back(f.first);
  field_names.push_back(nullptr);
  const std::size_t dims[2] = {1, 1};
  matvar_t* st = Mat_VarCreateStruct2("damprig", 2, dims, field_names.data());
  if (st == nullptr) {
    for (const auto& f : fields) Mat_VarFree(f.second);
    throw IoError(fmt::format("{}: cannot build the damprig struct{}", where, matio_cause()));
  }
  for (const auto& f : fields) Mat_VarSetStructFieldByName(st, f.first, 0, f.second);
  write(st, "the damprig struct");
  h5::QuietErrors quiet;
  if (Mat_Close(mat.release()) != 0) {
    throw IoError(fmt::format("{}: cannot close{}", where, matio_cause()));
  }
}

}  // namespace damprig::acquisition::formats
