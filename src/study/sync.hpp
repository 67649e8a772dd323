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

/// Reads the record (state.json) of every catalogued run that is not done and has a run
/// directory (only the runs of `study` when it is not empty), and ingests each one the catalogue
/// does not hold yet. Idempotent: a second sync finds every record unchanged. A record that
/// cannot be read, or a done record whose results file does not check out, is reported and not
/// taken in: a run is never made done by a partial record.
SyncReport sync_catalog(catalog::Catalog& catalog, const std::string& study = "");

}  // namespace caldera
