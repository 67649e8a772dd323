#pragma once
// What `caldera run` and `caldera params` print: a run's report as text or JSON, the same keys
// whether the run ran now or came from the catalogue, and the parameter listing for scripts.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "catalog/catalog.hpp"
#include "core/params.hpp"
#include "study/execute.hpp"
#include "study/study.hpp"

namespace caldera::cli {

/// JSON as the commands print it, `indent` spaces a level (-1: one line). A byte that is not
/// UTF-8 (in a name or a path an older build catalogued) comes out as U+FFFD rather than
/// failing the command.
template <class Json>
std::string json_text(const Json& j, int indent = 2) {
  return j.dump(indent, ' ', false, Json::error_handler_t::replace);
}

/// A parameter value as JSON: a number, a string, a boolean or a list.
nlohmann::json to_json(const ParamValue& v);

/// A catalogued parameter as the JSON of its declared kind (a list is stored as its TOML text,
/// which is a JSON array too).
nlohmann::json to_json(const catalog::ParameterRow& p);

/// `caldera params --format json`: every declared parameter, in listing order.
std::string parameter_listing_json();

/// A run's report as JSON: id, study, file, status, cache_hit, stages, parameters, metrics,
/// results_file and the load curve column by column.
nlohmann::ordered_json run_json(const std::string& id, const Study& run, bool cache_hit,
                                const std::vector<std::string>& stages, const nlohmann::ordered_json& params,
                                const std::vector<catalog::MetricRow>& metrics,
                                const std::string& results_file, const std::vector<catalog::LoadRow>& curve);

/// A run's metrics as a table of name, value and unit.
void print_metrics(const std::vector<catalog::MetricRow>& metrics);

/// A run just computed, as text.
void print_text(const RunReport& r);

/// A catalogued run (a cache hit, or a run a `--jobs` worker did), as text.
void print_cached_text(const RunReport& r);

/// A sweep point's swept values, "key = value, ...".
std::string describe_swept(const Study& run);

}  // namespace caldera::cli
