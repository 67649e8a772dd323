#include "io/checkpoint.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "core/error.hpp"
#include "io/files.hpp"

namespace caldera::io {
namespace {

constexpr const char* kOrder = "order";

std::string join_lines(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t k = 0; k < names.size(); ++k) s += (k > 0 ? "\n" : "") + names[k];
  return s;
}

/// The per-particle double arrays plus each state variable as a column of its own.
void write_particles(hid_t file, const sph::Particles& p, const std::string& path) {
  const Handle g = create_group(file, "particles", path);
  p.for_each_array([&](const char* name, const std::vector<double>& a) { write_array(g.get(), name, a, "", path); });
  write_array(g.get(), "body", p.body, "", path);
  write_array(g.get(), "id", p.id, "", path);
  const Handle s = create_group(g.get(), "state", path);
  for (std::size_t k = 0; k < p.n_state; ++k) {
    std::vector<double> column(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) column[i] = p.state[i * p.n_state + k];
    write_array(s.get(), p.state_names[k], column, k < p.state_units.size() ? p.state_units[k] : "", path);
  }
  write_attribute(s.get(), kOrder, join_lines(p.state_names), path);
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> out;
  std::string line;
  for (char c : text) {
    if (c == '\n') {
      out.push_back(line);
      line.clear();
    } else {
      line += c;
    }
  }
  if (!line.empty()) out.push_back(line);
  return out;
}

std::string units_of(hid_t parent, const std::string& name, const std::string& path) {
  const Handle set(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!set.valid() || H5Aexists(set.get(), "units") <= 0) return "";
  return read_string_attribute(set.get(), "units", path);
}

void read_particles(hid_t file, sph::Particles& p, std::int64_t n_soil, const std::string& path) {
  const Handle g = open_group(file, "particles", path);
  p.for_each_array([&](const char* name, std::vector<double>& a) { a = read_doubles(g.get(), name, path); });
  p.body = read_uint8s(g.get(), "body", path);
  p.id = read_uint32s(g.get(), "id", path);
  p.n_soil = static_cast<std::size_t>(n_soil);
  const std::size_t n = p.x.size();
  bool consistent = p.body.size() == n && p.id.size() == n && p.n_soil <= n;
  p.for_each_array([&](const char*, std::vector<double>& a) { consistent = consistent && a.size() == n; });
  if (!consistent) throw RunError(path + ": checkpoint: particle arrays of unequal length");
  const Handle s = open_group(g.get(), "state", path);
  std::vector<std::string> names = split_lines(read_string_attribute(s.get(), kOrder, path));
  std::vector<std::string> units;
  for (const std::string& name : names) units.push_back(units_of(s.get(), name, path));
  p.set_state_variables(names, units);
  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::vector<double> column = read_doubles(s.get(), names[k], path);
    if (column.size() != n) throw RunError(path + ": checkpoint: state '" + names[k] + "' has the wrong length");
    for (std::size_t i = 0; i < n; ++i) p.state[i * p.n_state + k] = column[i];
  }
}

void write_named(hid_t parent, const std::string& group, const std::vector<NamedValue>& values,
                 const std::string& path) {
  const Handle g = create_group(parent, group, path);
  std::vector<std::string> names;
  for (const NamedValue& v : values) {
    write_array(g.get(), v.name, std::vector<double>{v.value}, v.unit, path);
    names.push_back(v.name);
  }
  write_attribute(g.get(), kOrder, join_lines(names), path);
}

std::vector<NamedValue> read_named(hid_t parent, const std::string& group, const std::string& path) {
  const Handle g = open_group(parent, group, path);
  std::vector<NamedValue> out;
  for (const std::string& name : split_lines(read_string_attribute(g.get(), kOrder, path))) {
    const std::vector<double> v = read_doubles(g.get(), name, path);
    if (v.size() != 1) throw RunError(path + ": checkpoint: '" + group + "/" + name + "' is not one value");
    out.push_back({name, v[0], units_of(g.get(), name, path)});
  }
  return out;
}

}  // namespace

