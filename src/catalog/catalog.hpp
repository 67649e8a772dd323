#pragma once
// The run catalogue: one SQLite file holding every run of every study, its typed parameters,
// metrics, load curve, files and provenance (schema: db/*.sql, documented in db/README.md).
// Many processes may share it: every write is one short BEGIN IMMEDIATE transaction, and a run
// is claimed atomically, so no run executes twice. It stores named, typed values and knows
// nothing of SPH.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "catalog/sqlite.hpp"

namespace caldera::catalog {

/// The catalogue's migrations, in order: {file name, SQL}; version = position + 1.
struct Migration {
  const char* name;
  const char* sql;
};
const std::vector<Migration>& migrations();

struct ParameterRow {
  std::string key;
  Value value;
  std::string kind;  ///< real, integer, boolean, text, list
};

struct NewRun {
  std::string id, study, study_file, run_dir;
  std::vector<ParameterRow> parameters;
};

struct Provenance {
  std::string host;
  std::int64_t pid = 0;
  std::int64_t threads = 0;
  std::string git_commit;
  bool git_dirty = false;
  std::string build_type, compiler, libraries, code_version;
};

struct MetricRow {
  std::string name;
  double value = 0.0;
  std::string unit;
};

/// Whether a metric counts something (steps, particles, threads, checkpoints). Every metric is
/// kept as a REAL; what a run or a query prints as JSON, csv or text writes a count's whole
/// value as an integer (8123, not 8123.0), so that a script reading it gets an integer.
bool is_count_metric(std::string_view name);
/// A metric's value as the integer it counts, where it is a count metric and `value` is whole;
/// otherwise nothing.
std::optional<std::int64_t> count_value(std::string_view name, double value);

struct LoadRow {
  double delta = 0.0, fy = 0.0, kinetic = 0.0, work_trapdoor = 0.0, work_gravity = 0.0, time = 0.0;
  std::int64_t step = 0;
  double work_viscous = std::numeric_limits<double>::quiet_NaN();  ///< NULL in the catalogue where unknown
};

struct RunRow {
  std::string id, study, study_file, status, run_dir, results_file, error;
  std::int64_t attempts = 0;
  std::string created_at, started_at, ended_at, heartbeat_at, host;
  std::int64_t pid = 0;
  std::string stage;
  double delta = 0.0, fraction = -1.0;
  std::string slurm_job;          ///< empty: never submitted to Slurm
  std::int64_t slurm_task = -1;   ///< the array task's index
  std::int64_t slurm_restarts = 0;
  std::int64_t state_sequence = 0;  ///< of the last state ingested from the run directory
  std::string state_digest;         ///< its SHA-256
};

struct CheckpointRow {
  std::string path;
  std::int64_t step = 0;
  std::string sha256, created_at;
};

/// What a run recorded about itself away from the catalogue (a Slurm array task writes it into
/// its run directory): `Catalog::ingest` takes it in.
struct RunRecord {
  std::string id, status, error;  ///< status: running, interrupted, failed or done
  std::int64_t sequence = 0;      ///< raised by every write of the record
  std::int64_t attempts = 0;
  Provenance who;
  std::string started_at, ended_at, heartbeat_at;
  std::string slurm_job;  ///< the array's job id
  std::int64_t slurm_task = -1, slurm_restarts = 0;
  std::string stage;
  double delta = 0.0, fraction = -1.0;
  std::vector<CheckpointRow> checkpoints;
  std::string results_file;  ///< done runs
  std::vector<MetricRow> metrics;
  std::vector<LoadRow> curve;
};

enum class Claim {
  claimed,           ///< this process runs it now
  done,              ///< already done: a cache hit
  running_elsewhere,  ///< another live process runs it
  failed_since        ///< it failed at or after the time the claim names: not retried
};

/// Refuses, as bad input, a catalogue path that cannot be one: empty, a folder, in a folder that
/// does not exist, or a file that is not an SQLite database. A missing file in an existing
/// folder is fine: it becomes a new catalogue.
void check_catalogue_path(const std::string& path);

class Catalog {
 public:
  /// Opens (creating) the catalogue and applies the migrations it lacks, each in its own
  /// transaction with its PRAGMA user_version. A catalogue newer than this build is refused.
  /// A database that holds tables but no caldera schema version is another program's, and is
  /// refused as bad input before anything is written to it.
  /// With Access::read_write (every command that writes) a file or folder this process cannot
  /// write is refused as bad input, naming why. With Access::read_only nothing is written: the
  /// schema must be this build's already.
  explicit Catalog(const std::string& path, Access access = Access::read_write);
  /// Opens a catalogue that must exist already, to write to it (`resume`, `sync`): a missing or
  /// empty file is refused, where the constructor would create the schema.
  static Catalog open_existing(const std::string& path);
  /// The same for the commands that only read (`query`, `show`, `status`, `table`, `estimate`,
  /// `measure`): read-write where this process may write the catalogue (so that it is upgraded
  /// and synced), read-only where it may not, such as another user's catalogue or a read-only
  /// filesystem.
  static Catalog open_to_read(const std::string& path);
  bool read_only() const { return db_.read_only(); }

