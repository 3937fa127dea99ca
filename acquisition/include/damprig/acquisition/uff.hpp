#pragma once
// Universal File Format (UFF, also .unv) dataset 58, "Function at Nodal DOF": the record in
// which LMS/Siemens Test.Lab, m+p, Bruel & Kjaer and most modal software exchange time
// histories, spectra and FRFs. A file is a sequence of datasets, each opened and closed by a
// line holding -1 in columns 1-6; the line after the opening one gives the dataset number.
// Dataset 58 holds 11 header records and the values (record 12), ASCII in the Fortran formats
// of the SDRC description, or binary (58b, the UC-SDRL extension adopted by SDRC) with the
// same 11 ASCII records followed by raw IEEE 754 values. docs/file-format.md "UFF dataset 58"
// says what damprig reads.
#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "damprig/common/recording.hpp"

namespace damprig::acquisition {

/// Records 8-11: what one axis of a function holds.
struct UffAxis {
  /// Specific data type: 0 unknown, 1 general, 8 displacement, 11 velocity, 12 acceleration,
  /// 13 excitation force, 17 time, 18 frequency, ... (SDRC table).
  int data_type = 0;
  int length_exponent = 0;       ///< units exponents, meaningful for data type 1 (general)
  int force_exponent = 0;
  int temperature_exponent = 0;
  std::string label;             ///< axis label as written ("NONE" if unused), trailing blanks cut
  std::string unit;              ///< axis units label as written ("NONE" if unused)
};

/// One dataset 58 / 58b: a function of the abscissa (time, frequency, ...) at one response
/// DOF, for one reference DOF.
struct UffFunction {
  std::array<std::string, 5> id;  ///< records 1-5 (ID line 1 describes, ID line 3 dates)
  /// Record 6 field 1: 0 general, 1 time response, 2 auto spectrum, 3 cross spectrum, 4 FRF,
  /// 5 transmissibility, 6 ordinary coherence, 9 PSD, ... up to 27 order function.
  int function_type = 0;
  int function_id = 0;
  int version = 0;
  int load_case = 0;
  std::string response_entity;    ///< record 6 field 5 ("NONE" if unused)
  int response_node = 0;
  /// 0 scalar, 1..3 = +X, +Y, +Z translation, 4..6 = +X, +Y, +Z rotation, negative = minus.
  int response_direction = 0;
  std::string reference_entity;
  int reference_node = 0;
  int reference_direction = 0;   ///< same codes as response_direction
  /// Record 7 field 1: 2 real single, 4 real double, 5 complex single, 6 complex double.
  int ordinate_type = 0;
  std::size_t n_points = 0;       ///< values (even abscissa) or (x, value) pairs (uneven)
  bool even = true;               ///< even abscissa: x_k = abscissa_min + k abscissa_increment
  double abscissa_min = 0.0;      ///< in the abscissa's unit (s, Hz, ...); 0 when uneven
  double abscissa_increment = 0.0;
  /// Significant digits the increment was printed with (6 for the E13.5 of record 7): its
  /// rounding, which bounds how far 1 / increment may lie from the true sample rate.
  int increment_digits = 0;
  double z_value = 0.0;           ///< record 7 field 6 (0 if unused)
  UffAxis abscissa;               ///< record 8
  UffAxis ordinate;               ///< record 9 (the numerator for a ratio such as an FRF)
  UffAxis denominator;            ///< record 10 (data_type 0 if unused)
  UffAxis z_axis;                 ///< record 11
  std::vector<double> x;          ///< uneven abscissa values, n_points; empty when even
  std::vector<double> re;         ///< ordinate (real part), n_points
  std::vector<double> im;         ///< imaginary part, n_points; empty for real ordinates
  bool binary = false;            ///< read from a 58b dataset
  std::size_t line = 0;           ///< line of the dataset's opening -1 in the file, from 1

  bool is_complex() const noexcept { return ordinate_type == 5 || ordinate_type == 6; }
};

/// Channel name of a DOF: node and direction, e.g. "n1_+x", "n12_-z", "n3_+rx" (rotation),
/// "n4" (scalar).
std::string uff_dof_name(int node, int direction);

/// Name of a record 6 function type, e.g. "FRF" (4), "coherence" (6), "unknown" outside 0..27.
const char* uff_function_name(int function_type);

/// True for what uff_recording takes as a time history: function type 1 (time response), or
/// type 0 (general) with an abscissa in seconds (data type 17 or units label s).
bool uff_is_time_history(const UffFunction& function);

/// A units label of records 8-11 as damprig spells it, by the rule uff_recording applies to
/// record 9: the spellings of m/s^2 (m/s2, m/s**2, m/sec^2, ...) give "m/s^2", g gives "g",
/// N and newton give "N", an empty or NONE label gives "", any other label comes back
/// without its blanks. The units exponents of records 8-11 are not used.
std::string uff_unit(std::string_view label);

/// Parses every dataset of a UFF file held in `bytes`; datasets other than 58 and 58b (151
/// header, 164 units, 2411 nodes, ...) are skipped. Each value's count is checked against the
/// bytes left before anything is allocated. Throws DataError naming `where` and the line: a
/// dataset not opened or not closed by -1, a record that is not numeric where it must be, an
/// ordinate type other than 2/4/5/6, fewer or more values than record 7 announces, a 58b
/// header whose byte count does not fit the file, or a 58b in a floating-point format other
/// than IEEE 754.
std::vector<UffFunction> parse_uff(std::string_view bytes, const std::string& where);

/// Reads the file and parses it with parse_uff. Throws IoError if it cannot be read.
std::vector<UffFunction> read_uff_functions(const std::filesystem::path& path);

/// The time histories among `functions` as one recording (what read_recording returns for a
/// .uff/.unv file; docs/file-format.md "UFF dataset 58"): every function of type 1 (time
/// response), or of type 0 with an abscissa in seconds, becomes a channel named by its
/// response DOF (uff_dof_name), in the file's order. A record in a negative direction is
/// negated so that its channel points along +axis. Throws DataError naming `where`: no time
/// history (with the advice to read FRFs with `damprig frf`), records that differ in length or
/// increment, a complex or unevenly sampled time record.
Recording uff_recording(const std::vector<UffFunction>& functions, const std::string& where);

}  // namespace damprig::acquisition
