#pragma once
// The commands that read the catalogue and the runs' results: `query`, `status`, `show`,
// `table` and `measure` (`estimate` is cli/estimate.hpp). None of them writes a run; `status`, `query` and
// `table` first take in what runs recorded in their own directories (cli/cluster.hpp).

#include <string>
#include <vector>

#include "catalog/catalog.hpp"
#include "catalog/query.hpp"
#include "study/measure.hpp"

namespace caldera::cli {

/// The declared parameters for the catalogue's queries: every key, and the plain default of each
/// physics parameter that has one.
catalog::Declared query_declarations();

/// A parameter's last part (scene.dx -> dx), for a column's or a line's name.
std::string short_key(const std::string& key);
/// The names of a comma-separated list, spaces left out.
std::vector<std::string> split_list(const std::string& text);
/// Four significant digits: what an error estimate deserves.
std::string format_number(double v);

/// The full id of the run `id` names (the id or an unambiguous prefix of it); `catalog` is the
/// catalogue's path, for the messages.
std::string resolve_run(catalog::Catalog& c, const std::string& catalog, const std::string& id);

int query_command(const std::string& catalog, const std::string& expr, const std::string& columns,
                  const std::string& format);
int status_command(const std::string& catalog, const std::string& study);
int show_command(const std::string& catalog, const std::string& id);
int table_command(const std::string& catalog, const std::string& spec_path, const std::string& format);
int measure_runs_command(const std::string& catalog, const std::string& expr, const MeasureSettings& settings,
                         double at, const std::string& format);
int measure_command(const std::string& catalog, const std::string& run, const MeasureSettings& settings,
                    const std::string& format);

}  // namespace caldera::cli
