// HDF5 files written by other software (h5py, MATLAB's h5write, DAQ exporters): any 2-D numeric
// dataset, either orientation, its rate from the usual attributes or a time dataset.
#include <algorithm>
#include <cctype>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "damprig/common/errors.hpp"
#include "h5_support.hpp"
#include "hdf5_layout.hpp"

namespace damprig::acquisition::hdf5 {

using h5::Hid;

namespace {

struct Candidate {
  std::string path;  // absolute, e.g. "/accel"
  hsize_t dims[2] = {0, 0};
  int rank = 0;
};

herr_t collect(hid_t loc, const char* name, const H5O_info_t* info, void* data) {
  if (info->type != H5O_TYPE_DATASET || std::string(name) == ".") return 0;
  Hid d(H5Dopen2(loc, name, H5P_DEFAULT));
  if (!d.valid()) return 0;
  Hid t(H5Dget_type(d.get()));
  const H5T_class_t cls = H5Tget_class(t.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) return 0;
  Hid s(H5Dget_space(d.get()));
  Candidate c;
  c.path = std::string("/") + name;
  c.rank = H5Sget_simple_extent_ndims(s.get());
  if (c.rank < 1 || c.rank > 2) return 0;
  H5Sget_simple_extent_dims(s.get(), c.dims, nullptr);
  static_cast<std::vector<Candidate>*>(data)->push_back(c);
  return 0;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return s;
}

std::string leaf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// A numeric scalar attribute by any of the usual names (case-insensitive), as (name, value).
std::vector<std::pair<std::string, double>> rate_attributes(hid_t obj) {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& name : h5::attr_names(obj)) {
    const std::string l = lower(name);
    const bool rate = l == "fs" || l == "sample_rate" || l == "sample_rate_hz" ||
                      l == "sampling_rate" || l == "samplerate" || l == "rate" ||
                      l == "sampling_frequency";
    const bool dt = l == "dt" || l == "sample_interval" || l == "sampling_interval";
    if (!rate && !dt) continue;
    Hid a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
    if (!a.valid()) continue;
    Hid t(H5Aget_type(a.get()));
    const H5T_class_t cls = H5Tget_class(t.get());
    if (cls != H5T_FLOAT && cls != H5T_INTEGER) continue;
    Hid s(H5Aget_space(a.get()));
    if (H5Sget_simple_extent_npoints(s.get()) != 1) continue;
    double v = 0.0;
    if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0) continue;
    if (!(v > 0) || !std::isfinite(v)) continue;
    out.emplace_back(name, dt ? 1.0 / v : v);
  }
  return out;
}

std::vector<double> read_vector(hid_t file, const std::string& path, const std::string& where) {
  Hid d(h5::check(H5Dopen2(file, path.c_str(), H5P_DEFAULT), where, "cannot open " + path));
  Hid s(H5Dget_space(d.get()));
  std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s.get())));
  if (!v.empty()) {
    h5::check(H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), where,
              "cannot read " + path);
  }
  return v;
}

}  // namespace

