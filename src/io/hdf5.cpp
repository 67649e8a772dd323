#include "io/hdf5.hpp"

#include <algorithm>
#include <fstream>
#include <iterator>

#include "core/error.hpp"

namespace caldera::io {

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Handle::reset() {
  if (id_ >= 0 && close_ != nullptr) close_(id_);
  id_ = H5I_INVALID_HID;
}

void quiet_hdf5_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& what) {
  throw RunError(file + ": HDF5: " + what);
}

Handle check(hid_t id, herr_t (*close)(hid_t), const std::string& file, const std::string& what) {
  if (id < 0) fail(file, what);
  return Handle(id, close);
}

void check(herr_t status, const std::string& file, const std::string& what) {
  if (status < 0) fail(file, what);
}

template <class T>
void write_typed(hid_t parent, const std::string& name, const std::vector<T>& values, hid_t mem_type,
                 hid_t file_type, const std::string& units, const std::string& file) {
  const std::string what = "cannot write dataset '" + name + "'";
  const hsize_t n = values.size();
  const Handle space = check(H5Screate_simple(1, &n, nullptr), H5Sclose, file, what);
  const Handle plist = check(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, file, what);
  if (n > 0) {
    const hsize_t chunk = std::min<hsize_t>(n, 1 << 16);
    check(H5Pset_chunk(plist.get(), 1, &chunk), file, what);
    check(H5Pset_fletcher32(plist.get()), file, what);
    check(H5Pset_shuffle(plist.get()), file, what);
    check(H5Pset_deflate(plist.get(), 4), file, what);
  }
  const Handle set =
      check(H5Dcreate2(parent, name.c_str(), file_type, space.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT),
            H5Dclose, file, what);
  if (n > 0) check(H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), file, what);
  if (!units.empty()) write_attribute(set.get(), "units", units, file);
}

// Attributes are rewritten in place (a results file's status changes as the run goes on).
void drop_attribute(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
}

Handle attribute_space(const std::string& file) {
  return check(H5Screate(H5S_SCALAR), H5Sclose, file, "cannot create a dataspace");
}

}  // namespace

Handle create_file(const std::string& path) {
  return check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, path,
               "cannot create the file");
}

namespace {

Handle memory_access(const std::string& name) {
  Handle fapl = check(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, name, "cannot create a file access list");
  check(H5Pset_fapl_core(fapl.get(), 1 << 20, 0), name, "cannot select the in-memory driver");
  return fapl;
}

}  // namespace

Handle create_memory_file(const std::string& name) {
  const Handle fapl = memory_access(name);
  return check(H5Fcreate(name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose, name,
               "cannot create the file in memory");
}

Handle open_memory_copy(const std::string& path) {
  // The bytes are read here and handed to HDF5 as the file's image, so that HDF5 never opens
  // (or locks) the file on disk: a reader holding it open, h5py say, cannot make a run fail.
  std::vector<char> bytes;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, "cannot open the file (missing)");
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad()) fail(path, "cannot read the file");
  }
  const Handle fapl = memory_access(path);
  check(H5Pset_file_image(fapl.get(), bytes.data(), bytes.size()), path, "cannot load the file's image");
  // The core driver refuses an image under the name of a file that exists; any other name will
  // do, nothing is created under it.
  const std::string label = path + "#image";
  return check(H5Fopen(label.c_str(), H5F_ACC_RDWR, fapl.get()), H5Fclose, path,
               "cannot open the file (truncated or not HDF5)");
}

std::vector<std::uint8_t> file_image(hid_t file, const std::string& name) {
  check(H5Fflush(file, H5F_SCOPE_GLOBAL), name, "cannot flush the file");
  const ssize_t size = H5Fget_file_image(file, nullptr, 0);
  if (size < 0) fail(name, "cannot take the file's image");
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  if (H5Fget_file_image(file, bytes.data(), bytes.size()) != size) fail(name, "cannot take the file's image");
  return bytes;
}

Handle open_file_read(const std::string& path) {
  // No lock: files are replaced by rename, never changed in place, so a reader needs none, and
  // it must not stop another process from taking the file's image.
  const Handle fapl = check(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, path, "cannot create a file access list");
  check(H5Pset_file_locking(fapl.get(), false, true), path, "cannot turn file locking off");
  return check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose, path,
               "cannot open the file (missing, truncated or not HDF5)");
}

Handle open_file_rw(const std::string& path) {
  return check(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose, path,
               "cannot open the file for writing (missing, truncated or not HDF5)");
}

Handle create_group(hid_t parent, const std::string& name, const std::string& file) {
  return check(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, file,
               "cannot create group '" + name + "'");
}

Handle open_group(hid_t parent, const std::string& name, const std::string& file) {
  return check(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose, file, "no group '" + name + "'");
}

bool has_link(hid_t parent, const std::string& name) {
  return H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0;
}

void write_array(hid_t parent, const std::string& name, const std::vector<double>& values,
                 const std::string& units, const std::string& file) {
  write_typed(parent, name, values, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, units, file);
}
void write_array(hid_t parent, const std::string& name, const std::vector<std::int64_t>& values,
                 const std::string& units, const std::string& file) {
  write_typed(parent, name, values, H5T_NATIVE_INT64, H5T_STD_I64LE, units, file);
}
void write_array(hid_t parent, const std::string& name, const std::vector<std::uint32_t>& values,
                 const std::string& units, const std::string& file) {
  write_typed(parent, name, values, H5T_NATIVE_UINT32, H5T_STD_U32LE, units, file);
}
void write_array(hid_t parent, const std::string& name, const std::vector<std::uint8_t>& values,
                 const std::string& units, const std::string& file) {
  write_typed(parent, name, values, H5T_NATIVE_UINT8, H5T_STD_U8LE, units, file);
}

