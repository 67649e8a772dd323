// `caldera estimate`, and the estimates `caldera show` prints for a run: its error towards each
// limit of study/estimate.hpp and what each shortcut it takes cost it.

#include "cli/estimate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "catalog/select.hpp"
#include "catalog/table.hpp"
#include "cli/cluster.hpp"
#include "cli/inspect.hpp"
#include "core/error.hpp"
#include "study/estimate.hpp"

namespace caldera::cli {

void print_run_estimates(caldera::catalog::Catalog& c, const std::string& full) {
  // Its error against each limit the catalogue holds a series towards: dx -> 0, and a trapdoor
  // lowered infinitely slowly.
  for (const caldera::LimitKey& k : caldera::limit_keys()) {
    const std::optional<caldera::LimitEstimate> e = caldera::estimate_limit(c, k.key, full);
    if (!e) continue;
    std::printf("\n%s error estimate (study/estimate.hpp), towards %s: series in %s",
                short_key(k.key).c_str(), k.limit.c_str(), k.key.c_str());
    for (const caldera::SeriesRun& s : e->series) std::printf(" %.6g", s.value);
    std::printf(" %s, the partner of the %s %.6g %s\n", k.unit.c_str(), k.run1.c_str(),
                e->series[e->partner].value, k.unit.c_str());
    const auto label = [](const caldera::LimitEstimate::Metric& m) {
      return m.name + (m.unit.empty() ? "" : " (" + m.unit + ")");
    };
    int width = 34;  // the measures' column, as wide as its longest name
    for (const caldera::LimitEstimate::Metric& m : e->metrics)
      width = std::max(width, static_cast<int>(label(m).size()));
    std::printf("  %-*s %-12s %-12s %s's error\n", width, "measure", "estimate", ("vs " + k.run1).c_str(),
                k.run1.c_str());
    const auto line = [width](const std::string& what, const caldera::MeasureEstimate& m) {
      std::printf("  %-*s %-12s %-12s %s\n", width, what.c_str(), format_number(m.error()).c_str(),
                  format_number(m.vs_first).c_str(), format_number(m.first_error).c_str());
    };
    line("F/F0 curve (RMS over delta)", e->load);
    for (const caldera::LimitEstimate::Metric& m : e->metrics) line(label(m), m.estimate);
  }
  // Each shortcut the run takes against a reference the catalogue holds: what it cost here.
  for (const auto& [key, reference] : caldera::shortcut_keys()) {
    const std::optional<caldera::ShortcutEstimate> e =
        caldera::estimate_shortcut(c, caldera::SeriesIndex(c, key), full);
    if (!e || (std::isnan(e->load) && e->metrics.empty())) continue;  // nothing to set side by side
    std::printf("\n%s shortcut (study/estimate.hpp): %s against run %s, %s (%s = %s)\n", key.c_str(),
                caldera::catalog::display(e->value).c_str(), e->reference.c_str(), reference.c_str(),
                key.c_str(), caldera::catalog::display(e->reference_value).c_str());
    const auto label = [](const caldera::ShortcutEstimate::Metric& m) {
      return m.name + (m.unit.empty() ? "" : " (" + m.unit + ")");
    };
    int width = 34;
    for (const auto& m : e->metrics) width = std::max(width, static_cast<int>(label(m).size()));
    std::printf("  %-*s %s\n", width, "measure", "difference");
    if (!std::isnan(e->load))  // runs without a load curve (no lowering) have none to set side by side
      std::printf("  %-*s %s\n", width, "F/F0 curve (RMS over delta)", format_number(e->load).c_str());
    for (const auto& m : e->metrics)
      std::printf("  %-*s %s\n", width, label(m).c_str(), format_number(m.difference).c_str());
  }
}

namespace {

/// An estimate's cell: four significant digits for a reader (table, markdown), every digit in
/// csv and json, for the scripts that read them; empty for NaN.
caldera::catalog::Value estimate_cell(double v, const std::string& format) {
  if (std::isnan(v)) return {};
  return format == "table" || format == "markdown" ? std::stod(format_number(v)) : v;
}

/// `caldera estimate EXPR --against KEY`: each selected done run's shortcut estimate along KEY
/// (study/estimate.hpp), one row a run; "none" where the run is at the reference or has none.
int shortcut_table(caldera::catalog::Catalog& c, const std::string& expr,
                   const std::vector<std::string>& names, const std::string& format, const std::string& key) {
  const auto selected = caldera::catalog::select_runs(c.db(), expr, {key}, query_declarations());
  const caldera::SeriesIndex index(c, key);
  caldera::catalog::Table t;
  t.header = {"id", "study", key, "reference", "reference_value", "F_difference"};
  for (const std::string& n : names) t.header.push_back(n + "_difference");
  const auto number = [&format](double v) { return estimate_cell(v, format); };
  for (const auto& row : selected.rows) {
    const std::string id = std::get<std::string>(row[0]);
    if (std::get<std::string>(row[2]) != "done") continue;
    std::vector<caldera::catalog::Value> out = {id, row[1], row[3]};
    const std::optional<caldera::ShortcutEstimate> e = caldera::estimate_shortcut(c, index, id, names);
    if (!e) {
      out.emplace_back(std::string("none"));
      out.resize(t.header.size());
      t.rows.push_back(std::move(out));
      continue;
    }
    out.insert(out.end(), {e->reference, e->reference_value, number(e->load)});
    for (const std::string& n : names) {
      caldera::catalog::Value v;
      for (const auto& m : e->metrics)
        if (m.name == n) v = number(m.difference);
      out.push_back(v);
    }
    t.rows.push_back(std::move(out));
  }
  std::cout << caldera::catalog::format_table(t, format);
  return 0;
}

}  // namespace

/// `caldera estimate [EXPR]`: each selected done run's error estimate towards the limit of
/// `along` (scene.dx or stages.lowering.speed; study/estimate.hpp), for the F/F0 curve and the
/// metrics named in `metrics`; with `against`, what a shortcut cost each run instead. A name
/// given (`named`) that no catalogued run has as a metric is refused: its column would be empty
/// for a misspelling. The default names are not checked, so that a catalogue without a theta
/// yet gives empty columns.
int estimate_command(const std::string& catalog, const std::string& expr, const std::string& metrics,
                     bool named, const std::string& format, const std::string& against,
                     const std::string& along) {
  caldera::catalog::Catalog c = caldera::catalog::Catalog::open_to_read(catalog);
  caldera::cli::sync_quietly(c);
  const std::vector<std::string> names = split_list(metrics);
  if (const std::vector<std::string> unknown =
          named ? caldera::unknown_metrics(c, names) : std::vector<std::string>{};
      !unknown.empty()) {
    std::string list;
    for (const std::string& n : unknown) list += (list.empty() ? "'" : ", '") + n + "'";
    throw caldera::InputError(
        catalog + ": estimate --metrics: no run has a metric " + list +
        "; expected metric names as `caldera show RUN` lists them (theta, theta_extent, "
        "theta_velocity, snapshot_1.theta, Fy_final_ratio, ...)");
  }
  if (!against.empty()) return shortcut_table(c, expr, names, format, against);
  const auto selected = caldera::catalog::select_runs(c.db(), expr, {along}, query_declarations());
  const caldera::SeriesIndex index(c, along);
  const std::string name = short_key(along);
  caldera::catalog::Table t;
  const auto limit = std::find_if(caldera::limit_keys().begin(), caldera::limit_keys().end(),
                                  [&](const caldera::LimitKey& k) { return k.key == along; });
  if (limit == caldera::limit_keys().end())
    throw caldera::InputError("estimate --along: " + along + " is not a key the estimate extrapolates along");
  t.header = {"id", "study", name, "series_" + name, "partner_" + name, "F_error", "F_vs_" + limit->run1};
  for (const std::string& n : names) t.header.push_back(n + "_error");
  const auto number = [&format](double v) { return estimate_cell(v, format); };
  for (const auto& row : selected.rows) {
    const std::string id = std::get<std::string>(row[0]);
    if (std::get<std::string>(row[2]) != "done") continue;
    std::vector<caldera::catalog::Value> out = {id, row[1], row[3]};
    const std::optional<caldera::LimitEstimate> e = caldera::estimate_limit(c, index, id, names);
    if (!e) {
      out.emplace_back(std::string("none"));
      out.resize(t.header.size());
      t.rows.push_back(std::move(out));
      continue;
    }
    std::string values;
    for (const caldera::SeriesRun& s : e->series)
      values += (values.empty() ? "" : " ") + format_number(s.value);
    out.insert(out.end(),
               {values, e->series[e->partner].value, number(e->load.error()), number(e->load.vs_first)});
    for (const std::string& n : names) {
      caldera::catalog::Value v;
      for (const caldera::LimitEstimate::Metric& m : e->metrics)
        if (m.name == n) v = number(m.estimate.error());
      out.push_back(v);
    }
    t.rows.push_back(std::move(out));
  }
  std::cout << caldera::catalog::format_table(t, format);
  return 0;
}

}  // namespace caldera::cli
