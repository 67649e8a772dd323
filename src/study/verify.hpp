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

/// Sets one snapshot of each results file side by side: the header and its attributes (the
/// snapshot's theta metrics), and every dataset, particle by particle. A dataset the catalogued
/// file lacks (written by an older build) is not compared.
void compare_snapshot(const io::SnapshotFields& catalogued, const io::SnapshotFields& now, Comparison& out);

/// The same for every snapshot of two files, and their number.
void compare_snapshots(const std::vector<io::SnapshotFields>& catalogued,
                       const std::vector<io::SnapshotFields>& now, Comparison& out);

/// What the catalogue holds of one run, read before any rerun starts (a catalogue that another
/// process writes meanwhile is not read again while the reruns take their hours).
struct CataloguedRun {
  std::string id;
  std::string status = "absent";  ///< the catalogue's status ("absent" when it is not there)
  std::string catalogued_by;      ///< the git commit of the build that ran it, where known
  std::string results_file;       ///< as catalogued
  /// The results file where it is on disk (a relative path looked for beside the catalogue,
  /// then from the working folder, as for `caldera measure`); empty where it is not.
  std::string results_on_disk;
  std::vector<catalog::MetricRow> metrics;
  std::vector<catalog::LoadRow> curve;
  /// "key=value" for what changes what a run writes or checks but not its id
  /// (output.snapshots, output.guard_every), as the attempt that finished it had them: from the
  /// parameters its results file records (each attempt rewrites them), else from the catalogue's
  /// (those of the study that first planned it).
  std::vector<std::string> settings;
};

/// Reads what `catalog` holds of run `id`; only a done run's metrics, curve and settings.
CataloguedRun read_catalogued_run(catalog::Catalog& catalog, const std::string& id);

enum class Verdict {
  identical,  ///< done in the catalogue, and reproduced bit for bit
  differs,    ///< done in the catalogue, and something came out otherwise
  failed,     ///< done in the catalogue, and failed now
  not_done,   ///< not done in the catalogue: nothing to set it beside
};

struct Verification {
  std::string id;
  Verdict verdict = Verdict::not_done;
  std::string status;         ///< the catalogue's status of the run
  std::string error;          ///< when it failed now
  std::string catalogued_by;  ///< the git commit of the build that catalogued it, where known
  std::string rerun_dir;      ///< where the rerun wrote its results
  Comparison comparison;
};

/// Verifies one run of a study: when the catalogue holds it done, runs it again (with the
/// catalogued run's settings) with its results in `rerun_dir`, which must not exist yet, and no
/// checkpoints, and compares, one snapshot at a time. The results files are compared when the
/// catalogued one is on disk. A RunError of the rerun is its verdict (failed); Interrupted
/// propagates.
Verification verify_run(const Study& run, const CataloguedRun& catalogued, const std::string& rerun_dir,
                        stage::ProgressSink* progress);

}  // namespace caldera
