#include "study/sync.hpp"

#include "core/error.hpp"
#include "study/run_state.hpp"

namespace caldera {

SyncReport sync_catalog(catalog::Catalog& catalog, const std::string& study) {
  SyncReport report;
  std::vector<catalog::RunRow> rows;
  {
    catalog::Statement q = catalog.db().prepare(
        "SELECT id FROM runs WHERE status != 'done' AND run_dir != '' AND (?1 = '' OR study = ?1) ORDER BY id");
    q.bind(1, study);
    while (q.step()) rows.push_back(*catalog.find(q.text(0)));
  }
  for (const catalog::RunRow& row : rows) {
    std::optional<RunState> state;
    try {
      state = read_run_state(row.run_dir);
    } catch (const RunError& e) {
      report.problems.push_back(row.id + ": " + e.what());
      continue;
    }
    if (!state) continue;
    if (state->record.id != row.id) {
      report.problems.push_back(row.id + ": " + run_state_path(row.run_dir) + " is the record of run " +
                                state->record.id);
      continue;
    }
    if (state->record.status == "done") {
      if (const std::string problem = done_record_problem(*state); !problem.empty()) {
        report.problems.push_back(row.id + ": recorded done, but " + problem + "; not taken as done");
        continue;
      }
    }
    if (state->record.sequence <= row.state_sequence) {
      ++report.unchanged;
      continue;
    }
    if (catalog.ingest(state->record)) {
      report.ingested.push_back(row.id + ": " + state->record.status);
    } else {
      ++report.unchanged;
    }
  }
  return report;
}

}  // namespace caldera