void delete_link(hid_t parent, const std::string& name, const std::string& file) {
  check(H5Ldelete(parent, name.c_str(), H5P_DEFAULT), file, "cannot delete '" + name + "'");
}

std::vector<std::string> link_names(hid_t group, const std::string& file) {
  std::vector<std::string> names;
  const auto visit = [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  hsize_t at = 0;
  check(H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &at, visit, &names), file, "cannot list a group");
  return names;
}

namespace {

template <class T>
std::vector<T> read_typed(hid_t parent, const std::string& name, hid_t mem_type, const std::string& file) {
  const std::string what = "cannot read dataset '" + name + "'";
  const Handle set = check(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose, file, what);
  const Handle space = check(H5Dget_space(set.get()), H5Sclose, file, what);
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) fail(file, what);
  std::vector<T> values(static_cast<std::size_t>(n));
  if (n > 0)
    check(H5Dread(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), file,
          what + " (damaged: checksum or format error)");
  return values;
}

}  // namespace

std::vector<double> read_doubles(hid_t parent, const std::string& name, const std::string& file) {
  return read_typed<double>(parent, name, H5T_NATIVE_DOUBLE, file);
}
std::vector<std::int64_t> read_int64s(hid_t parent, const std::string& name, const std::string& file) {
  return read_typed<std::int64_t>(parent, name, H5T_NATIVE_INT64, file);
}
std::vector<std::uint32_t> read_uint32s(hid_t parent, const std::string& name, const std::string& file) {
  return read_typed<std::uint32_t>(parent, name, H5T_NATIVE_UINT32, file);
}
std::vector<std::uint8_t> read_uint8s(hid_t parent, const std::string& name, const std::string& file) {
  return read_typed<std::uint8_t>(parent, name, H5T_NATIVE_UINT8, file);
}

namespace {

/// A scalar attribute of `file_type`, written from a value of `mem_type`, replacing any of that name.
void write_scalar(hid_t obj, const std::string& name, const void* value, hid_t file_type, hid_t mem_type,
                  const std::string& file) {
  const std::string what = "cannot write attribute '" + name + "'";
  drop_attribute(obj, name);
  const Handle space = attribute_space(file);
  const Handle a =
      check(H5Acreate2(obj, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, file, what);
  check(H5Awrite(a.get(), mem_type, value), file, what);
}

}  // namespace

void write_attribute(hid_t obj, const std::string& name, double value, const std::string& file) {
  write_scalar(obj, name, &value, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, file);
}

void write_attribute(hid_t obj, const std::string& name, std::int64_t value, const std::string& file) {
  write_scalar(obj, name, &value, H5T_STD_I64LE, H5T_NATIVE_INT64, file);
}

void write_attribute(hid_t obj, const std::string& name, const std::string& value, const std::string& file) {
  const std::string what = "cannot write attribute '" + name + "'";
  drop_attribute(obj, name);
  // Variable-length UTF-8, which h5py reads back as str.
  const Handle type = check(H5Tcopy(H5T_C_S1), H5Tclose, file, what);
  check(H5Tset_size(type.get(), H5T_VARIABLE), file, what);
  check(H5Tset_cset(type.get(), H5T_CSET_UTF8), file, what);
  const Handle space = attribute_space(file);
  const Handle a = check(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                         H5Aclose, file, what);
  const char* text = value.c_str();
  check(H5Awrite(a.get(), type.get(), &text), file, what);
}

bool has_attribute(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

double read_double_attribute(hid_t obj, const std::string& name, const std::string& file) {
  const std::string what = "cannot read attribute '" + name + "'";
  const Handle a = check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, file, what);
  double v = 0.0;
  check(H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v), file, what);
  return v;
}

std::int64_t read_int64_attribute(hid_t obj, const std::string& name, const std::string& file) {
  const std::string what = "cannot read attribute '" + name + "'";
  const Handle a = check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, file, what);
  std::int64_t v = 0;
  check(H5Aread(a.get(), H5T_NATIVE_INT64, &v), file, what);
  return v;
}

std::string read_string_attribute(hid_t obj, const std::string& name, const std::string& file) {
  const std::string what = "cannot read attribute '" + name + "'";
  const Handle a = check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose, file, what);
  const Handle type = check(H5Aget_type(a.get()), H5Tclose, file, what);
  if (H5Tis_variable_str(type.get()) <= 0) fail(file, what + " (not a variable-length string)");
  char* text = nullptr;
  const Handle mem = check(H5Tcopy(H5T_C_S1), H5Tclose, file, what);
  check(H5Tset_size(mem.get(), H5T_VARIABLE), file, what);
  check(H5Tset_cset(mem.get(), H5T_CSET_UTF8), file, what);
  check(H5Aread(a.get(), mem.get(), &text), file, what);
  std::string s = text != nullptr ? text : "";
  H5free_memory(text);
  return s;
}

}  // namespace caldera::io
