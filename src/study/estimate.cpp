#include "study/estimate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include "core/params.hpp"
#include "study/execute.hpp"

namespace caldera {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The run's physics parameters as the catalogue holds them.
std::map<std::string, catalog::Value> physics_of(catalog::Catalog& c, const std::string& id) {
  std::map<std::string, catalog::Value> out;
  catalog::Statement q = c.db().prepare("SELECT key, value FROM parameters WHERE run_id = ?1");
  q.bind(1, id);
  while (q.step()) {
    const std::string key = q.text(0);
    const ParamSpec* spec = find_parameter(key);
    if (spec != nullptr && !spec->physics) continue;
    out.emplace(key, q.value(1));
  }
  return out;
}

/// A parameter's value, or its declared default when the run's rows lack it; monostate for a
/// missing parameter with no plain default (a derived one), which equals only another such.
catalog::Value value_or_default(const std::map<std::string, catalog::Value>& params, const std::string& key) {
  if (const auto it = params.find(key); it != params.end()) return it->second;
  const ParamSpec* spec = find_parameter(key);
  if (spec == nullptr || !spec->fallback) return {};
  return parameter_row(key, *spec->fallback).value;
}

double metric_or_nan(catalog::Catalog& c, const std::string& id, const std::string& name) {
  catalog::Statement q = c.db().prepare("SELECT value FROM metrics WHERE run_id = ?1 AND name = ?2");
  q.bind(1, id).bind(2, name);
  return q.step() && !q.is_null(0) ? q.real(0) : kNaN;
}

SeriesRun load_series_run(catalog::Catalog& c, const std::string& id, double dx) {
  SeriesRun r;
  r.id = id;
  r.dx = dx;
  const double f0 = metric_or_nan(c, id, "F0");
  catalog::Statement q = c.db().prepare("SELECT delta, fy FROM load_curve WHERE run_id = ?1 ORDER BY sample");
  q.bind(1, id);
  while (q.step()) {
    r.delta.push_back(q.real(0));
    r.load.push_back(q.real(1) / f0);
  }
  catalog::Statement m = c.db().prepare(
      "SELECT name, value FROM metrics WHERE run_id = ?1 AND value IS NOT NULL AND (name = 'theta' OR "
      "name = 'theta_extent' OR name LIKE '%.theta' OR name LIKE '%.theta_extent') ORDER BY name");
  m.bind(1, id);
  while (m.step()) r.thetas.emplace_back(m.text(0), m.real(1));
  return r;
}

}  // namespace

double curve_difference(const SeriesRun& fine, const SeriesRun& coarse) {
  if (fine.delta.empty() || coarse.delta.empty()) return kNaN;
  const double reach = std::min(fine.delta.back(), coarse.delta.back());
  double sum = 0.0;
  std::size_t n = 0, j = 0;
  for (std::size_t k = 0; k < fine.delta.size() && fine.delta[k] <= reach; ++k) {
    const double d = fine.delta[k];
    // The coarse curve at d, linearly, held at its first value before its first sample (as
    // numpy.interp does).
    while (j + 1 < coarse.delta.size() && coarse.delta[j + 1] < d) ++j;
    double value = coarse.load[j];
    if (d > coarse.delta[j] && j + 1 < coarse.delta.size()) {
      const double t = (d - coarse.delta[j]) / (coarse.delta[j + 1] - coarse.delta[j]);
      value = coarse.load[j] + t * (coarse.load[j + 1] - coarse.load[j]);
    }
    const double e = value - fine.load[k];
    sum += e * e;
    ++n;
  }
  return n == 0 ? kNaN : std::sqrt(sum / static_cast<double>(n));
}

