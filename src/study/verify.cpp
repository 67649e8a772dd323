#include "study/verify.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <utility>
#include <variant>

#include "core/error.hpp"
#include "study/execute.hpp"
#include "study/identity.hpp"
#include "study/runner.hpp"
#include "study/study.hpp"

namespace caldera {
namespace {

constexpr double kAbsent = std::numeric_limits<double>::quiet_NaN();

/// Bit for bit, but any NaN equals any NaN: the catalogue keeps a NaN as NULL and gives back
/// the one quiet NaN, whatever bits the run had.
bool same(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

/// Compares two columns value by value, and records one Difference for the column when any
/// value, or the length, differs (a value that one side lacks counts as differing, and shows
/// as NaN on that side).
void compare_column(const std::string& what, const std::vector<double>& catalogued,
                    const std::vector<double>& now, Comparison& out) {
  Difference d;
  d.what = what;
  d.count = 0;
  d.of = std::max(catalogued.size(), now.size());
  for (std::size_t k = 0; k < d.of; ++k) {
    const double a = k < catalogued.size() ? catalogued[k] : kAbsent;
    const double b = k < now.size() ? now[k] : kAbsent;
    if (k < catalogued.size() && k < now.size() && same(a, b)) continue;
    if (d.count == 0) {
      d.first = k;
      d.catalogued = a;
      d.now = b;
    }
    ++d.count;
  }
  out.values += std::min(catalogued.size(), now.size());
  if (d.count > 0) out.differences.push_back(std::move(d));
}

void compare_value(const std::string& what, double catalogued, double now, Comparison& out) {
  compare_column(what, {catalogued}, {now}, out);
}

}  // namespace

bool is_cost_metric(std::string_view name) {
  return name == "wall_seconds" || name == "ns_per_particle_step" || name == "threads" ||
         name == "checkpoint.count" || name == "checkpoint.seconds" || name == "checkpoint.share";
}

void compare_metrics(const std::vector<catalog::MetricRow>& catalogued,
                     const std::vector<catalog::MetricRow>& now, Comparison& out) {
  std::map<std::string, double> computed;
  for (const catalog::MetricRow& m : now) computed.emplace(m.name, m.value);
  for (const catalog::MetricRow& m : catalogued) {
    if (is_cost_metric(m.name)) continue;
    ++out.metrics;
    const auto it = computed.find(m.name);
    if (it == computed.end()) {
      out.differences.push_back({"metric " + m.name + " (no longer computed)", 1, 1, m.value, kAbsent, 0});
      continue;
    }
    compare_value("metric " + m.name, m.value, it->second, out);
  }
  std::map<std::string, bool> known;
  for (const catalog::MetricRow& m : catalogued) known.emplace(m.name, true);
  for (const catalog::MetricRow& m : now) {
    if (!is_cost_metric(m.name) && known.count(m.name) == 0) out.new_metrics.push_back(m.name);
  }
}

void compare_load_curves(const std::vector<catalog::LoadRow>& catalogued,
                         const std::vector<catalog::LoadRow>& now, Comparison& out) {
  out.samples = std::max(catalogued.size(), now.size());
  const auto column = [](const std::vector<catalog::LoadRow>& rows, auto member) {
    std::vector<double> v;
    v.reserve(rows.size());
    for (const catalog::LoadRow& r : rows) v.push_back(static_cast<double>(r.*member));
    return v;
  };
  compare_column("load curve delta", column(catalogued, &catalog::LoadRow::delta),
                 column(now, &catalog::LoadRow::delta), out);
  compare_column("load curve fy", column(catalogued, &catalog::LoadRow::fy),
                 column(now, &catalog::LoadRow::fy), out);
  compare_column("load curve kinetic", column(catalogued, &catalog::LoadRow::kinetic),
                 column(now, &catalog::LoadRow::kinetic), out);
  compare_column("load curve work_trapdoor", column(catalogued, &catalog::LoadRow::work_trapdoor),
                 column(now, &catalog::LoadRow::work_trapdoor), out);
  compare_column("load curve work_gravity", column(catalogued, &catalog::LoadRow::work_gravity),
                 column(now, &catalog::LoadRow::work_gravity), out);
  compare_column("load curve time", column(catalogued, &catalog::LoadRow::time),
                 column(now, &catalog::LoadRow::time), out);
  compare_column("load curve step", column(catalogued, &catalog::LoadRow::step),
                 column(now, &catalog::LoadRow::step), out);
  // A catalogue from before the viscosity's work was recorded holds NULL there: not compared.
  const bool viscous_recorded =
      std::none_of(catalogued.begin(), catalogued.end(),
                   [](const catalog::LoadRow& r) { return std::isnan(r.work_viscous); });
  if (viscous_recorded) {
    compare_column("load curve work_viscous", column(catalogued, &catalog::LoadRow::work_viscous),
                   column(now, &catalog::LoadRow::work_viscous), out);
  }
}

void compare_snapshots(const std::vector<io::SnapshotFields>& catalogued,
                       const std::vector<io::SnapshotFields>& now, Comparison& out) {
  out.snapshots = std::max(catalogued.size(), now.size());
  compare_value("snapshots (their number)", static_cast<double>(catalogued.size()),
                static_cast<double>(now.size()), out);
  for (std::size_t s = 0; s < std::min(catalogued.size(), now.size()); ++s) {
    const io::SnapshotFields& a = catalogued[s];
    const io::SnapshotFields& b = now[s];
    const std::string at = "snapshot " + std::to_string(a.header.index) + " ";
    compare_value(at + "delta", a.header.delta, b.header.delta, out);
    compare_value(at + "time", a.header.time, b.header.time, out);
    compare_value(at + "fy", a.header.fy, b.header.fy, out);
    compare_value(at + "step", static_cast<double>(a.header.step), static_cast<double>(b.header.step), out);
    std::map<std::string, double> attributes;
    for (const io::NamedValue& v : b.header.attributes) attributes.emplace(v.name, v.value);
    for (const io::NamedValue& v : a.header.attributes) {
      const auto it = attributes.find(v.name);
      compare_value(at + v.name, v.value, it == attributes.end() ? kAbsent : it->second, out);
    }
    std::map<std::string, const std::vector<double>*> fields;
    for (const auto& [name, values] : b.fields) fields.emplace(name, &values);
    for (const auto& [name, values] : a.fields) {
      const auto it = fields.find(name);
      compare_column(at + name, values, it == fields.end() ? std::vector<double>{} : *it->second, out);
    }
  }
}

Verification verify_run(const Study& run, catalog::Catalog& catalog, const std::string& rerun_dir,
                        stage::ProgressSink* progress) {
  Verification v;
  v.id = run_id(run.params);
  const std::optional<catalog::RunRow> row = catalog.find(v.id);
  v.status = row ? row->status : "absent";
  if (!row || row->status != "done") return v;
  {
    catalog::Statement q = catalog.db().prepare("SELECT git_commit, git_dirty FROM runs WHERE id = ?1");
    q.bind(1, v.id);
    if (q.step() && !q.is_null(0))
      v.catalogued_by = q.text(0) + (!q.is_null(1) && q.integer(1) != 0 ? " (dirty)" : "");
  }
  v.rerun_dir = rerun_dir;
  // Of what a run's id leaves out, only the snapshots change what it writes: the rerun takes
  // the catalogued run's, whatever the study file asks for now.
  Study again = run;
  for (const catalog::ParameterRow& p : catalog.parameters_of(v.id)) {
    const auto* text = std::get_if<std::string>(&p.value);
    if (p.key == "output.snapshots" && text != nullptr) apply_override(again.params, p.key + "=" + *text);
  }
  RunOptions options;
  options.progress = progress;
  options.results_dir = rerun_dir;
  RunResult result;
  try {
    result = run_study(again, options);
  } catch (const RunError& e) {
    v.verdict = Verdict::failed;
    v.error = e.what();
    return v;
  }
  Comparison& c = v.comparison;
  compare_metrics(catalog.metrics_of(v.id), metric_rows(result.metrics), c);
  compare_load_curves(catalog.load_curve_of(v.id), load_rows(result.curve), c);
  // A relative path is the catalogue's folder's, or else the working folder's, as for `caldera
  // measure`.
  std::filesystem::path file = row->results_file;
  std::error_code ec;
  if (file.is_relative() && !file.empty()) {
    const std::filesystem::path beside = std::filesystem::absolute(catalog.db().path()).parent_path() / file;
    if (std::filesystem::exists(beside, ec)) file = beside;
  }
  if (file.empty() || !std::filesystem::exists(file, ec)) {
    c.results_note = file.empty() ? "the catalogue names no results file for it"
                                  : "its results file " + row->results_file + " is not on disk";
  } else {
    try {
      compare_snapshots(io::read_snapshot_fields(file.string()),
                        io::read_snapshot_fields(result.results_file), c);
    } catch (const InputError& e) {  // not a caldera results file (any longer)
      c.unreadable = std::string("its results file cannot be read: ") + e.what();
    } catch (const RunError& e) {
      c.unreadable = std::string("its results file cannot be read: ") + e.what();
    }
  }
  v.verdict = c.identical() ? Verdict::identical : Verdict::differs;
  return v;
}

}  // namespace caldera
