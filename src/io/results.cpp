#include "io/results.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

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

}  // namespace

ResultsWriter::ResultsWriter(const std::string& directory, const std::string& study,
                             const std::vector<std::pair<std::string, ParamValue>>& parameters,
                             const std::vector<std::string>& kinds) {
  for (std::size_t k = 0; k < kinds.size(); ++k) {
    kinds_ += (k > 0 ? "; " : "") + std::to_string(k) + " " + kinds[k];
  }
  quiet_hdf5_errors();
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) throw RunError(directory + ": cannot create the results directory: " + ec.message());
  path_ = (std::filesystem::path(directory) / "results.h5").string();
  xdmf_ = (std::filesystem::path(directory) / "results.xdmf").string();
  file_ = create_file(path_);
  write_attribute(file_.get(), "format", std::string("caldera-results"), path_);
  write_attribute(file_.get(), "format_version", kFormatVersion, path_);
  write_attribute(file_.get(), "code_version", std::string(CALDERA_VERSION), path_);
  write_attribute(file_.get(), "study", study, path_);
  write_attribute(file_.get(), "status", std::string("running"), path_);
  write_attribute(file_.get(), "kinds", kinds_, path_);
  const Handle prm = create_group(file_.get(), "parameters", path_);
  for (const auto& [key, value] : parameters) write_parameter(prm.get(), key, value, path_);
  create_group(file_.get(), "snapshots", path_);
  H5Fflush(file_.get(), H5F_SCOPE_GLOBAL);
  std::filesystem::remove(xdmf_, ec);  // a sidecar of an earlier run would point at nothing
}

void ResultsWriter::write_snapshot(const SnapshotHeader& header, const sph::Particles& p,
                                   const std::vector<double>& shear_strain, const std::vector<double>& spin) {
  char name[16];
  std::snprintf(name, sizeof name, "%04d", header.index);
  const std::string group_path = std::string("snapshots/") + name;
  const Handle g = create_group(file_.get(), group_path, path_);
  write_attribute(g.get(), "delta", header.delta, path_);
  write_attribute(g.get(), "time", header.time, path_);
  write_attribute(g.get(), "step", static_cast<std::int64_t>(header.step), path_);
  write_attribute(g.get(), "fy", header.fy, path_);
  for (const NamedValue& a : header.attributes) write_attribute(g.get(), a.name, a.value, path_);

  Written w{group_path, header.delta, p.size(), {}};
  const auto real = [&](const std::string& field, const std::vector<double>& values,
                        const std::string& units) {
    write_array(g.get(), field, values, units, path_);
    w.fields.emplace_back(field, "NumberType=\"Float\" Precision=\"8\"");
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
  for (std::size_t k = 0; k < p.n_state; ++k) {
    std::vector<double> column(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) column[i] = p.state[i * p.n_state + k];
    real(p.state_names[k], column, k < p.state_units.size() ? p.state_units[k] : "");
  }
  write_array(g.get(), "kind", p.body, "", path_);
  {
    const Handle kind(H5Dopen2(g.get(), "kind", H5P_DEFAULT), H5Dclose);
    write_attribute(kind.get(), "meaning", kinds_, path_);
  }
  w.fields.emplace_back("kind", "NumberType=\"UChar\" Precision=\"1\"");
  write_array(g.get(), "id", p.id, "", path_);
  w.fields.emplace_back("id", "NumberType=\"UInt\" Precision=\"4\"");
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) throw RunError(path_ + ": HDF5: cannot flush the file");
  snapshots_.push_back(std::move(w));
  write_xdmf();
}

void ResultsWriter::write_load_curve(const std::vector<Column>& load_curve) {
  if (has_link(file_.get(), "load_curve")) return;
  const Handle g = create_group(file_.get(), "load_curve", path_);
  for (const Column& c : load_curve) write_array(g.get(), c.name, c.values, c.unit, path_);
}

void ResultsWriter::finish(const std::vector<Column>& load_curve, const std::vector<NamedValue>& metrics) {
  write_load_curve(load_curve);
  const Handle g = create_group(file_.get(), "metrics", path_);
  for (const NamedValue& m : metrics)
    write_array(g.get(), m.name, std::vector<double>{m.value}, m.unit, path_);
  write_attribute(file_.get(), "status", std::string("done"), path_);
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) throw RunError(path_ + ": HDF5: cannot flush the file");
  file_.reset();
}

void ResultsWriter::fail(const std::vector<Column>& load_curve, const std::string& error) {
  write_load_curve(load_curve);
  write_attribute(file_.get(), "status", std::string("failed"), path_);
  write_attribute(file_.get(), "error", error, path_);
  H5Fflush(file_.get(), H5F_SCOPE_GLOBAL);
  file_.reset();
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
  const std::string tmp = xdmf_ + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << x.str();
    if (!out.flush()) throw RunError(tmp + ": cannot write the XDMF sidecar");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, xdmf_, ec);
  if (ec) throw RunError(xdmf_ + ": cannot replace the XDMF sidecar: " + ec.message());
}

}  // namespace caldera::io