std::string checksum_name(const std::string& path) { return path + ".sha256"; }

std::string write_checkpoint(const std::string& path, const Checkpoint& c) {
  quiet_hdf5_errors();
  // Built in memory, written by write_bytes_durably: a full disk fails there, with its reason.
  std::vector<std::uint8_t> image;
  {
    {
      const Handle f = create_memory_file(path);
      const hid_t root = f.get();
      write_attribute(root, "format", std::string("caldera-checkpoint"), path);
      write_attribute(root, "format_version", c.format_version, path);
      write_attribute(root, "code_version", c.code_version, path);
      write_attribute(root, "git_commit", c.git_commit, path);
      write_attribute(root, "run_id", c.run_id, path);
      write_attribute(root, "stage_index", c.stage_index, path);
      write_attribute(root, "stage", c.stage, path);
      write_attribute(root, "step", c.step, path);
      write_attribute(root, "time", c.time, path);
      write_attribute(root, "damping", c.damping, path);
      write_attribute(root, "wall_seconds", c.wall_seconds, path);
      write_attribute(root, "snapshots", c.snapshots, path);
      write_attribute(root, "n_soil", static_cast<std::int64_t>(c.particles.n_soil), path);
      write_particles(root, c.particles, path);
      {
        const Handle b = create_group(root, "bodies", path);
        std::vector<double> vx, vy, fx, fy;
        std::vector<std::string> names;
        for (const BodyState& s : c.bodies) {
          vx.push_back(s.vx);
          vy.push_back(s.vy);
          fx.push_back(s.fx);
          fy.push_back(s.fy);
          names.push_back(s.name);
        }
        write_array(b.get(), "vx", vx, "m/s", path);
        write_array(b.get(), "vy", vy, "m/s", path);
        write_array(b.get(), "fx", fx, "N/m", path);
        write_array(b.get(), "fy", fy, "N/m", path);
        write_attribute(b.get(), "names", join_lines(names), path);
      }
      {
        const Handle g = create_group(root, "neighbours", path);
        write_attribute(g.get(), "built", std::int64_t{c.neighbours_built}, path);
        write_attribute(g.get(), "last_sort", c.last_sort, path);
        write_attribute(g.get(), "builds", c.list_builds, path);
        write_array(g.get(), "ref_x", c.ref_x, "m", path);
        write_array(g.get(), "ref_y", c.ref_y, "m", path);
      }
      write_named(root, "progress", c.progress, path);
      write_named(root, "metrics", c.metrics, path);
      {
        const Handle s = create_group(root, "series", path);
        std::vector<std::string> names;
        for (const Column& col : c.series) {
          write_array(s.get(), col.name, col.values, col.unit, path);
          names.push_back(col.name);
        }
        write_attribute(s.get(), kOrder, join_lines(names), path);
      }
      image = file_image(root, path);
    }
  }
  // The sidecar goes first: a checkpoint file that exists always has its digest beside it (a
  // kill between the two leaves a sidecar without a checkpoint, which nothing reads).
  const std::string digest = bytes_sha256(image.data(), image.size());
  write_file_durably(checksum_name(path), digest + "\n");
  write_bytes_durably(path, image.data(), image.size());
  return digest;
}

