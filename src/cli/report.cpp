// What `caldera run` and `caldera params` print: a run's report as text or JSON, and the
// parameter listing for scripts.

#include "cli/report.hpp"

#include <cstdio>
#include <string>
#include <type_traits>
#include <variant>

#include "core/params.hpp"

namespace caldera::cli {
namespace {

/// A catalogue value as JSON: null, an integer, a real or a string.
nlohmann::json value_json(const catalog::Value& v) {
  return std::visit(
      [](const auto& x) -> nlohmann::json {
        if constexpr (std::is_same_v<std::decay_t<decltype(x)>, std::monostate>) {
          return nullptr;
        } else {
          return x;
        }
      },
      v);
}

}  // namespace

nlohmann::json to_json(const ParamValue& v) {
  return std::visit([](const auto& x) { return nlohmann::json(x); }, v);
}

/// `caldera params --format json`: every declared parameter for scripts, in listing order. `default`
/// is the value as a study writes it and `stored_default` as the catalogue stores it (a boolean
/// as 0 or 1, a list as its TOML), both null for a derived default, which `derived_default`
/// describes.
std::string parameter_listing_json() {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const caldera::ParamSpec& spec : caldera::declared_parameters()) {
    nlohmann::ordered_json p;
    p["key"] = spec.key;
    p["expected"] = caldera::describe_expected(spec);
    p["unit"] = spec.unit;
    p["default"] = spec.fallback ? to_json(*spec.fallback) : nlohmann::json();
    const caldera::catalog::Value stored = caldera::stored_default(spec);
    p["stored_default"] = value_json(stored);
    p["derived_default"] = spec.derived_default;
    p["physics"] = spec.physics;
    p["identity_when_set"] = spec.identity_when_set;
    p["description"] = spec.description;
    out.push_back(p);
  }
  return json_text(out) + "\n";
}

/// A catalogued parameter as the JSON of its declared kind (a list is stored as its TOML text,
/// which is a JSON array too).
nlohmann::json to_json(const caldera::catalog::ParameterRow& p) {
  if (std::holds_alternative<std::monostate>(p.value)) return nullptr;
  if (p.kind == "boolean") return std::get<std::int64_t>(p.value) != 0;
  if (p.kind == "list") return nlohmann::json::parse(std::get<std::string>(p.value), nullptr, false);
  return value_json(p.value);
}

/// A run's report as JSON, the same keys whether it ran now or came from the catalogue: id,
/// study, file, status, cache_hit, stages, parameters, metrics, results_file and the load
/// curve column by column, as a plotting script wants it.
nlohmann::ordered_json run_json(const std::string& id, const caldera::Study& run, bool cache_hit,
                                const std::vector<std::string>& stages, const nlohmann::ordered_json& params,
                                const std::vector<caldera::catalog::MetricRow>& metrics,
                                const std::string& results_file,
                                const std::vector<caldera::catalog::LoadRow>& curve) {
  nlohmann::ordered_json out;
  out["id"] = id;
  out["study"] = run.name;
  out["file"] = run.path;
  out["status"] = "done";
  out["cache_hit"] = cache_hit;
  out["stages"] = stages;
  out["parameters"] = params;
  nlohmann::ordered_json values = nlohmann::ordered_json::object();
  for (const auto& m : metrics) {
    if (const auto count = caldera::catalog::count_value(m.name, m.value))
      values[m.name] = *count;
    else
      values[m.name] = m.value;
  }
  out["metrics"] = values;
  if (!results_file.empty()) out["results_file"] = results_file;
  if (!curve.empty()) {
    nlohmann::ordered_json columns = nlohmann::ordered_json::object();
    const auto column = [&](const char* name, auto member) {
      nlohmann::json v = nlohmann::json::array();
      for (const auto& s : curve) v.push_back(s.*member);
      columns[name] = v;
    };
    using L = caldera::catalog::LoadRow;
    column("delta", &L::delta);
    column("fy", &L::fy);
    column("kinetic", &L::kinetic);
    column("work_trapdoor", &L::work_trapdoor);
    column("work_gravity", &L::work_gravity);
    column("time", &L::time);
    column("step", &L::step);
    column("work_viscous", &L::work_viscous);
    out["load_curve"] = columns;
  }
  return out;
}

/// A run's metrics as a table of name, value and unit, the names' column as wide as the longest.
void print_metrics(const std::vector<caldera::catalog::MetricRow>& metrics) {
  int width = 28;
  for (const auto& m : metrics) width = std::max(width, static_cast<int>(m.name.size()));
  std::printf("%-*s %16s  %s\n", width, "metric", "value", "unit");
  for (const auto& m : metrics) {
    if (const auto count = caldera::catalog::count_value(m.name, m.value))
      std::printf("%-*s %16lld  %s\n", width, m.name.c_str(), static_cast<long long>(*count), m.unit.c_str());
    else
      std::printf("%-*s %16.8g  %s\n", width, m.name.c_str(), m.value, m.unit.c_str());
  }
}

void print_text(const caldera::RunReport& r) {
  std::printf("study   %s (%s)\n", r.result.study.c_str(), r.result.path.c_str());
  std::printf("run     %s\n", r.id.c_str());
  std::string stages;
  for (const auto& s : r.result.stages) stages += (stages.empty() ? "" : ", ") + s;
  std::printf("stages  %s\n\n", stages.c_str());
  print_metrics(r.metrics);
  if (!r.results_file.empty()) std::printf("\nresults %s\n", r.results_file.c_str());
}

std::string describe_swept(const caldera::Study& run) {
  std::string s;
  for (const auto& [key, value] : run.swept)
    s += (s.empty() ? "" : ", ") + key + " = " + caldera::format_value(value);
  return s;
}

/// A catalogued run's metrics as text lines or a JSON object.
void print_cached_text(const caldera::RunReport& r) {
  std::printf("study   %s (%s)\n", r.run->name.c_str(), r.run->path.c_str());
  std::printf("run     %s: %s; its catalogued metrics:\n\n", r.id.c_str(),
              r.outcome == caldera::Outcome::cache_hit ? "cache hit, done before" : "done");
  print_metrics(r.metrics);
  if (!r.results_file.empty()) std::printf("\nresults %s\n", r.results_file.c_str());
}

}  // namespace caldera::cli