  int schema_version();
  Database& db() { return db_; }

  /// Records a run as pending unless it is already catalogued, and its study as one of the
  /// run's either way (study_runs); true when the run was new.
  bool add_run(const NewRun& run);
  /// Takes the run for this process unless it is done or another live process runs it. A run
  /// marked running whose heartbeat is older than `stale_seconds`, or whose pid is gone on this
  /// host, is taken over. A failed run is taken too (it resumes), unless `failed_since` is set
  /// and the run failed at or after it (a utc_now time): the workers of one `run --jobs` leave a
  /// run that one of them failed to that failure rather than take it again.
  Claim claim(const std::string& id, const Provenance& who, double stale_seconds,
              const std::string& failed_since = {});
  void heartbeat(const std::string& id, const std::string& stage, double delta, double fraction);
  /// Marks the run done with its results, all in one transaction.
  void finish(const std::string& id, const std::string& results_file, const std::vector<MetricRow>& metrics,
              const std::vector<LoadRow>& curve);
  /// Marks the run failed or interrupted with the error.
  void stop(const std::string& id, const std::string& status, const std::string& error);
  /// Takes back a run added by a command that then failed before anything ran it (a submit whose
  /// sbatch refused): removed with its rows, but only while it is pending, never attempted and
  /// given to no Slurm job. Whether it was removed.
  bool withdraw(const std::string& id);

  /// Records a committed checkpoint file and forgets the removed ones, in one transaction.
  void record_checkpoint(const std::string& id, const std::string& path, std::int64_t step,
                         const std::string& sha256, const std::vector<std::string>& removed);
  using CheckpointRow = catalog::CheckpointRow;
  /// The run's recorded checkpoints, oldest first.
  std::vector<CheckpointRow> checkpoints_of(const std::string& id);
  /// Forgets every checkpoint of the run (when it starts over).
  void forget_checkpoints(const std::string& id);
  /// Records `to` as the run's directory, in one transaction with its checkpoints' paths that
  /// began with the directory recorded before, which now begin with `to` (the same files, named
  /// from elsewhere: an attempt resumed from another working folder).
  void move_run_dir(const std::string& id, const std::string& to);

  /// Takes in a run's record, all in one transaction, unless the last record taken in had this
  /// digest (the SHA-256 of the record's file), or the run is done already; true when it changed
  /// the run. A record that is not done brings no metrics or load curve: what a partial run
  /// reached is its progress, never a result.
  bool ingest(const RunRecord& record, const std::string& digest);
  /// Records the Slurm array job and task that are to run the run, and its run directory.
  void set_slurm(const std::string& id, const std::string& job, std::int64_t task, const std::string& run_dir);

  std::optional<RunRow> find(const std::string& id);
  /// Records `study` as one of the run's studies (study_runs), if it is not already.
  void add_to_study(const std::string& id, const std::string& study);
  /// Every run the study planned, whichever study catalogued it first.
  std::vector<RunRow> runs_of(const std::string& study);
  /// The studies that planned the run, by name (the first to catalogue it among them).
  std::vector<std::string> studies_of(const std::string& id);
  std::vector<MetricRow> metrics_of(const std::string& id);
  /// The parameters the run was catalogued with (by the first study to plan it), by key.
  std::vector<ParameterRow> parameters_of(const std::string& id);
  /// The run's load curve, in sample order (empty before it is done).
  std::vector<LoadRow> load_curve_of(const std::string& id);

 private:
  void migrate();
  /// Applies the migrations past the catalogue's schema version, each in its own transaction.
  void upgrade(int latest);
  void refresh_wide_view();
  /// Replaces the run's metrics and load curve (inside the caller's transaction).
  void write_results(const std::string& id, const std::vector<MetricRow>& metrics, const std::vector<LoadRow>& curve);
  Database db_;
};

/// The current time in UTC as ISO 8601 with milliseconds ("2026-12-13T14:05:09.123Z").
std::string utc_now();
/// Seconds since a time utc_now wrote; a huge number when it does not parse.
double age_seconds(const std::string& iso);
/// Whether a process with this pid exists on this host.
bool process_alive(std::int64_t pid);
/// This host's name.
std::string this_host();

}  // namespace caldera::catalog
