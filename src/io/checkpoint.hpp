#pragma once
// Checkpoint files: the complete state a run needs to continue exactly where it stopped.
//
//   /                  attributes: format = "caldera-checkpoint", format_version, code_version,
//                      git_commit, run_id, stage_index, stage, step, time, damping,
//                      wall_seconds, snapshots, n_soil
//   /particles/<name>  every per-particle array (x, y, vx, ..., body, id) and every material
//                      state variable by name, soil and dummy particles alike
//   /bodies/<name>     vx, vy, fx, fy of each rigid body, in body order; attribute names
//   /neighbours/       ref_x, ref_y: the positions the neighbour list was built from;
//                      attributes built, last_sort, builds
//   /progress          one attribute per value of the stage's own progress (empty at its start)
//   /metrics/<name>    the metrics reported so far (length-1 datasets, with units); attribute
//                      order lists their names in the order they were reported
//   /series/<column>   the load curve recorded so far
//
// Every dataset is chunked, shuffled, deflated and Fletcher32-checksummed. A checkpoint is
// built in memory and committed under its name (temporary name, fsync, rename, fsync of the
// directory) after its sidecar "<file>.sha256", which holds the file's SHA-256; a checkpoint
// without a matching sidecar is treated as damaged. Nothing here knows what a stage is.

#include <cstdint>
#include <string>
#include <vector>

#include "io/results.hpp"
#include "sph/particles.hpp"

namespace caldera::io {

// 3: the Drucker-Prager state holds its cone (alpha_phi, k_c, alpha_psi).
inline constexpr std::int64_t kCheckpointFormatVersion = 3;

struct BodyState {
  std::string name;
  double vx = 0.0, vy = 0.0, fx = 0.0, fy = 0.0;
};

struct Checkpoint {
  std::int64_t format_version = kCheckpointFormatVersion;
  std::string code_version;  ///< CALDERA_VERSION of the build that wrote it
  std::string git_commit;    ///< the commit it was built from ("" when unknown)
  std::string run_id;
  std::int64_t stage_index = 0;  ///< the stage to run or continue next, counting from 0
  std::string stage;             ///< its name
  std::int64_t step = 0;
  double time = 0.0;
  double damping = 0.0;       ///< the integrator's velocity damping in effect
  double wall_seconds = 0.0;  ///< wall time the run has taken so far, all attempts
  std::int64_t snapshots = 0;  ///< field snapshots in the results file so far
  std::vector<NamedValue> progress;
  std::vector<NamedValue> metrics;
  std::vector<Column> series;
  sph::Particles particles;
  std::vector<BodyState> bodies;
  // The neighbour list's state: the positions it was built from, so that a resumed run rebuilds
  // the same list (same pairs, same order) and rebuilds it at the same steps.
  bool neighbours_built = false;
  std::int64_t last_sort = 0, list_builds = 0;
  std::vector<double> ref_x, ref_y;
};

/// Writes `c` to `path` durably, then its SHA-256 sidecar; returns the digest. Throws RunError
/// naming the file and the reason (disk full, read-only, ...) and leaves no partial file under
/// `path`.
std::string write_checkpoint(const std::string& path, const Checkpoint& c);

/// The sidecar's name: "<path>.sha256".
std::string checksum_name(const std::string& path);

/// Why the checkpoint at `path` is damaged (no sidecar, or a SHA-256 that does not match it), or
/// "" when it is intact. Throws RunError when the file cannot be read at all.
std::string checkpoint_damage(const std::string& path);

/// Reads a checkpoint after verifying it against its sidecar. Throws RunError describing the
/// damage (missing or mismatched sidecar, HDF5 or checksum error, missing object).
Checkpoint read_checkpoint(const std::string& path);

}  // namespace caldera::io
