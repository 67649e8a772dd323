#pragma once
// Test helper: every dataset of an HDF5 file as raw bytes, keyed by path, so that two results
// files can be compared bit for bit.

#include <hdf5.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace caldera::testing {

inline std::map<std::string, std::vector<std::uint8_t>> h5_datasets(const std::string& path) {
  std::map<std::string, std::vector<std::uint8_t>> out;
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) return out;
  struct Walk {
    std::map<std::string, std::vector<std::uint8_t>>* out;
  } walk{&out};
  const auto visit = [](hid_t root, const char* name, const H5O_info_t* info, void* data) -> herr_t {
    if (info->type != H5O_TYPE_DATASET) return 0;
    const hid_t set = H5Dopen2(root, name, H5P_DEFAULT);
    const hid_t type = H5Dget_type(set);
    const hid_t space = H5Dget_space(set);
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(n) * H5Tget_size(type));
    if (n > 0 && H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()) < 0) bytes = {0xde, 0xad};
    (*static_cast<Walk*>(data)->out)[name] = std::move(bytes);
    H5Sclose(space);
    H5Tclose(type);
    H5Dclose(set);
    return 0;
  };
  H5Ovisit(file, H5_INDEX_NAME, H5_ITER_INC, visit, &walk);
  H5Fclose(file);
  return out;
}

/// Metrics that measure the machine (wall time, checkpoint cost), not the run.
inline bool timing_metric(const std::string& name) {
  return name == "wall_seconds" || name == "ns_per_particle_step" || name.rfind("checkpoint.", 0) == 0;
}

/// The datasets of a results file that must not depend on how the run was interrupted: all but
/// the timing metrics.
inline std::map<std::string, std::vector<std::uint8_t>> h5_results(const std::string& path) {
  std::map<std::string, std::vector<std::uint8_t>> all = h5_datasets(path);
  for (auto it = all.begin(); it != all.end();) {
    const std::string& key = it->first;
    if (key.rfind("metrics/", 0) == 0 && timing_metric(key.substr(8))) {
      it = all.erase(it);
    } else {
      ++it;
    }
  }
  return all;
}

}  // namespace caldera::testing
