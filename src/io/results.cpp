#include "io/results.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "io/files.hpp"

namespace caldera::io {
namespace {

constexpr std::int64_t kFormatVersion = 1;

void write_parameter(hid_t group, const std::string& key, const ParamValue& value, const std::string& file) {
  if (const auto* d = std::get_if<double>(&value)) return write_attribute(group, key, *d, file);
  if (const auto* i = std::get_if<std::int64_t>(&value)) return write_attribute(group, key, *i, file);
  if (const auto* b = std::get_if<bool>(&value)) return write_attribute(group, key, std::int64_t{*b}, file);
  if (const auto* s = std::get_if<std::string>(&value)) return write_attribute(group, key, *s, file);
  write_attribute(group, key, format_value(value), file);  // a list, as TOML
}

constexpr const char* kReal = "NumberType=\"Float\" Precision=\"8\"";

/// The snapshot fields in the order they are written, with their XDMF number types.
std::vector<std::pair<std::string, std::string>> snapshot_fields(const sph::Particles& p) {
  std::vector<std::pair<std::string, std::string>> f;
  for (const char* name : {"x", "y", "z", "vx", "vy", "sxx", "syy", "szz", "sxy", "rho", "exx", "eyy", "exy",
                           "shear_strain", "omega_xy", "viscous_dissipation"})
    f.emplace_back(name, kReal);
  for (const std::string& name : p.state_names) f.emplace_back(name, kReal);
  f.emplace_back("kind", "NumberType=\"UChar\" Precision=\"1\"");
  f.emplace_back("id", "NumberType=\"UInt\" Precision=\"4\"");
  return f;
}

std::string snapshot_group(std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "snapshots/%04zu", index);
  return name;
}

}  // namespace

template <class F>
void ResultsWriter::update(F&& change) {
  std::vector<std::uint8_t> image;
  {
    const Handle file = open_memory_copy(path_);
    change(file.get(), path_);
    image = file_image(file.get(), path_);
  }
  write_bytes_durably(path_, image.data(), image.size());
}

ResultsWriter::ResultsWriter(const std::string& directory, const std::string& study,
                             const std::vector<std::pair<std::string, ParamValue>>& parameters,
                             const std::vector<std::string>& kinds) {
  for (std::size_t k = 0; k < kinds.size(); ++k) {
    kinds_ += (k > 0 ? "; " : "") + std::to_string(k) + " " + kinds[k];
  }
  quiet_hdf5_errors();
  create_directories_durably(directory, "results directory");
  path_ = (std::filesystem::path(directory) / "results.h5").string();
  xdmf_ = (std::filesystem::path(directory) / "results.xdmf").string();
  std::vector<std::uint8_t> image;
  {
    const Handle file = create_memory_file(path_);
    const hid_t f = file.get();
    write_attribute(f, "format", std::string("caldera-results"), path_);
    write_attribute(f, "format_version", kFormatVersion, path_);
    write_attribute(f, "code_version", std::string(CALDERA_VERSION), path_);
    write_attribute(f, "study", study, path_);
    write_attribute(f, "status", std::string("running"), path_);
    write_attribute(f, "kinds", kinds_, path_);
    const Handle prm = create_group(f, "parameters", path_);
    for (const auto& [key, value] : parameters) write_parameter(prm.get(), key, value, path_);
    create_group(f, "snapshots", path_);
    image = file_image(f, path_);
  }
  write_bytes_durably(path_, image.data(), image.size());
  std::error_code ec;
  std::filesystem::remove(xdmf_, ec);  // a sidecar of an earlier run would point at nothing
}

