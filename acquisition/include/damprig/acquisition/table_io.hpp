#pragma once
// Tables of spectra (DataTable) written as one HDF5 file a lab opens in h5py, MATLAB or HDFView:
// /<group>/<name> is a float64 dataset (rows x columns) with attributes `columns` and `units`
// (one string per column) and `description`. The file is written to a temporary name and
// renamed into place, so a failed export leaves nothing half-written.
#include <filesystem>
#include <vector>

#include "damprig/common/data_table.hpp"

namespace damprig::acquisition {

/// Throws IoError naming the file and the cause (HDF5's own error stack is not printed).
void write_tables_h5(const std::filesystem::path& path, const std::vector<DataTable>& tables);

}  // namespace damprig::acquisition
