#include "h5_support.hpp"

#include <fmt/format.h>

#include "damprig/common/errors.hpp"

namespace damprig::acquisition::h5 {
namespace {

herr_t collect(unsigned /*n*/, const H5E_error2_t* e, void* data) {
  auto* out = static_cast<std::vector<std::string>*>(data);
  if (e->desc && *e->desc) out->emplace_back(e->desc);
  return 0;
}

// Readers and writers return on a missing name: an attribute that cannot be found is
// a property of the file, not a programmer error.
hid_t open_attr(hid_t loc, const char* name, const std::string& where) {
  if (H5Aexists(loc, name) <= 0) {
    throw IoError(fmt::format("{}: attribute '{}' is missing", where, name));
  }
  return check(H5Aopen(loc, name, H5P_DEFAULT), where, fmt::format("cannot open '{}'", name));
}

Hid create_attr(hid_t loc, const char* name, hid_t type, hid_t space, const std::string& file) {
  if (H5Aexists(loc, name) > 0) check(H5Adelete(loc, name), file, "cannot replace attribute");
  return Hid(check(H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT), file,
                   fmt::format("cannot create attribute '{}'", name)));
}

Hid vlen_string_type() {
  Hid t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

template <typename T>
void write_scalar(hid_t loc, const char* name, hid_t file_type, hid_t mem_type, const T& v,
                  const std::string& file) {
  Hid space(H5Screate(H5S_SCALAR));
  Hid a = create_attr(loc, name, file_type, space.get(), file);
  check(H5Awrite(a.get(), mem_type, &v), file, fmt::format("cannot write attribute '{}'", name));
}

template <typename T>
void write_vector(hid_t loc, const char* name, hid_t file_type, hid_t mem_type,
                  const std::vector<T>& v, const std::string& file) {
  const hsize_t n = v.size();
  Hid space(H5Screate_simple(1, &n, nullptr));
  Hid a = create_attr(loc, name, file_type, space.get(), file);
  if (n > 0) {
    check(H5Awrite(a.get(), mem_type, v.data()), file,
          fmt::format("cannot write attribute '{}'", name));
  }
}

template <typename T>
std::vector<T> read_vector(hid_t loc, const char* name, hid_t mem_type, const std::string& where) {
  Hid a(open_attr(loc, name, where));
  Hid space(H5Aget_space(a.get()));
  const auto n = H5Sget_simple_extent_npoints(space.get());
  std::vector<T> v(static_cast<std::size_t>(n < 0 ? 0 : n));
  if (!v.empty()) {
    check(H5Aread(a.get(), mem_type, v.data()), where,
          fmt::format("cannot read attribute '{}'", name));
  }
  return v;
}

}  // namespace

herr_t Hid::reset() noexcept {
  herr_t status = 0;
  if (id_ >= 0) {
    switch (H5Iget_type(id_)) {
      case H5I_FILE:
        status = H5Fclose(id_);
        break;
      case H5I_GROUP:
        status = H5Gclose(id_);
        break;
      case H5I_DATASET:
        status = H5Dclose(id_);
        break;
      case H5I_ATTR:
        status = H5Aclose(id_);
        break;
      case H5I_DATASPACE:
        status = H5Sclose(id_);
        break;
      case H5I_DATATYPE:
        status = H5Tclose(id_);
        break;
      case H5I_GENPROP_LST:
        status = H5Pclose(id_);
        break;
      default:
        status = H5Idec_ref(id_);
        break;
    }
  }
  id_ = H5I_INVALID_HID;
  return status;
}

QuietErrors::QuietErrors() {
  H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}
QuietErrors::~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

std::string error_stack() {
  std::vector<std::string> msgs;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect, &msgs);
  // Upward walk starts at the deepest frame, which says what is actually wrong.
  std::string out;
  for (std::size_t i = 0; i < msgs.size() && i < 3; ++i) {
    if (out.find(msgs[i]) != std::string::npos) continue;
    if (!out.empty()) out += "; ";
    out += msgs[i];
  }
  H5Eclear2(H5E_DEFAULT);
  return out;
}

void fail(const std::string& file, const std::string& what) {
  const std::string stack = error_stack();
  throw IoError(stack.empty() ? fmt::format("{}: {}", file, what)
                              : fmt::format("{}: {} ({})", file, what, stack));
}

hid_t check(hid_t id, const std::string& file, const std::string& what) {
  if (id < 0) fail(file, what);
  return id;
}

void check(herr_t status, const std::string& file, const std::string& what) {
  if (status < 0) fail(file, what);
}