std::string checkpoint_damage(const std::string& path) {
  // No sidecar means the checkpoint was never completed (it goes first), and an empty one cannot
  // come from a kill (it is committed whole): both are damage. A sidecar that is there but cannot
  // be read is neither, and says nothing of the checkpoint: an error, which stops the resume.
  const std::string sidecar = checksum_name(path);
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(sidecar, ec);
  if (!std::filesystem::exists(st)) {
    if (ec && ec != std::errc::no_such_file_or_directory)
      throw RunError(sidecar + ": cannot look for the checkpoint's checksum sidecar: " + ec.message());
    return path + ": checkpoint has no checksum sidecar (it was never completed)";
  }
  if (!std::filesystem::is_regular_file(st))
    throw RunError(sidecar + ": the checkpoint's checksum sidecar is not a file");
  std::string expected;
  {
    std::ifstream in(sidecar);
    if (!in)
      throw RunError(sidecar + ": cannot open the checkpoint's checksum sidecar: " + std::strerror(errno));
    if (!(in >> expected)) {
      // A read that failed is an error (the checkpoint may be good); only one that found
      // nothing is a sidecar never written.
      if (in.bad())
        throw RunError(sidecar + ": cannot read the checkpoint's checksum sidecar: " + std::strerror(errno));
      return path + ": checkpoint's checksum sidecar is empty";
    }
  }
  if (file_sha256(path) != expected)
    return path + ": checkpoint is damaged: its SHA-256 does not match " + checksum_name(path);
  return "";
}

Checkpoint read_checkpoint(const std::string& path) {
  quiet_hdf5_errors();
  if (const std::string damage = checkpoint_damage(path); !damage.empty()) throw RunError(damage);
  Checkpoint c;
  const Handle f = open_file_read(path);
  const hid_t root = f.get();
  if (read_string_attribute(root, "format", path) != "caldera-checkpoint")
    throw RunError(path + ": not a caldera checkpoint");
  c.format_version = read_int64_attribute(root, "format_version", path);
  c.code_version = read_string_attribute(root, "code_version", path);
  c.git_commit = read_string_attribute(root, "git_commit", path);
  c.run_id = read_string_attribute(root, "run_id", path);
  if (c.format_version != kCheckpointFormatVersion) return c;  // the caller refuses it by version
  c.stage_index = read_int64_attribute(root, "stage_index", path);
  c.stage = read_string_attribute(root, "stage", path);
  c.step = read_int64_attribute(root, "step", path);
  c.time = read_double_attribute(root, "time", path);
  c.damping = read_double_attribute(root, "damping", path);
  c.wall_seconds = read_double_attribute(root, "wall_seconds", path);
  c.snapshots = read_int64_attribute(root, "snapshots", path);
  read_particles(root, c.particles, read_int64_attribute(root, "n_soil", path), path);
  {
    const Handle b = open_group(root, "bodies", path);
    const std::vector<double> vx = read_doubles(b.get(), "vx", path), vy = read_doubles(b.get(), "vy", path);
    const std::vector<double> fx = read_doubles(b.get(), "fx", path), fy = read_doubles(b.get(), "fy", path);
    const std::vector<std::string> names = split_lines(read_string_attribute(b.get(), "names", path));
    if (vx.size() != names.size() || vy.size() != names.size() || fx.size() != names.size() ||
        fy.size() != names.size())
      throw RunError(path + ": checkpoint: body arrays of unequal length");
    for (std::size_t k = 0; k < names.size(); ++k) c.bodies.push_back({names[k], vx[k], vy[k], fx[k], fy[k]});
  }
  {
    const Handle g = open_group(root, "neighbours", path);
    c.neighbours_built = read_int64_attribute(g.get(), "built", path) != 0;
    c.last_sort = read_int64_attribute(g.get(), "last_sort", path);
    c.list_builds = read_int64_attribute(g.get(), "builds", path);
    c.ref_x = read_doubles(g.get(), "ref_x", path);
    c.ref_y = read_doubles(g.get(), "ref_y", path);
  }
  c.progress = read_named(root, "progress", path);
  c.metrics = read_named(root, "metrics", path);
  {
    const Handle s = open_group(root, "series", path);
    for (const std::string& name : split_lines(read_string_attribute(s.get(), kOrder, path))) {
      c.series.push_back({name, units_of(s.get(), name, path), read_doubles(s.get(), name, path)});
    }
  }
  return c;
}

}  // namespace caldera::io
