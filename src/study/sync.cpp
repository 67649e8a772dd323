#include "study/sync.hpp"

#include <filesystem>

#include "core/error.hpp"
#include "study/run_state.hpp"

namespace caldera {

void sync_run(catalog::Catalog& catalog, const catalog::RunRow& row, SyncReport& report) {
  try {
    const std::optional<RunState> state = read_run_state(row.run_dir);
    if (!state) {
      std::error_code ec;
      if (!row.slurm_job.empty() && !std::filesystem::exists(row.run_dir, ec)) {
        report.problems.push_back(row.id + ": its run directory " + row.run_dir +
                                  " is not found from here (run caldera where the run was submitted)");
      }
      return;
    }
    if (state->record.id != row.id) {
      report.problems.push_back(row.id + ": " + run_state_path(row.run_dir) + " is the record of run " +
                                state->record.id);
      return;
    }
    if (state->digest == row.state_digest) {
      ++report.unchanged;
      return;
    }
    if (state->record.status == "done") {
      if (const std::string problem = done_record_problem(*state); !problem.empty()) {
        report.problems.push_back(row.id + ": recorded done, but " + problem + "; not taken as done");
        return;
      }
    }
    if (catalog.ingest(state->record, state->digest)) {
      report.ingested.push_back(row.id + ": " + state->record.status);
    } else {
      ++report.unchanged;
    }
  } catch (const RunError& e) {
    report.problems.push_back(row.id + ": " + e.what());
  }
}

SyncReport sync_catalog(catalog::Catalog& catalog, const std::string& study) {
  SyncReport report;
  std::vector<catalog::RunRow> rows;
  {
    catalog::Statement q = catalog.db().prepare(
        "SELECT id FROM runs WHERE status != 'done' AND run_dir != '' AND "
        "(?1 = '' OR id IN (SELECT run_id FROM study_runs WHERE study = ?1)) ORDER BY id");
    q.bind(1, study);
    while (q.step()) rows.push_back(*catalog.find(q.text(0)));
  }
  for (const catalog::RunRow& row : rows) sync_run(catalog, row, report);
  return report;
}

}  // namespace caldera
