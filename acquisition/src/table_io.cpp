#include "damprig/acquisition/table_io.hpp"

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "h5_support.hpp"

namespace damprig::acquisition {

using h5::Hid;

void write_tables_h5(const std::filesystem::path& path, const std::vector<DataTable>& tables) {
  const std::string where = path.string();
  const auto tmp = path.parent_path() / fmt::format(".{}.partial", path.filename().string());
  h5::QuietErrors quiet;
  try {
    Hid file(h5::check(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), where,
                       "cannot create the export file"));
    Hid lcpl(H5Pcreate(H5P_LINK_CREATE));
    H5Pset_create_intermediate_group(lcpl.get(), 1);
    for (const auto& t : tables) {
      const std::size_t cols = t.data.size();
      const std::size_t rows = cols ? t.data.front().size() : 0;
      std::vector<double> flat(rows * cols);
      for (std::size_t c = 0; c < cols; ++c)
        for (std::size_t r = 0; r < rows && r < t.data[c].size(); ++r)
          flat[r * cols + c] = t.data[c][r];
      const hsize_t dims[2] = {rows, cols};
      Hid space(H5Screate_simple(2, dims, nullptr));
      const std::string name = t.group + "/" + t.name;
      Hid d(h5::check(H5Dcreate2(file.get(), name.c_str(), H5T_IEEE_F64LE, space.get(), lcpl.get(),
                                 H5P_DEFAULT, H5P_DEFAULT),
                      where, fmt::format("cannot create {}", name)));
      if (!flat.empty()) {
        h5::check(H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, flat.data()),
                  where, fmt::format("cannot write {}", name));
      }
      h5::write_strings(d.get(), "columns", t.columns, where);
      h5::write_strings(d.get(), "units", t.units, where);
      h5::write_string(d.get(), "description", t.description, where);
      for (const auto& [k, v] : t.numbers) h5::write_f64(d.get(), k.c_str(), v, where);
      for (const auto& [k, v] : t.texts) h5::write_string(d.get(), k.c_str(), v, where);
    }
  } catch (...) {
    std::error_code rm;
    std::filesystem::remove(tmp, rm);
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw IoError(fmt::format("{}: cannot rename into place", where));
  }
}

}  // namespace damprig::acquisition