namespace {

/// The file at `path` opened for reading, once it is known to be a caldera results file.
Handle open_results(const std::string& path) {
  quiet_hdf5_errors();
  if (!std::filesystem::is_regular_file(path)) throw InputError(path + ": no such results file");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(path + ": not a caldera results file (not HDF5)");
  Handle file = open_file_read(path);
  if (!has_attribute(file.get(), "format") ||
      read_string_attribute(file.get(), "format", path) != "caldera-results")
    throw InputError(path + ": not a caldera results file (its format attribute is not 'caldera-results')");
  return file;
}

/// The names of an object's attributes, in name order.
std::vector<std::string> attribute_names(hid_t obj, const std::string& file) {
  std::vector<std::string> names;
  const auto collect = [](hid_t, const char* name, const H5A_info_t*, void* out) -> herr_t {
    static_cast<std::vector<std::string>*>(out)->emplace_back(name);
    return 0;
  };
  if (H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect, &names) < 0)
    throw RunError(file + ": cannot list attributes");
  return names;
}

}  // namespace

std::vector<std::pair<std::string, ParamValue>> read_parameters(const std::string& path) {
  const Handle file = open_results(path);
  const Handle g = open_group(file.get(), "parameters", path);
  std::vector<std::pair<std::string, ParamValue>> out;
  for (const std::string& key : attribute_names(g.get(), path)) {
    const ParamSpec* spec = find_parameter(key);
    if (spec == nullptr) continue;
    switch (spec->type) {
      case ParamType::Real:
        out.emplace_back(key, read_double_attribute(g.get(), key, path));
        break;
      case ParamType::Integer:
        out.emplace_back(key, read_int64_attribute(g.get(), key, path));
        break;
      case ParamType::Boolean:
        out.emplace_back(key, read_int64_attribute(g.get(), key, path) != 0);
        break;
      case ParamType::Text:
      case ParamType::Choice:
        out.emplace_back(key, read_string_attribute(g.get(), key, path));
        break;
      case ParamType::RealList:
        break;
    }
  }
  return out;
}

