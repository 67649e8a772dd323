// The catalogue's reads of one run or one study: its row, studies, metrics, parameters, load
// curve and checkpoints.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "catalog/catalog.hpp"

namespace caldera::catalog {
namespace {

constexpr const char* kRunColumns =
    "id, study, study_file, status, run_dir, results_file, error, attempts, created_at, started_at, "
    "ended_at, "
    "heartbeat_at, host, pid, stage, delta, fraction, slurm_job, slurm_task, slurm_restarts, state_sequence, "
    "state_digest";

RunRow read_run(Statement& q) {
  RunRow r;
  r.id = q.text(0);
  r.study = q.text(1);
  r.study_file = q.text(2);
  r.status = q.text(3);
  r.run_dir = q.text(4);
  r.results_file = q.text(5);
  r.error = q.text(6);
  r.attempts = q.integer(7);
  r.created_at = q.text(8);
  r.started_at = q.text(9);
  r.ended_at = q.text(10);
  r.heartbeat_at = q.text(11);
  r.host = q.text(12);
  r.pid = q.integer(13);
  r.stage = q.text(14);
  r.delta = q.real(15);
  r.fraction = q.is_null(16) ? -1.0 : q.real(16);
  r.slurm_job = q.text(17);
  r.slurm_task = q.is_null(18) ? -1 : q.integer(18);
  r.slurm_restarts = q.integer(19);
  r.state_sequence = q.integer(20);
  r.state_digest = q.text(21);
  return r;
}

}  // namespace

std::optional<RunRow> Catalog::find(const std::string& id) {
  Statement q = db_.prepare(std::string("SELECT ") + kRunColumns + " FROM runs WHERE id = ?1");
  q.bind(1, id);
  if (!q.step()) return std::nullopt;
  return read_run(q);
}

std::vector<RunRow> Catalog::runs_of(const std::string& study) {
  Statement q = db_.prepare(std::string("SELECT ") + kRunColumns +
                            " FROM runs WHERE id IN (SELECT run_id FROM study_runs WHERE study = ?1)"
                            " ORDER BY created_at, id");
  q.bind(1, study);
  std::vector<RunRow> rows;
  while (q.step()) rows.push_back(read_run(q));
  return rows;
}

std::vector<std::string> Catalog::studies_of(const std::string& id) {
  Statement q = db_.prepare("SELECT study FROM study_runs WHERE run_id = ?1 ORDER BY study");
  q.bind(1, id);
  std::vector<std::string> names;
  while (q.step()) names.push_back(q.text(0));
  return names;
}

std::vector<Catalog::CheckpointRow> Catalog::checkpoints_of(const std::string& id) {
  std::vector<CheckpointRow> rows;
  Statement q = db_.prepare(
      "SELECT path, step, sha256, created_at FROM checkpoints WHERE run_id = ?1 ORDER BY step, path");
  q.bind(1, id);
  while (q.step()) rows.push_back({q.text(0), q.integer(1), q.text(2), q.text(3)});
  return rows;
}

std::vector<MetricRow> Catalog::metrics_of(const std::string& id) {
  Statement q = db_.prepare("SELECT name, value, unit FROM metrics WHERE run_id = ?1 ORDER BY position");
  q.bind(1, id);
  std::vector<MetricRow> rows;
  // SQLite keeps a NaN (a fit through fewer than two points) as NULL, which reads as 0.
  while (q.step())
    rows.push_back(
        {q.text(0), q.is_null(1) ? std::numeric_limits<double>::quiet_NaN() : q.real(1), q.text(2)});
  return rows;
}

std::vector<ParameterRow> Catalog::parameters_of(const std::string& id) {
  Statement q = db_.prepare("SELECT key, value, kind FROM parameters WHERE run_id = ?1 ORDER BY key");
  q.bind(1, id);
  std::vector<ParameterRow> rows;
  while (q.step()) rows.push_back({q.text(0), q.value(1), q.text(2)});
  return rows;
}

std::vector<LoadRow> Catalog::load_curve_of(const std::string& id) {
  Statement q = db_.prepare(
      "SELECT delta, fy, kinetic, work_trapdoor, work_gravity, time, step, work_viscous FROM load_curve "
      "WHERE run_id = ?1 ORDER BY sample");
  q.bind(1, id);
  std::vector<LoadRow> rows;
  while (q.step()) {
    rows.push_back({q.real(0), q.real(1), q.real(2), q.real(3), q.real(4), q.real(5), q.integer(6),
                    q.is_null(7) ? std::numeric_limits<double>::quiet_NaN() : q.real(7)});
  }
  return rows;
}

}  // namespace caldera::catalog
