#pragma once
// A thin RAII layer over the HDF5 C API: files, groups, 1-D datasets (chunked, shuffled and
// deflated, with a Fletcher32 checksum) and scalar attributes. Every failure throws
// RunError naming the file and the object; nothing here knows what a particle is.

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

namespace caldera::io {

/// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept;
  ~Handle() { reset(); }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();

 private:
  hid_t id_ = H5I_INVALID_HID;
  herr_t (*close_)(hid_t) = nullptr;
};

/// Silences HDF5's own error printing for the life of the process (we report errors ourselves).
void quiet_hdf5_errors();

Handle create_file(const std::string& path);  ///< truncates an existing file
/// A new file that lives in memory only (HDF5's core driver, no backing store); `name` labels it
/// in messages. Its bytes come out with file_image, so that a full disk fails our own write,
/// with the system's reason, and never HDF5's.
Handle create_memory_file(const std::string& name);
/// The file at `path` read into memory, writable there; the file on disk is not touched.
Handle open_memory_copy(const std::string& path);
/// The bytes of an open file (after flushing it).
std::vector<std::uint8_t> file_image(hid_t file, const std::string& name);
Handle open_file_read(const std::string& path);
Handle open_file_rw(const std::string& path);
Handle create_group(hid_t parent, const std::string& name, const std::string& file);
Handle open_group(hid_t parent, const std::string& name, const std::string& file);
bool has_link(hid_t parent, const std::string& name);
/// Removes the link `name` (and so the object, once nothing else links to it).
void delete_link(hid_t parent, const std::string& name, const std::string& file);
/// The names of the links in a group, in name order.
std::vector<std::string> link_names(hid_t group, const std::string& file);

/// Writes a compressed 1-D dataset; `units` (may be empty) becomes its "units" attribute.
void write_array(hid_t parent, const std::string& name, const std::vector<double>& values,
                 const std::string& units, const std::string& file);
void write_array(hid_t parent, const std::string& name, const std::vector<std::int64_t>& values,
                 const std::string& units, const std::string& file);
void write_array(hid_t parent, const std::string& name, const std::vector<std::uint32_t>& values,
                 const std::string& units, const std::string& file);
void write_array(hid_t parent, const std::string& name, const std::vector<std::uint8_t>& values,
                 const std::string& units, const std::string& file);

/// Reads a 1-D dataset; HDF5 verifies its Fletcher32 checksum and a damaged chunk throws.
std::vector<double> read_doubles(hid_t parent, const std::string& name, const std::string& file);
std::vector<std::int64_t> read_int64s(hid_t parent, const std::string& name, const std::string& file);
std::vector<std::uint32_t> read_uint32s(hid_t parent, const std::string& name, const std::string& file);
std::vector<std::uint8_t> read_uint8s(hid_t parent, const std::string& name, const std::string& file);

void write_attribute(hid_t obj, const std::string& name, double value, const std::string& file);
void write_attribute(hid_t obj, const std::string& name, std::int64_t value, const std::string& file);
void write_attribute(hid_t obj, const std::string& name, const std::string& value, const std::string& file);

bool has_attribute(hid_t obj, const std::string& name);
double read_double_attribute(hid_t obj, const std::string& name, const std::string& file);
std::int64_t read_int64_attribute(hid_t obj, const std::string& name, const std::string& file);
std::string read_string_attribute(hid_t obj, const std::string& name, const std::string& file);

}  // namespace caldera::io