Recording read_foreign(const std::filesystem::path& path, const ForeignOptions& options) {
  const std::string where = path.string();
  h5::QuietErrors quiet;
  Hid strong(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_fclose_degree(strong.get(), H5F_CLOSE_STRONG);
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, strong.get()));
  if (!file.valid()) {
    throw IoError(fmt::format("{}: not a readable HDF5 file (truncated or corrupt: {})", where,
                              h5::error_stack()));
  }
  std::vector<Candidate> all;
  if (H5Ovisit2(file.get(), H5_INDEX_NAME, H5_ITER_NATIVE, collect, &all, H5O_INFO_BASIC) < 0) {
    h5::fail(where, "cannot list the file's datasets");
  }
  std::vector<Candidate> tables;
  for (const auto& c : all) {
    if (c.rank == 2 && std::min(c.dims[0], c.dims[1]) >= 1) tables.push_back(c);
  }
  const auto describe = [](const std::vector<Candidate>& v) {
    std::vector<std::string> s;
    for (const auto& c : v) s.push_back(fmt::format("{} ({} x {})", c.path, c.dims[0], c.dims[1]));
    return fmt::format("{}", fmt::join(s, ", "));
  };
  Candidate pick;
  if (!options.dataset.empty()) {
    const std::string want = options.dataset.front() == '/' ? options.dataset : "/" + options.dataset;
    const auto it = std::find_if(all.begin(), all.end(), [&](const Candidate& c) {
      return c.path == want;
    });
    if (it == all.end()) {
      throw IoError(fmt::format("{}: --dataset {}: no numeric dataset of that name (the file "
                                "holds: {})",
                                where, options.dataset, describe(all)));
    }
    pick = *it;
  } else if (tables.size() == 1) {
    pick = tables.front();
  } else if (tables.empty()) {
    // One channel stored as a vector: the only 1-D dataset that is not a time axis.
    std::vector<Candidate> vectors;
    for (const auto& c : all) {
      const std::string l = lower(leaf(c.path));
      if (c.rank == 1 && l != "t" && l != "time" && l != "time_s") vectors.push_back(c);
    }
    if (vectors.size() != 1) {
      throw IoError(fmt::format(
          "{}: an HDF5 file but not a damprig recording, and no single samples dataset "
          "(2-D numeric) in it{}; name one with --dataset",
          where, all.empty() ? "" : fmt::format(" (numeric datasets: {})", describe(all))));
    }
    pick = vectors.front();
  } else {
    throw IoError(fmt::format("{}: several 2-D datasets could hold the samples: {}; name one "
                              "with --dataset",
                              where, describe(tables)));
  }

  Hid d(h5::check(H5Dopen2(file.get(), pick.path.c_str(), H5P_DEFAULT), where,
                  "cannot open " + pick.path));
  // Channels are the short dimension (a record has far more samples than channels).
  const bool vector = pick.rank == 1;
  const hsize_t rows = pick.dims[0], cols = vector ? 1 : pick.dims[1];
  const bool channels_in_rows = !vector && rows < cols;
  const std::size_t n = static_cast<std::size_t>(channels_in_rows ? cols : rows);
  const std::size_t nch = static_cast<std::size_t>(channels_in_rows ? rows : cols);
  if (nch > 256) {
    throw IoError(fmt::format("{}: {} is {} x {}: more than 256 channels either way; not a "
                              "recording",
                              where, pick.path, rows, cols));
  }
  {
    // The extent is only what the header claims: a dataset created or resized but never
    // written, or a damaged header (libhdf5 1.10 opens one whose extent exceeds its maximum),
    // would have its values allocated for (std::bad_alloc, or n * nch wrapping around) although
    // the file holds none of them. 1032:1 is deflate's largest ratio. The file's size, not
    // libhdf5's storage size: that walks a chunk index a damaged file can make endless.
    std::error_code ec;
    const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
    Hid t(H5Dget_type(d.get()));
    const double values = static_cast<double>(n) * static_cast<double>(nch);
    const double element = static_cast<double>(std::max<std::size_t>(H5Tget_size(t.get()), 1));
    if (!ec && values * element > 1032.0 * static_cast<double>(file_bytes)) {
      throw IoError(fmt::format("{}: {} is {} x {}, more than the file ({} bytes) can hold: "
                                "its values were never written, or its header is damaged",
                                where, pick.path, rows, cols, file_bytes));
    }
  }

  // The rate: the command line, else the dataset's attributes, the root's, then a time axis.
  double fs = options.sample_rate_hz;
  std::string rate_from = "the command line";
  if (!(fs > 0)) {
    auto found = rate_attributes(d.get());
    std::string on = pick.path;
    if (found.empty()) {
      found = rate_attributes(file.get());
      on = "/";
    }
    std::vector<double> distinct;
    for (const auto& [name, v] : found) {
      if (std::none_of(distinct.begin(), distinct.end(),
                       [&](double x) { return std::fabs(x - v) <= 1e-9 * v; }))
        distinct.push_back(v);
    }
    if (distinct.size() > 1) {
      std::vector<std::string> s;
      for (const auto& [name, v] : found) s.push_back(fmt::format("{} = {:g} Hz", name, v));
      throw IoError(fmt::format("{}: the sample rate is ambiguous: attributes of {} give {}; "
                                "give --rate",
                                where, on, fmt::join(s, ", ")));
    }
    if (!distinct.empty()) {
      fs = distinct.front();
      rate_from = fmt::format("attribute {} of {}", found.front().first, on);
    }
  }
  if (!(fs > 0)) {
    for (const auto& c : all) {
      const std::string l = lower(leaf(c.path));
      if (c.rank != 1 || c.dims[0] != n || (l != "t" && l != "time" && l != "time_s")) continue;
      const auto t = read_vector(file.get(), c.path, where);
      if (t.size() < 2 || !(t.back() > t.front())) continue;
      const double dt = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
      double worst = 0.0;
      for (std::size_t i = 1; i < t.size(); ++i) worst = std::max(worst, std::fabs(t[i] - t[i - 1] - dt));
      if (worst > 1e-3 * dt) {
        throw IoError(fmt::format("{}: time dataset {} is not evenly spaced (a step differs from "
                                  "the mean {:g} s by {:g} s); give --rate",
                                  where, c.path, dt, worst));
      }
      fs = 1.0 / dt;
      rate_from = "time dataset " + c.path;
      break;
    }
  }
  if (!(fs > 0)) {
    throw IoError(fmt::format("{}: {} has no sample rate: no attribute fs, sample_rate, "
                              "sampling_rate, rate or dt on it or the root, and no time dataset "
                              "of {} values; give --rate",
                              where, pick.path, n));
  }

  std::vector<double> flat(n * nch);
  if (!flat.empty()) {
    h5::check(H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, flat.data()),
              where, "cannot read " + pick.path);
  }
  std::vector<ChannelInfo> channels(nch);
  std::vector<std::string> names;
  for (const char* key : {"columns", "channels", "channel_names", "names"}) {
    if (!h5::has_attr(d.get(), key)) continue;
    try {
      names = h5::read_strings(d.get(), key, where);
    } catch (const IoError&) {
      names.clear();
    }
    if (names.size() == nch) break;
    names.clear();
  }
  std::string unit = "m/s^2";
  bool unit_given = false;
  for (const char* key : {"unit", "units"}) {
    if (h5::has_attr(d.get(), key)) {
      try {
        const auto u = h5::read_strings(d.get(), key, where);
        if (!u.empty()) {
          unit = u.front();
          unit_given = true;
        }
      } catch (const IoError&) {
      }
      break;
    }
  }
  static const char kAxes[] = {'x', 'y', 'z'};
  for (std::size_t c = 0; c < nch; ++c) {
    channels[c].name = c < names.size() ? names[c] : fmt::format("{}_{}", leaf(pick.path), c);
    channels[c].axis = nch == 3 ? kAxes[c] : '-';
    channels[c].unit = unit;
  }
  Recording rec;
  {
    // float64 and wide integers keep their precision in a copy; float32 and 16-bit counts fit
    // float32 exactly.
    Hid t(H5Dget_type(d.get()));
    const bool wide = H5Tget_class(t.get()) == H5T_FLOAT ? H5Tget_size(t.get()) > 4
                                                         : H5Tget_size(t.get()) > 2;
    rec.sample_type = wide ? SampleType::kFloat64 : SampleType::kFloat32;
  }
  rec.data = SignalBlock(channels, n, fs);
  for (std::size_t c = 0; c < nch; ++c) {
    auto x = rec.data.channel(c);
    for (std::size_t i = 0; i < n; ++i) x[i] = channels_in_rows ? flat[c * n + i] : flat[i * nch + c];
  }
  rec.meta.source = fmt::format("hdf5:{}", pick.path);
  rec.meta.extra["import.dataset"] = fmt::format("{} ({} x {}, {})", pick.path, rows, cols,
                                                 channels_in_rows ? "channels in rows"
                                                                  : "channels in columns");
  rec.meta.extra["import.sample_rate"] = fmt::format("{:g} Hz from {}", fs, rate_from);
  if (!unit_given) rec.meta.extra["import.unit"] = "m/s^2 assumed (no unit attribute; give --unit)";
  if (nch == 3) rec.meta.extra["import.axes"] = "x, y, z assumed in column order (give --channels)";
  return rec;
}

bool is_damprig_file(const std::filesystem::path& path) {
  h5::QuietErrors quiet;
  if (H5Fis_hdf5(path.c_str()) <= 0) return true;  // let the damprig reader say what is wrong
  // A plain read-only open: a SWMR open retries damaged metadata for a long time, and a file
  // that will not open plainly (damaged, or held by a live writer) is the damprig reader's to
  // judge and report.
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!file.valid()) return true;
  return H5Aexists(file.get(), "format") != 0;
}

}  // namespace damprig::acquisition::hdf5
