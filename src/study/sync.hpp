#pragma once
// Taking into the catalogue what runs recorded in their own directories (Slurm array tasks):
// the one place where such records meet the SQLite file, run on one host.

#include <string>
#include <vector>

#include "catalog/catalog.hpp"

namespace caldera {

struct SyncReport {
  std::vector<std::string> ingested;  ///< "id: status" of each run whose record changed the catalogue
  std::vector<std::string> problems;  ///< records that were not taken in, and why
  std::size_t unchanged = 0;          ///< records the catalogue holds already
};

/// Takes in the record (state.json) of one catalogued run, if its run directory has one the
/// catalogue does not hold yet. A record that cannot be read, is another run's, or says done
/// while its results file does not check out, is added to the report's problems and not taken
/// in: a run is never made done by a partial record. Never throws for one run's trouble.
void sync_run(catalog::Catalog& catalog, const catalog::RunRow& row, SyncReport& report);

/// sync_run for every catalogued run that is not done and has a run directory (only the runs
/// of `study` when it is not empty). Idempotent: a second sync finds every record unchanged. A
/// run given to Slurm whose run directory is not found from here (a relative path, resolved
/// against the working directory) is reported.
SyncReport sync_catalog(catalog::Catalog& catalog, const std::string& study = "");

}  // namespace caldera
