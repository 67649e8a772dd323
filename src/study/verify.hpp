#pragma once
// Whether this build reproduces a catalogued run: the run executed again, away from the
// catalogue, and what it gives set beside what the catalogue and the run's results file hold,
// bit for bit. A run's id is its physics, so a done run is a cache hit to `caldera run`
// whatever build asks; after a change of the code this says whether the runs already on disk
// still stand. The same input on the same build must give the same bits (on any thread count,
// across a resume), so any difference is a change of the code, the compiler or the machine's
// arithmetic. Nothing is written to the catalogue or to the catalogued run's folder.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "catalog/catalog.hpp"
#include "io/results.hpp"
#include "stage/stage.hpp"
#include "study/study.hpp"

namespace caldera {

/// Whether a metric says what a run cost rather than what it found: the wall time and what it
/// is divided into, the thread count, the checkpoints taken (a wall-clock cadence). These are
/// not compared.
bool is_cost_metric(std::string_view name);

/// One quantity that came out otherwise: where, how many of its values differ, and the first
/// of them as catalogued and as computed now.
struct Difference {
  std::string what;       ///< "metric theta", "load curve fy", "snapshot 1 x", ...
  std::size_t count = 1;  ///< values that differ (of `of`)
  std::size_t of = 1;     ///< values compared
  double catalogued = 0.0, now = 0.0;
  std::size_t first = 0;  ///< the index of the first that differs (a sample, a particle)
};

/// What was compared and what differed, for one run.
struct Comparison {
  std::size_t metrics = 0;               ///< metrics compared (cost metrics aside)
  std::size_t samples = 0;               ///< load-curve samples compared
  std::size_t snapshots = 0;             ///< snapshots compared
  std::size_t values = 0;                ///< numbers compared in all
  std::vector<std::string> new_metrics;  ///< computed now, absent from the catalogue (a newer build's)
  std::vector<Difference> differences;
  std::string results_note;  ///< why the results files were not compared, where they were not
  std::string unreadable;    ///< why the catalogued results file could not be read (not identical)
  bool identical() const { return differences.empty() && unreadable.empty(); }
};

/// Sets a run's metrics as computed now beside the catalogued ones. A catalogued metric this
/// build no longer computes is a difference; one it computes that the catalogue lacks is listed
/// in new_metrics, not counted as one (the run predates it).
void compare_metrics(const std::vector<catalog::MetricRow>& catalogued,
                     const std::vector<catalog::MetricRow>& now, Comparison& out);

/// Sets the load curves side by side, column by column. A catalogued work_viscous of NaN (NULL:
/// catalogued before it was recorded) is not compared.
void compare_load_curves(const std::vector<catalog::LoadRow>& catalogued,
                         const std::vector<catalog::LoadRow>& now, Comparison& out);

/// Sets two results files' snapshots side by side: their number, each one's header and
/// attributes (the snapshot's theta metrics), and every dataset, particle by particle. A
/// dataset the catalogued file lacks (written by an older build) is not compared.
void compare_snapshots(const std::vector<io::SnapshotFields>& catalogued,
                       const std::vector<io::SnapshotFields>& now, Comparison& out);

enum class Verdict {
  identical,  ///< done in the catalogue, and reproduced bit for bit
  differs,    ///< done in the catalogue, and something came out otherwise
  failed,     ///< done in the catalogue, and failed now
  not_done,   ///< not done in the catalogue: nothing to set it beside
};

struct Verification {
  std::string id;
  Verdict verdict = Verdict::not_done;
  std::string status;         ///< the catalogue's status of the run ("absent" when it is not there)
  std::string error;          ///< when it failed now
  std::string catalogued_by;  ///< the git commit of the build that catalogued it, where known
  std::string rerun_dir;      ///< where the rerun wrote its results
  Comparison comparison;
};

/// Verifies one run of a study: when the catalogue holds it done, runs it again with its
/// results in `rerun_dir` (which must not exist yet) and no checkpoints, and compares. The
/// results files are compared when the catalogued one is on disk. A RunError of the rerun is
/// its verdict (failed); Interrupted propagates.
Verification verify_run(const Study& run, catalog::Catalog& catalog, const std::string& rerun_dir,
                        stage::ProgressSink* progress);

}  // namespace caldera
