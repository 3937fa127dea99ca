#pragma once
// Thin RAII and attribute helpers over the HDF5 C API, private to the acquisition library.
// HDF5 reports failures through its error stack; these helpers turn them into IoError with
// the file name and the deepest library message, and keep the stack from printing.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

namespace damprig::acquisition::h5 {

/// Owns one HDF5 identifier and closes it with the matching H5*close.
class Hid {
 public:
  Hid() = default;
  explicit Hid(hid_t id) : id_(id) {}
  ~Hid() { reset(); }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  Hid(Hid&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  hid_t get() const noexcept { return id_; }
  bool valid() const noexcept { return id_ >= 0; }
  /// Closes now; returns the H5*close status (negative on failure).
  herr_t reset() noexcept;

 private:
  hid_t id_ = H5I_INVALID_HID;
};

/// While alive, HDF5 does not print its error stack (errors become IoError messages).
class QuietErrors {
 public:
  QuietErrors();
  ~QuietErrors();
  QuietErrors(const QuietErrors&) = delete;
  QuietErrors& operator=(const QuietErrors&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

/// The messages on the current error stack, deepest last, joined with "; ".
std::string error_stack();
/// Throws IoError "<file>: <what>: <error stack>".
[[noreturn]] void fail(const std::string& file, const std::string& what);
/// `id` if valid, else fail(file, what).
hid_t check(hid_t id, const std::string& file, const std::string& what);
/// Throws via fail() if status < 0.
void check(herr_t status, const std::string& file, const std::string& what);

/// Attribute writers: replace an existing attribute of the same name.
void write_string(hid_t loc, const char* name, const std::string& value, const std::string& file);
void write_f64(hid_t loc, const char* name, double value, const std::string& file);
void write_i64(hid_t loc, const char* name, std::int64_t value, const std::string& file);
void write_f64s(hid_t loc, const char* name, const std::vector<double>& v, const std::string& file);
void write_i64s(hid_t loc, const char* name, const std::vector<std::int64_t>& v,
                const std::string& file);
void write_strings(hid_t loc, const char* name, const std::vector<std::string>& v,
                   const std::string& file);

bool has_attr(hid_t loc, const char* name);
/// Attribute readers; a missing attribute throws IoError naming `where`/`name`.
std::string read_string(hid_t loc, const char* name, const std::string& where);
double read_f64(hid_t loc, const char* name, const std::string& where);
std::int64_t read_i64(hid_t loc, const char* name, const std::string& where);
std::vector<double> read_f64s(hid_t loc, const char* name, const std::string& where);
std::vector<std::int64_t> read_i64s(hid_t loc, const char* name, const std::string& where);
std::vector<std::string> read_strings(hid_t loc, const char* name, const std::string& where);
/// Names of all attributes of `loc`, in creation order.
std::vector<std::string> attr_names(hid_t loc);

}  // namespace damprig::acquisition::h5