void write_string(hid_t loc, const char* name, const std::string& value, const std::string& file) {
  Hid t = vlen_string_type();
  const char* p = value.c_str();
  write_scalar(loc, name, t.get(), t.get(), p, file);
}

void write_f64(hid_t loc, const char* name, double value, const std::string& file) {
  write_scalar(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, value, file);
}

void write_i64(hid_t loc, const char* name, std::int64_t value, const std::string& file) {
  write_scalar(loc, name, H5T_STD_I64LE, H5T_NATIVE_INT64, value, file);
}

void write_f64s(hid_t loc, const char* name, const std::vector<double>& v,
                const std::string& file) {
  write_vector(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v, file);
}

void write_i64s(hid_t loc, const char* name, const std::vector<std::int64_t>& v,
                const std::string& file) {
  write_vector(loc, name, H5T_STD_I64LE, H5T_NATIVE_INT64, v, file);
}

void write_strings(hid_t loc, const char* name, const std::vector<std::string>& v,
                   const std::string& file) {
  std::vector<const char*> ptrs;
  ptrs.reserve(v.size());
  for (const auto& s : v) ptrs.push_back(s.c_str());
  Hid t = vlen_string_type();
  write_vector(loc, name, t.get(), t.get(), ptrs, file);
}

bool has_attr(hid_t loc, const char* name) { return H5Aexists(loc, name) > 0; }

std::string read_string(hid_t loc, const char* name, const std::string& where) {
  auto v = read_strings(loc, name, where);
  if (v.size() != 1) {
    throw IoError(fmt::format("{}: attribute '{}' must be one string", where, name));
  }
  return v[0];
}

double read_f64(hid_t loc, const char* name, const std::string& where) {
  auto v = read_vector<double>(loc, name, H5T_NATIVE_DOUBLE, where);
  if (v.size() != 1) {
    throw IoError(fmt::format("{}: attribute '{}' must be a scalar", where, name));
  }
  return v[0];
}

std::int64_t read_i64(hid_t loc, const char* name, const std::string& where) {
  auto v = read_vector<std::int64_t>(loc, name, H5T_NATIVE_INT64, where);
  if (v.size() != 1) {
    throw IoError(fmt::format("{}: attribute '{}' must be a scalar", where, name));
  }
  return v[0];
}

std::vector<double> read_f64s(hid_t loc, const char* name, const std::string& where) {
  return read_vector<double>(loc, name, H5T_NATIVE_DOUBLE, where);
}

std::vector<std::int64_t> read_i64s(hid_t loc, const char* name, const std::string& where) {
  return read_vector<std::int64_t>(loc, name, H5T_NATIVE_INT64, where);
}

std::vector<std::string> read_strings(hid_t loc, const char* name, const std::string& where) {
  Hid a(open_attr(loc, name, where));
  Hid ftype(H5Aget_type(a.get()));
  if (H5Tget_class(ftype.get()) != H5T_STRING) {
    throw IoError(fmt::format("{}: attribute '{}' is not a string", where, name));
  }
  Hid space(H5Aget_space(a.get()));
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get()));
  std::vector<std::string> out;
  out.reserve(n);
  if (H5Tis_variable_str(ftype.get()) > 0) {
    Hid mtype = vlen_string_type();
    // HDF5 converts no string between character sets: read in the file's (h5py writes
    // ASCII for bytes, UTF-8 for str).
    H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get()));
    std::vector<char*> ptrs(n, nullptr);
    if (n > 0) {
      check(H5Aread(a.get(), mtype.get(), ptrs.data()), where,
            fmt::format("cannot read attribute '{}'", name));
    }
    for (auto* p : ptrs) out.emplace_back(p ? p : "");
    if (n > 0) H5Dvlen_reclaim(mtype.get(), space.get(), H5P_DEFAULT, ptrs.data());
  } else {
    // Fixed-length strings, as h5py writes for numpy bytes arrays.
    const std::size_t len = H5Tget_size(ftype.get());
    Hid mtype(H5Tcopy(H5T_C_S1));
    H5Tset_size(mtype.get(), len);
    std::vector<char> buf(n * len);
    if (n > 0) {
      check(H5Aread(a.get(), mtype.get(), buf.data()), where,
            fmt::format("cannot read attribute '{}'", name));
    }
    for (std::size_t i = 0; i < n; ++i) {
      const char* s = buf.data() + i * len;
      std::size_t k = 0;
      while (k < len && s[k] != '\0') ++k;
      out.emplace_back(s, k);
    }
  }
  return out;
}

std::vector<std::string> attr_names(hid_t loc) {
  std::vector<std::string> names;
  H5Aiterate2(
      loc, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
      },
      &names);
  return names;
}

}  // namespace damprig::acquisition::h5