namespace {

/// The header of the snapshot group `g`, the `index`-th of the file.
SnapshotHeader read_header(hid_t g, int index, const std::string& path) {
  SnapshotHeader h;
  h.index = index;
  for (const std::string& a : attribute_names(g, path)) {
    if (a == "step") {
      h.step = static_cast<long>(read_int64_attribute(g, a, path));
      continue;
    }
    const double v = read_double_attribute(g, a, path);
    if (a == "delta") {
      h.delta = v;
    } else if (a == "time") {
      h.time = v;
    } else if (a == "fy") {
      h.fy = v;
    } else {
      h.attributes.push_back({a, v, ""});
    }
  }
  return h;
}

/// The particles of the snapshot group `g`, named `name` in the file.
sph::Particles read_particles(hid_t g, const std::string& name, const std::string& path) {
  sph::Particles p;
  p.body = read_uint8s(g, "kind", path);
  p.id = read_uint32s(g, "id", path);
  const std::size_t n = p.body.size();
  p.for_each_array([&](const char* field, std::vector<double>& values) {
    values = has_link(g, field) ? read_doubles(g, field, path) : std::vector<double>(n, 0.0);
    if (values.size() != n)
      throw RunError(path + ": snapshot " + name + ": " + field + " has the wrong length");
  });
  if (p.id.size() != n) throw RunError(path + ": snapshot " + name + ": id has the wrong length");
  p.n_soil = static_cast<std::size_t>(std::count(p.body.begin(), p.body.end(), sph::kSoil));
  for (std::size_t i = 0; i < p.n_soil; ++i) {
    if (p.body[i] != sph::kSoil)
      throw RunError(path + ": snapshot " + name + ": its soil particles do not come first");
  }
  return p;
}

/// The snapshots whose indices `only` lists, or all of them where it is null, in the order
/// written; `headers_only` leaves their particles unread.
std::vector<SnapshotRead> read_some(const std::string& path, const std::vector<int>* only,
                                    bool headers_only) {
  const Handle file = open_results(path);
  const Handle all = open_group(file.get(), "snapshots", path);
  std::vector<SnapshotRead> out;
  int index = 0;
  for (const std::string& name : link_names(all.get(), path)) {
    const int here = index++;
    if (only && std::find(only->begin(), only->end(), here) == only->end()) continue;
    const Handle g = open_group(all.get(), name, path);
    SnapshotRead r;
    r.header = read_header(g.get(), here, path);
    if (!headers_only) r.particles = read_particles(g.get(), name, path);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace

std::vector<SnapshotHeader> read_snapshot_headers(const std::string& path) {
  std::vector<SnapshotHeader> out;
  for (SnapshotRead& r : read_some(path, nullptr, true)) out.push_back(std::move(r.header));
  return out;
}

std::vector<SnapshotRead> read_snapshots(const std::string& path) { return read_some(path, nullptr, false); }

std::vector<SnapshotRead> read_snapshots(const std::string& path, const std::vector<int>& only) {
  return read_some(path, &only, false);
}

SnapshotFields read_snapshot_fields(const std::string& path, std::size_t index) {
  const Handle file = open_results(path);
  const Handle all = open_group(file.get(), "snapshots", path);
  const std::vector<std::string> names = link_names(all.get(), path);
  if (index >= names.size()) {
    throw RunError(path + ": has " + std::to_string(names.size()) + " snapshots, no snapshot " +
                   std::to_string(index));
  }
  const Handle g = open_group(all.get(), names[index], path);
  SnapshotFields s;
  s.header = read_header(g.get(), static_cast<int>(index), path);
  for (const std::string& field : link_names(g.get(), path))
    s.fields.emplace_back(field, read_doubles(g.get(), field, path));
  return s;
}

std::string recorded_parameter(const std::string& path, const std::string& key) {
  const Handle file = open_results(path);
  const Handle g = open_group(file.get(), "parameters", path);
  if (!has_attribute(g.get(), key)) return "";
  const Handle a(H5Aopen(g.get(), key.c_str(), H5P_DEFAULT), H5Aclose);
  const Handle type(a.valid() ? H5Aget_type(a.get()) : H5I_INVALID_HID, H5Tclose);
  if (!type.valid()) throw RunError(path + ": cannot read parameter '" + key + "'");
  switch (H5Tget_class(type.get())) {
    case H5T_STRING:
      return read_string_attribute(g.get(), key, path);
    case H5T_INTEGER:
      return std::to_string(read_int64_attribute(g.get(), key, path));
    case H5T_FLOAT:
      return format_value(ParamValue{read_double_attribute(g.get(), key, path)});
    default:
      throw RunError(path + ": parameter '" + key + "' is neither text nor a number");
  }
}

ResultsWriter ResultsWriter::reopen(const std::string& directory, std::size_t keep, const sph::Particles& p,
                                    const std::vector<std::pair<std::string, ParamValue>>& parameters) {
  quiet_hdf5_errors();
  ResultsWriter w;
  w.path_ = (std::filesystem::path(directory) / "results.h5").string();
  w.xdmf_ = (std::filesystem::path(directory) / "results.xdmf").string();
  std::vector<std::string> names;
  {
    std::error_code ec;
    if (!std::filesystem::exists(w.path_, ec)) {
      throw RunError(w.path_ +
                     ": missing, though the run has a checkpoint to resume from: the snapshots written "
                     "before it are gone with it; `caldera run --fresh` starts the run over");
    }
    const Handle file = open_file_read(w.path_);
    w.kinds_ = read_string_attribute(file.get(), "kinds", w.path_);
    names = link_names(open_group(file.get(), "snapshots", w.path_).get(), w.path_);
  }
  if (names.size() < keep) {
    throw RunError(w.path_ + ": holds " + std::to_string(names.size()) + " snapshots but the checkpoint had seen " +
                   std::to_string(keep) +
                   ": the results file was replaced or damaged; rerun with --fresh to start the run over");
  }
  // Built anew, not changed in place: HDF5 does not give back the space of what a change
  // deletes (its record of free space ends with each open of the image), so a file edited at
  // every resume grew by the snapshots, load curve and metrics it dropped, each time, without
  // bound under Slurm's requeues. The kept snapshots are copied object by object (H5Ocopy:
  // datasets with their chunks, filters and attributes, bit for bit); the load curve and the
  // metrics, which the run writes at its end, and an earlier attempt's error are left behind.
  std::vector<std::uint8_t> image;
  {
    const Handle old = open_memory_copy(w.path_);
    const Handle fresh = create_memory_file(w.path_);
    const hid_t o = old.get(), f = fresh.get();
    write_attribute(f, "format", read_string_attribute(o, "format", w.path_), w.path_);
    write_attribute(f, "format_version", read_int64_attribute(o, "format_version", w.path_), w.path_);
    write_attribute(f, "code_version", read_string_attribute(o, "code_version", w.path_), w.path_);
    write_attribute(f, "study", read_string_attribute(o, "study", w.path_), w.path_);
    write_attribute(f, "status", std::string("running"), w.path_);
    write_attribute(f, "kinds", w.kinds_, w.path_);
    {
      const Handle prm = create_group(f, "parameters", w.path_);
      for (const auto& [key, value] : parameters) write_parameter(prm.get(), key, value, w.path_);
    }
    create_group(f, "snapshots", w.path_);
    for (std::size_t k = 0; k < keep; ++k) {
      const std::string from = "snapshots/" + names[k];
      if (H5Ocopy(o, from.c_str(), f, snapshot_group(k).c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
        throw RunError(w.path_ + ": HDF5: cannot copy " + from + " into the resumed results file");
    }
    image = file_image(f, w.path_);
  }
  write_bytes_durably(w.path_, image.data(), image.size());
  const Handle file = open_file_read(w.path_);
  for (std::size_t k = 0; k < keep; ++k) {
    const std::string group = snapshot_group(k);
    const Handle g = open_group(file.get(), group, w.path_);
    // A snapshot written by an earlier build may lack a field this one writes: the sidecar names
    // only what each snapshot holds.
    std::vector<std::pair<std::string, std::string>> fields = snapshot_fields(p);
    std::erase_if(fields, [&](const auto& field) { return !has_link(g.get(), field.first); });
    w.snapshots_.push_back(
        {group, read_double_attribute(g.get(), "delta", w.path_), p.size(), std::move(fields)});
  }
  w.write_xdmf();
  return w;
}

void ResultsWriter::write_snapshot(const SnapshotHeader& header, const sph::Particles& p,
                                   const std::vector<double>& shear_strain, const std::vector<double>& spin,
                                   const std::vector<double>& viscous) {
  const std::string group_path = snapshot_group(static_cast<std::size_t>(header.index));
  update([&](hid_t f, const std::string& file) {
    const Handle g = create_group(f, group_path, file);
    write_attribute(g.get(), "delta", header.delta, file);
    write_attribute(g.get(), "time", header.time, file);
    write_attribute(g.get(), "step", static_cast<std::int64_t>(header.step), file);
    write_attribute(g.get(), "fy", header.fy, file);
    for (const NamedValue& a : header.attributes) write_attribute(g.get(), a.name, a.value, file);
    const auto real = [&](const std::string& field, const std::vector<double>& values, const std::string& units) {
      write_array(g.get(), field, values, units, file);
    };
    real("x", p.x, "m");
    real("y", p.y, "m");
    real("z", std::vector<double>(p.size(), 0.0), "m");
    real("vx", p.vx, "m/s");
    real("vy", p.vy, "m/s");
    real("sxx", p.sxx, "Pa");
    real("syy", p.syy, "Pa");
    real("szz", p.szz, "Pa");
    real("sxy", p.sxy, "Pa");
    real("rho", p.rho, "kg/m^3");
    real("exx", p.exx, "");
    real("eyy", p.eyy, "");
    real("exy", p.exy, "");
    std::vector<double> eps(p.size(), 0.0);  // dummy particles carry no strain
    std::copy(shear_strain.begin(), shear_strain.end(), eps.begin());
    real("shear_strain", eps, "");
    real("omega_xy", spin, "1/s");
    real("viscous_dissipation", viscous, "W/m^3");
    for (std::size_t k = 0; k < p.n_state; ++k) {
      std::vector<double> column(p.size());
      for (std::size_t i = 0; i < p.size(); ++i) column[i] = p.state[i * p.n_state + k];
      real(p.state_names[k], column, k < p.state_units.size() ? p.state_units[k] : "");
    }
    write_array(g.get(), "kind", p.body, "", file);
    {
      const Handle kind(H5Dopen2(g.get(), "kind", H5P_DEFAULT), H5Dclose);
      write_attribute(kind.get(), "meaning", kinds_, file);
    }
    write_array(g.get(), "id", p.id, "", file);
  });
  snapshots_.push_back({group_path, header.delta, p.size(), snapshot_fields(p)});
  write_xdmf();
}

namespace {

void write_load_curve(hid_t f, const std::vector<Column>& load_curve, const std::string& file) {
  if (has_link(f, "load_curve")) delete_link(f, "load_curve", file);
  const Handle g = create_group(f, "load_curve", file);
  for (const Column& c : load_curve) write_array(g.get(), c.name, c.values, c.unit, file);
}

}  // namespace

void ResultsWriter::finish(const std::vector<Column>& load_curve, const std::vector<NamedValue>& metrics) {
  update([&](hid_t f, const std::string& file) {
    write_load_curve(f, load_curve, file);
    const Handle g = create_group(f, "metrics", file);
    for (const NamedValue& m : metrics) write_array(g.get(), m.name, std::vector<double>{m.value}, m.unit, file);
    write_attribute(f, "status", std::string("done"), file);
  });
}

void ResultsWriter::stop(const std::vector<Column>& load_curve, const std::string& status, const std::string& why) {
  update([&](hid_t f, const std::string& file) {
    write_load_curve(f, load_curve, file);
    write_attribute(f, "status", status, file);
    write_attribute(f, "error", why, file);
  });
}

void ResultsWriter::fail(const std::vector<Column>& load_curve, const std::string& error) {
  stop(load_curve, "failed", error);
}

void ResultsWriter::interrupt(const std::vector<Column>& load_curve, const std::string& why) {
  stop(load_curve, "interrupted", why);
}

void ResultsWriter::write_xdmf() const {
  const std::string h5 = std::filesystem::path(path_).filename().string();
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
    << "  <Grid Name=\"snapshots\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const Written& w : snapshots_) {
    const auto item = [&](const std::string& field, const std::string& type) {
      std::ostringstream s;
      s << "<DataItem Dimensions=\"" << w.count << "\" " << type << " Format=\"HDF\">" << h5 << ":/"
        << w.group << "/" << field << "</DataItem>";
      return s.str();
    };
    x.precision(17);
    x << "   <Grid Name=\"" << w.group << "\" GridType=\"Uniform\">\n"
      << "    <Time Value=\"" << w.delta << "\"/>\n"
      << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << w.count
      << "\" NodesPerElement=\"1\"/>\n"
      << "    <Geometry GeometryType=\"X_Y_Z\">\n";
    for (const char* c : {"x", "y", "z"})
      x << "     " << item(c, "NumberType=\"Float\" Precision=\"8\"") << "\n";
    x << "    </Geometry>\n";
    for (const auto& [field, type] : w.fields) {
      if (field == "x" || field == "y" || field == "z") continue;
      x << "    <Attribute Name=\"" << field << "\" AttributeType=\"Scalar\" Center=\"Node\">\n     "
        << item(field, type) << "\n    </Attribute>\n";
    }
    x << "   </Grid>\n";
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  write_file_durably(xdmf_, x.str());
}

}  // namespace caldera::io
