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

#include "catalog/paths.hpp"
#include "core/error.hpp"
#include "study/execute.hpp"
#include "study/runner.hpp"
#include "study/study.hpp"

namespace caldera {
namespace {

constexpr double kAbsent = std::numeric_limits<double>::quiet_NaN();

/// How two values count as the same: bit for bit (a results file's datasets), or as far as the
/// catalogue keeps them. SQLite stores a NaN as NULL and gives back the one quiet NaN, whatever
/// bits the run had, and it stores a REAL without a fractional part as an integer, so -0.0 comes
/// back as 0.0.
enum class Kept { bits, catalogue };

bool same(double a, double b, Kept kept) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  if (kept == Kept::catalogue && a == 0.0 && b == 0.0) return true;
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

/// Compares two columns value by value, and records one Difference for the column when any
/// value, or the length, differs (a value that one side lacks counts as compared and as
/// differing, and shows as NaN on that side).
void compare_column(const std::string& what, const std::vector<double>& catalogued,
                    const std::vector<double>& now, Kept kept, Comparison& out) {
  Difference d;
  d.what = what;
  d.count = 0;
  d.of = std::max(catalogued.size(), now.size());
  for (std::size_t k = 0; k < d.of; ++k) {
    const double a = k < catalogued.size() ? catalogued[k] : kAbsent;
    const double b = k < now.size() ? now[k] : kAbsent;
    if (k < catalogued.size() && k < now.size() && same(a, b, kept)) continue;
    if (d.count == 0) {
      d.first = k;
      d.catalogued = a;
      d.now = b;
    }
    ++d.count;
  }
  out.values += d.of;
  if (d.count > 0) out.differences.push_back(std::move(d));
}

void compare_value(const std::string& what, double catalogued, double now, Kept kept, Comparison& out) {
  compare_column(what, {catalogued}, {now}, kept, out);
}

/// The number of snapshots of a results file, or why it cannot be read.
std::size_t snapshot_count(const std::string& path, std::string& problem) {
  try {
    return io::read_snapshot_headers(path).size();
  } catch (const InputError& e) {  // not a caldera results file (any longer)
    problem = e.what();
  } catch (const RunError& e) {
    problem = e.what();
  }
  return 0;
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
  std::map<std::string, bool> known;
  for (const catalog::MetricRow& m : catalogued) {
    known.emplace(m.name, true);
    if (is_cost_metric(m.name)) continue;
    ++out.metrics;
    const auto it = computed.find(m.name);
    if (it == computed.end()) {
      out.differences.push_back({"metric " + m.name + " (no longer computed)", 1, 1, m.value, kAbsent, 0});
      ++out.values;
      continue;
    }
    compare_value("metric " + m.name, m.value, it->second, Kept::catalogue, out);
  }
  for (const catalog::MetricRow& m : now) {
    if (!is_cost_metric(m.name) && known.count(m.name) == 0) out.new_metrics.push_back(m.name);
  }
}

void compare_load_curves(const std::vector<catalog::LoadRow>& catalogued,
                         const std::vector<catalog::LoadRow>& now, Comparison& out) {
  out.samples = std::max(catalogued.size(), now.size());
  const auto compare = [&](const char* name, auto member) {
    std::vector<double> a, b;
    for (const catalog::LoadRow& r : catalogued) a.push_back(static_cast<double>(r.*member));
    for (const catalog::LoadRow& r : now) b.push_back(static_cast<double>(r.*member));
    compare_column(std::string("load curve ") + name, a, b, Kept::catalogue, out);
  };
  compare("delta", &catalog::LoadRow::delta);
  compare("fy", &catalog::LoadRow::fy);
  compare("kinetic", &catalog::LoadRow::kinetic);
  compare("work_trapdoor", &catalog::LoadRow::work_trapdoor);
  compare("work_gravity", &catalog::LoadRow::work_gravity);
  compare("time", &catalog::LoadRow::time);
  compare("step", &catalog::LoadRow::step);
  // A catalogue from before the viscosity's work was recorded holds NULL there: not compared.
  if (std::none_of(catalogued.begin(), catalogued.end(),
                   [](const catalog::LoadRow& r) { return std::isnan(r.work_viscous); }))
    compare("work_viscous", &catalog::LoadRow::work_viscous);
}

void compare_snapshot(const io::SnapshotFields& a, const io::SnapshotFields& b, Comparison& out) {
  const std::string at = "snapshot " + std::to_string(a.header.index) + " ";
  compare_value(at + "delta", a.header.delta, b.header.delta, Kept::bits, out);
  compare_value(at + "time", a.header.time, b.header.time, Kept::bits, out);
  compare_value(at + "fy", a.header.fy, b.header.fy, Kept::bits, out);
  compare_value(at + "step", static_cast<double>(a.header.step), static_cast<double>(b.header.step),
                Kept::bits, out);
  std::map<std::string, double> attributes;
  for (const io::NamedValue& v : b.header.attributes) attributes.emplace(v.name, v.value);
  for (const io::NamedValue& v : a.header.attributes) {
    const auto it = attributes.find(v.name);
    compare_value(at + v.name, v.value, it == attributes.end() ? kAbsent : it->second, Kept::bits, out);
  }
  std::map<std::string, const std::vector<double>*> fields;
  for (const auto& [name, values] : b.fields) fields.emplace(name, &values);
  for (const auto& [name, values] : a.fields) {
    const auto it = fields.find(name);
    compare_column(at + name, values, it == fields.end() ? std::vector<double>{} : *it->second, Kept::bits,
                   out);
  }
}

void compare_snapshots(const std::vector<io::SnapshotFields>& catalogued,
                       const std::vector<io::SnapshotFields>& now, Comparison& out) {
  out.snapshots = std::max(catalogued.size(), now.size());
  compare_value("snapshots (their number)", static_cast<double>(catalogued.size()),
                static_cast<double>(now.size()), Kept::bits, out);
  for (std::size_t s = 0; s < std::min(catalogued.size(), now.size()); ++s)
    compare_snapshot(catalogued[s], now[s], out);
}

CataloguedRun read_catalogued_run(catalog::Catalog& catalog, const std::string& id) {
  CataloguedRun r;
  r.id = id;
  const std::optional<catalog::RunRow> row = catalog.find(id);
  if (!row) return r;
  r.status = row->status;
  if (r.status != "done") return r;
  {
    catalog::Statement q = catalog.db().prepare("SELECT git_commit, git_dirty FROM runs WHERE id = ?1");
    q.bind(1, id);
    if (q.step() && !q.is_null(0))
      r.catalogued_by = q.text(0) + (!q.is_null(1) && q.integer(1) != 0 ? " (dirty)" : "");
  }
  r.metrics = catalog.metrics_of(id);
  r.curve = catalog.load_curve_of(id);
  r.results_file = row->results_file;
  const std::string file = catalog::recorded_path(catalog.db().path(), row->results_file);
  std::error_code ec;
  if (!file.empty() && std::filesystem::exists(file, ec)) r.results_on_disk = file;
  const std::vector<catalog::ParameterRow> parameters = catalog.parameters_of(id);
  for (const std::string key : {"output.snapshots", "output.guard_every"}) {
    std::string value;
    if (!r.results_on_disk.empty()) {
      try {
        value = io::recorded_parameter(r.results_on_disk, key);
      } catch (const InputError&) {  // not a results file: the comparison says so
      } catch (const RunError&) {
      }
    }
    for (const catalog::ParameterRow& p : parameters) {
      if (!value.empty() || p.key != key) continue;
      if (const auto* text = std::get_if<std::string>(&p.value)) value = *text;
      if (const auto* i = std::get_if<std::int64_t>(&p.value)) value = std::to_string(*i);
    }
    if (!value.empty()) r.settings.push_back(key + "=" + value);
  }
  return r;
}

Verification verify_run(const Study& run, const CataloguedRun& catalogued, const std::string& rerun_dir,
                        stage::ProgressSink* progress) {
  Verification v;
  v.id = catalogued.id;
  v.status = catalogued.status;
  if (v.status != "done") return v;
  v.catalogued_by = catalogued.catalogued_by;
  v.rerun_dir = rerun_dir;
  Study again = run;
  for (const std::string& setting : catalogued.settings) apply_override(again.params, setting);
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
  compare_metrics(catalogued.metrics, metric_rows(result.metrics), c);
  compare_load_curves(catalogued.curve, load_rows(result.curve), c);
  if (catalogued.results_on_disk.empty()) {
    c.results_note = catalogued.results_file.empty()
                         ? "the catalogue names no results file for it"
                         : "its results file " + catalogued.results_file + " is not on disk";
  } else {
    // One snapshot at a time: a large run's fields need not all be in memory at once.
    std::string problem;
    const std::size_t have = snapshot_count(catalogued.results_on_disk, problem);
    if (!problem.empty()) {
      c.unreadable = "the catalogued results file cannot be read: " + problem;
    } else {
      const std::size_t made = io::read_snapshot_headers(result.results_file).size();
      c.snapshots = std::max(have, made);
      compare_value("snapshots (their number)", static_cast<double>(have), static_cast<double>(made),
                    Kept::bits, c);
      for (std::size_t k = 0; k < std::min(have, made); ++k) {
        io::SnapshotFields old;
        try {
          old = io::read_snapshot_fields(catalogued.results_on_disk, k);
        } catch (const RunError& e) {
          c.unreadable = std::string("the catalogued results file cannot be read: ") + e.what();
          break;
        }
        compare_snapshot(old, io::read_snapshot_fields(result.results_file, k), c);
      }
    }
  }
  v.verdict = c.identical() ? Verdict::identical : Verdict::differs;
  return v;
}

}  // namespace caldera