std::vector<std::string> companions(catalog::Catalog& c, const std::string& id, const std::string& key) {
  const std::map<std::string, catalog::Value> mine = physics_of(c, id);
  // The catalogue narrows the candidates by the parameters every run of this build stores;
  // the exact comparison, defaults included, follows.
  std::vector<std::pair<std::string, catalog::Value>> fixed;
  for (const auto& [k, v] : mine) {
    const ParamSpec* spec = find_parameter(k);
    if (k != key && (spec == nullptr || !spec->identity_when_set)) fixed.emplace_back(k, v);
  }
  std::vector<std::string> candidates;
  {
    std::string sql =
        "SELECT p.run_id FROM parameters p JOIN runs r ON r.id = p.run_id AND r.status = 'done' "
        "WHERE p.run_id != ?1 AND (";
    for (std::size_t k = 0; k < fixed.size(); ++k) {
      if (k > 0) sql += " OR ";
      sql += "(p.key = ?" + std::to_string(2 * k + 2) + " AND p.value IS ?" + std::to_string(2 * k + 3) + ")";
    }
    sql += fixed.empty() ? "0)" : ")";
    sql += " GROUP BY p.run_id HAVING count(*) = " + std::to_string(fixed.size()) + " ORDER BY p.run_id";
    catalog::Statement q = c.db().prepare(sql);
    q.bind(1, id);
    for (std::size_t k = 0; k < fixed.size(); ++k) {
      q.bind(static_cast<int>(2 * k + 2), fixed[k].first).bind(static_cast<int>(2 * k + 3), fixed[k].second);
    }
    while (q.step()) candidates.push_back(q.text(0));
  }
  std::vector<std::string> out;
  for (const std::string& other : candidates) {
    const std::map<std::string, catalog::Value> theirs = physics_of(c, other);
    bool same = true;
    for (const auto* params : {&mine, &theirs}) {
      for (const auto& [k, v] : *params) {
        if (k == key) continue;
        if (value_or_default(mine, k) != value_or_default(theirs, k)) same = false;
      }
    }
    if (same && value_or_default(mine, key) != value_or_default(theirs, key)) out.push_back(other);
  }
  return out;
}

std::optional<DxEstimate> estimate_dx(catalog::Catalog& c, const std::string& id) {
  const std::optional<catalog::RunRow> row = c.find(id);
  if (!row || row->status != "done") return std::nullopt;
  const std::vector<std::string> others = companions(c, id, "scene.dx");
  if (others.empty()) return std::nullopt;
  const auto dx_of = [&](const std::string& run) {
    const catalog::Value v = value_or_default(physics_of(c, run), "scene.dx");
    const double* d = std::get_if<double>(&v);
    return d != nullptr ? *d : kNaN;
  };
  DxEstimate e;
  e.id = id;
  e.dx = dx_of(id);
  e.series.push_back(load_series_run(c, id, e.dx));
  for (const std::string& other : others) e.series.push_back(load_series_run(c, other, dx_of(other)));
  // Finest first; at one dx this run before the others, then by id.
  const auto rank = [&](const SeriesRun& r) { return std::make_tuple(r.dx, r.id != id, r.id); };
  std::sort(e.series.begin(), e.series.end(), [&](const SeriesRun& a, const SeriesRun& b) { return rank(a) < rank(b); });
  e.series.erase(std::unique(e.series.begin(), e.series.end(),
                             [](const SeriesRun& a, const SeriesRun& b) { return a.dx == b.dx; }),
                 e.series.end());
  if (e.series.size() < 2) return std::nullopt;
  // The partner: the dx nearest to twice the finest's (in ratio; the finer of two as near).
  const double finest = e.series[0].dx;
  for (std::size_t k = 2; k < e.series.size(); ++k) {
    if (std::abs(std::log(e.series[k].dx / (2.0 * finest))) <
        std::abs(std::log(e.series[e.partner].dx / (2.0 * finest))))
      e.partner = k;
  }
  const double factor = 1.0 / (e.series[e.partner].dx / finest - 1.0);
  const std::size_t self = static_cast<std::size_t>(
      std::find_if(e.series.begin(), e.series.end(), [&](const SeriesRun& r) { return r.id == id; }) -
      e.series.begin());
  const SeriesRun& run = e.series[self];
  e.load.vs_finest = self == 0 ? 0.0 : curve_difference(e.series[0], run);
  e.load.finest_error = curve_difference(e.series[0], e.series[e.partner]) * factor;
  const auto theta_of = [](const SeriesRun& r, const std::string& name) -> std::optional<double> {
    for (const auto& [n, v] : r.thetas)
      if (n == name) return v;
    return std::nullopt;
  };
  for (const auto& [name, value] : run.thetas) {
    const std::optional<double> first = theta_of(e.series[0], name), partner = theta_of(e.series[e.partner], name);
    if (!first || !partner) continue;
    e.thetas.push_back({name, {std::abs(value - *first), std::abs(*first - *partner) * factor}});
  }
  return e;
}

}  // namespace caldera
