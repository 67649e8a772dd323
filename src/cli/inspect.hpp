#pragma once
// The commands that read the catalogue and the runs' results: `query`, `status`, `show`,
// `table`, `estimate` and `measure`. None of them writes a run; `status`, `query` and `table`
// first take in what runs recorded in their own directories (cli/cluster.hpp).

#include <string>

#include "catalog/catalog.hpp"
#include "catalog/query.hpp"
#include "study/measure.hpp"

namespace caldera::cli {

/// The declared parameters for the catalogue's queries: every key, and the plain default of each
/// physics parameter that has one.
catalog::Declared query_declarations();

/// The full id of the run `id` names (the id or an unambiguous prefix of it); `catalog` is the
/// catalogue's path, for the messages.
std::string resolve_run(catalog::Catalog& c, const std::string& catalog, const std::string& id);

int query_command(const std::string& catalog, const std::string& expr, const std::string& columns,
                  const std::string& format);
int status_command(const std::string& catalog, const std::string& study);
int show_command(const std::string& catalog, const std::string& id);
int table_command(const std::string& catalog, const std::string& spec_path, const std::string& format);
int estimate_command(const std::string& catalog, const std::string& expr, const std::string& metrics,
                     bool named, const std::string& format, const std::string& against = "",
                     const std::string& along = "scene.dx");
int measure_runs_command(const std::string& catalog, const std::string& expr, const MeasureSettings& settings,
                         double at, const std::string& format);
int measure_command(const std::string& catalog, const std::string& run, const MeasureSettings& settings,
                    const std::string& format);

}  // namespace caldera::cli
