#pragma once
// The results file of one run, `results.h5`, and its XDMF sidecar `results.xdmf`:
//
//   /                 attributes: format = "caldera-results", format_version, code_version,
//                     study, status ("running", "done", "failed" or "interrupted"), error (why
//                     it failed or stopped),
//                     kinds ("0 soil; 1 left wall; ..." : what the kind field's values mean)
//   /parameters       one attribute per resolved parameter (its TOML value)
//   /load_curve/<c>   one dataset per column of the F_y(delta) series, with units
//   /metrics/<name>   one scalar-like dataset (length 1) per metric, with units; written only
//                     when the run is done
//   /snapshots/NNNN   one group per field snapshot: attributes delta, time, step, fy,
//                     door_speed (the trapdoor's, m/s; files older than it lack it) and the
//                     snapshot's theta metrics; datasets x, y, z (zeros, for ParaView), vx, vy,
//                     sxx, syy, szz, sxy, rho, exx, eyy, exy, shear_strain, omega_xy, kind (0 soil,
//                     else the boundary body), id, and every material state variable by name
//
// Every dataset is chunked, shuffled, deflated and Fletcher32-checksummed. Every change is made
// to a copy that is then committed in place of the file (fsync, rename, fsync of the
// directory), so a crash or kill -9 at any moment leaves the file as it was after the last
// completed write, never half-written; a run that fails keeps what it wrote, marked "failed". The XDMF
// sidecar is rewritten (atomically) after each snapshot and lists the snapshots as a temporal
// collection whose "time" is the trapdoor displacement delta in metres.

#include <string>
#include <utility>
#include <vector>

#include "core/params.hpp"
#include "io/hdf5.hpp"
#include "sph/particles.hpp"

namespace caldera::io {

struct NamedValue {
  std::string name;
  double value = 0.0;
  std::string unit;
};

struct Column {
  std::string name;
  std::string unit;
  std::vector<double> values;
};

struct SnapshotHeader {
  int index = 0;
  double delta = 0.0, time = 0.0, fy = 0.0;
  long step = 0;
  std::vector<NamedValue> attributes;  ///< theta metrics and the like
};

/// One snapshot read back from a results file: its header (every attribute but the four named
/// ones lands in `attributes`) and its particles, with every field the snapshot holds (mass,
/// which a snapshot does not keep, is zero; the material's state variables are not read).
struct SnapshotRead {
  SnapshotHeader header;
  sph::Particles particles;
};

/// The parameters a results file records, typed by their declarations; a key no longer
/// declared, and a list (kept as TOML text), are left out. Throws InputError when `path` is
/// not a caldera results file, and RunError when it cannot be read.
std::vector<std::pair<std::string, ParamValue>> read_parameters(const std::string& path);

/// The header of every snapshot of a results file, in the order written, without reading its
/// particles. Throws as read_parameters does.
std::vector<SnapshotHeader> read_snapshot_headers(const std::string& path);

/// Every snapshot of a results file, in the order written. Throws as read_parameters does, and
/// RunError when a snapshot's soil particles do not come first.
std::vector<SnapshotRead> read_snapshots(const std::string& path);

/// The snapshots of a results file whose indices (SnapshotHeader::index) `only` lists, in the
/// order written; the others' particles are not read. An index past the last is ignored.
std::vector<SnapshotRead> read_snapshots(const std::string& path, const std::vector<int>& only);

/// One snapshot's every dataset, as numbers (kind and id converted), by name in name order:
/// the primary fields, the derived ones (shear_strain, omega_xy, ...) and the material's state
/// variables alike.
struct SnapshotFields {
  SnapshotHeader header;
  std::vector<std::pair<std::string, std::vector<double>>> fields;
};

/// The snapshot of a results file at position `index` in the order written (0 the first; see
/// read_snapshot_headers for how many there are), with all its datasets: what `caldera verify`
/// sets beside another file's, one snapshot at a time. Throws as read_parameters does, and
/// RunError when there is no such snapshot.
SnapshotFields read_snapshot_fields(const std::string& path, std::size_t index);

/// The value a results file records for the parameter `key`, as a study file would write it (a
/// list as TOML, a name unquoted); empty when the file does not record it. Throws as
/// read_parameters does.
std::string recorded_parameter(const std::string& path, const std::string& key);

class ResultsWriter {
 public:
  /// Creates (truncating) `directory`/results.h5; creates the directory when missing.
  /// `kinds` names the values of the snapshots' kind field ("soil", "left wall", ...), in order.
  ResultsWriter(const std::string& directory, const std::string& study,
                const std::vector<std::pair<std::string, ParamValue>>& parameters,
                const std::vector<std::string>& kinds = {});

  /// Reopens the results file of a run resumed from a checkpoint that had seen `keep`
  /// snapshots: later snapshots (written after that checkpoint), the load curve, the metrics and
  /// the error go, and the status is "running" again. The parameters are written again from
  /// `parameters`, the resumed attempt's: its thread count may differ from the first attempt's,
  /// and the file then says what the metrics were made with. `p` gives the snapshots' layout.
  /// Throws RunError when the file is missing, damaged or holds fewer snapshots than `keep`.
  static ResultsWriter reopen(const std::string& directory, std::size_t keep, const sph::Particles& p,
                              const std::vector<std::pair<std::string, ParamValue>>& parameters);

  void write_snapshot(const SnapshotHeader& header, const sph::Particles& p,
                      const std::vector<double>& shear_strain, const std::vector<double>& spin,
                      const std::vector<double>& viscous);
  /// Writes the load curve and the metrics, and marks the file done.
  void finish(const std::vector<Column>& load_curve, const std::vector<NamedValue>& metrics);
  /// Writes what is known of the load curve and marks the file failed with `error`.
  void fail(const std::vector<Column>& load_curve, const std::string& error);
  /// Writes what is known of the load curve and marks the file interrupted with `why`.
  void interrupt(const std::vector<Column>& load_curve, const std::string& why);

  std::size_t snapshot_count() const { return snapshots_.size(); }

  const std::string& path() const { return path_; }
  const std::string& xdmf_path() const { return xdmf_; }

 private:
  ResultsWriter() = default;
  /// Applies `change` to a copy of the file and commits the copy in its place.
  template <class F>
  void update(F&& change);
  void stop(const std::vector<Column>& load_curve, const std::string& status, const std::string& why);
  void write_xdmf() const;

  struct Written {
    std::string group;
    double delta;
    std::size_t count;
    std::vector<std::pair<std::string, std::string>> fields;  // name, XDMF number type + precision
  };
  std::string path_, xdmf_, kinds_;
  std::vector<Written> snapshots_;
};

}  // namespace caldera::io
