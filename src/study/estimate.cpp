#include "study/estimate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string_view>
#include <tuple>

#include "catalog/select.hpp"
#include "core/params.hpp"
#include "study/execute.hpp"

namespace caldera {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A parameter's value, or its declared default when the run's rows lack it; monostate for a
/// missing parameter with no plain default (a derived one), which equals only another such.
catalog::Value value_or_default(const std::map<std::string, catalog::Value>& params, const std::string& key) {
  if (const auto it = params.find(key); it != params.end()) return it->second;
  const ParamSpec* spec = find_parameter(key);
  return spec == nullptr ? catalog::Value{} : stored_default(*spec);
}

double metric_or_nan(catalog::Catalog& c, const std::string& id, const std::string& name) {
  catalog::Statement q = c.db().prepare("SELECT value FROM metrics WHERE run_id = ?1 AND name = ?2");
  q.bind(1, id).bind(2, name);
  return q.step() && !q.is_null(0) ? q.real(0) : kNaN;
}

/// k of a metric named snapshot_k.<name>; none for another metric.
std::optional<int> snapshot_index(const std::string& name) {
  constexpr std::string_view kPrefix = "snapshot_";
  const std::size_t dot = name.find('.');
  if (name.rfind(kPrefix, 0) != 0 || dot == std::string::npos || dot == kPrefix.size()) return std::nullopt;
  int k = 0;
  for (std::size_t i = kPrefix.size(); i < dot; ++i) {
    if (name[i] < '0' || name[i] > '9' || k > 100000) return std::nullopt;
    k = 10 * k + (name[i] - '0');
  }
  return k;
}

/// Whether a metric is one of the angles estimated by default: theta, theta_extent,
/// theta_velocity and their snapshot_k. forms.
bool default_measure(const std::string& name) {
  const std::size_t dot = name.rfind('.');
  const std::string base = dot == std::string::npos ? name : name.substr(dot + 1);
  return base == "theta" || base == "theta_extent" || base == "theta_velocity";
}

/// A run's load curve, and its metrics named in `names` (the default angles when `names` is
/// empty).
SeriesRun load_series_run(catalog::Catalog& c, const std::string& id, double value,
                          const std::vector<std::string>& names) {
  SeriesRun r;
  r.id = id;
  r.value = value;
  const double f0 = metric_or_nan(c, id, "F0");
  catalog::Statement q = c.db().prepare("SELECT delta, fy FROM load_curve WHERE run_id = ?1 ORDER BY sample");
  q.bind(1, id);
  while (q.step()) {
    r.delta.push_back(q.real(0));
    r.load.push_back(q.real(1) / f0);
  }
  catalog::Statement m = c.db().prepare(
      "SELECT name, value, unit FROM metrics WHERE run_id = ?1 AND value IS NOT NULL ORDER BY name");
  m.bind(1, id);
  while (m.step()) {
    const std::string name = m.text(0);
    const std::string unit = m.text(2);
    if (const auto k = snapshot_index(name); k && name.substr(name.find('.') + 1) == "delta")
      r.snapshot_delta.emplace(*k, m.real(1));
    // A snapshot's metric is asked for at a displacement, whichever index it has in this run.
    const auto same = [&](const std::string& n) {
      return n == name || (snapshot_index(n) && snapshot_index(name) &&
                           n.substr(n.find('.')) == name.substr(name.find('.')));
    };
    const bool wanted = names.empty() ? default_measure(name) : std::any_of(names.begin(), names.end(), same);
    if (!wanted) continue;
    r.metrics.push_back({name, unit, m.real(1)});
  }
  return r;
}

/// `run`'s metric `name` as `other` has it. A snapshot's metric is set beside the other run's
/// snapshot at the same displacement (to within 1 %: the snapshot is taken at the first step
/// that reaches it), not the one of the same index; without one there is none.
std::optional<double> metric_beside(const SeriesRun& run, const SeriesRun& other, const std::string& name) {
  std::string wanted = name;
  if (const auto k = snapshot_index(name)) {
    const auto at = run.snapshot_delta.find(*k);
    if (at == run.snapshot_delta.end()) return std::nullopt;
    std::optional<int> match;
    for (const auto& [j, d] : other.snapshot_delta) {
      if (std::abs(d - at->second) <= 0.01 * std::abs(at->second) &&
          (!match || std::abs(d - at->second) < std::abs(other.snapshot_delta.at(*match) - at->second)))
        match = j;
    }
    if (!match) return std::nullopt;
    wanted = "snapshot_" + std::to_string(*match) + name.substr(name.find('.'));
  }
  for (const SeriesRun::Metric& m : other.metrics)
    if (m.name == wanted) return m.value;
  return std::nullopt;
}

/// The value numbers compare by (NaN for text).
double as_number(const catalog::Value& v) {
  if (const double* d = std::get_if<double>(&v)) return *d;
  if (const std::int64_t* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  return kNaN;
}

}  // namespace

double curve_difference(const SeriesRun& near, const SeriesRun& far) {
  if (near.delta.empty() || far.delta.empty()) return kNaN;
  const double reach = std::min(near.delta.back(), far.delta.back());
  double sum = 0.0;
  std::size_t n = 0, j = 0;
  for (std::size_t k = 0; k < near.delta.size() && near.delta[k] <= reach; ++k) {
    const double d = near.delta[k];
    // The far curve at d, linearly, held at its first value before its first sample (as
    // numpy.interp does).
    while (j + 1 < far.delta.size() && far.delta[j + 1] < d) ++j;
    double value = far.load[j];
    if (d > far.delta[j] && j + 1 < far.delta.size()) {
      const double t = (d - far.delta[j]) / (far.delta[j + 1] - far.delta[j]);
      value = far.load[j] + t * (far.load[j + 1] - far.load[j]);
    }
    const double e = value - near.load[k];
    sum += e * e;
    ++n;
  }
  return n == 0 ? kNaN : std::sqrt(sum / static_cast<double>(n));
}

SeriesIndex::SeriesIndex(catalog::Catalog& c, const std::string& key) : key_(key) {
  // One pass over the done runs' parameters, in run order.
  catalog::Statement q = c.db().prepare(
      "SELECT p.run_id, p.key, p.value FROM parameters p JOIN runs r ON r.id = p.run_id "
      "WHERE r.status = 'done' ORDER BY p.run_id, p.key");
  std::string run;
  std::map<std::string, catalog::Value> params;
  const auto flush = [&] {
    if (run.empty()) return;
    const std::string sig = signature(params);
    signature_.emplace(run, sig);
    groups_[sig].push_back(run);
    value_.emplace(run, value_or_default(params, key_));
    params.clear();
  };
  while (q.step()) {
    if (q.text(0) != run) {
      flush();
      run = q.text(0);
    }
    const std::string k = q.text(1);
    const ParamSpec* spec = find_parameter(k);
    if (spec == nullptr || spec->physics) params.emplace(k, q.value(2));
  }
  flush();
}

std::string SeriesIndex::signature(const std::map<std::string, catalog::Value>& params) const {
  // Every declared physics parameter with a plain default, at its value or default, and every
  // other parameter the run's rows hold; sorted by key; `key_` left out. A value is written
  // with its type, so that 1 and 1.0 stay apart.
  std::map<std::string, catalog::Value> all = params;
  for (const ParamSpec& spec : declared_parameters()) {
    if (spec.physics && spec.fallback) all.emplace(spec.key, value_or_default(params, spec.key));
  }
  std::string sig;
  for (const auto& [k, v] : all) {
    if (k == key_) continue;
    sig += k + '=' + std::to_string(v.index()) + ':' + catalog::display(v) + '\n';
  }
  return sig;
}

std::vector<std::string> SeriesIndex::companions(const std::string& id) const {
  const auto it = signature_.find(id);
  if (it == signature_.end()) return {};
  const catalog::Value& mine = value_.at(id);
  std::vector<std::string> out;
  for (const std::string& other : groups_.at(it->second)) {
    if (other != id && value_.at(other) != mine) out.push_back(other);
  }
  return out;
}

double SeriesIndex::value(const std::string& id) const {
  const auto it = value_.find(id);
  const double* d = it == value_.end() ? nullptr : std::get_if<double>(&it->second);
  return d != nullptr ? *d : kNaN;
}

catalog::Value SeriesIndex::raw_value(const std::string& id) const {
  const auto it = value_.find(id);
  return it == value_.end() ? catalog::Value{} : it->second;
}

std::vector<std::string> companions(catalog::Catalog& c, const std::string& id, const std::string& key) {
  return SeriesIndex(c, key).companions(id);
}

const std::vector<LimitKey>& limit_keys() {
  static const std::vector<LimitKey> keys = {
      {"scene.dx", "dx -> 0", "finest", "m"},
      {"stages.lowering.speed", "a trapdoor lowered infinitely slowly", "slowest", "m/s"},
  };
  return keys;
}

std::optional<LimitEstimate> estimate_limit(catalog::Catalog& c, const std::string& key,
                                            const std::string& id, const std::vector<std::string>& names) {
  return estimate_limit(c, SeriesIndex(c, key), id, names);
}

std::vector<std::string> unknown_metrics(catalog::Catalog& c, const std::vector<std::string>& names) {
  std::vector<std::string> out;
  catalog::Statement q = c.db().prepare("SELECT 1 FROM metrics WHERE name = ?1 LIMIT 1");
  for (const std::string& name : names) {
    q.reset();
    q.bind(1, name);
    if (!q.step()) out.push_back(name);
  }
  return out;
}

std::optional<LimitEstimate> estimate_limit(catalog::Catalog& c, const SeriesIndex& index,
                                            const std::string& id, const std::vector<std::string>& names) {
  if (std::none_of(limit_keys().begin(), limit_keys().end(),
                   [&](const LimitKey& k) { return k.key == index.key(); }))
    return std::nullopt;
  const std::vector<std::string> others = index.companions(id);  // empty unless the run is done
  if (others.empty()) return std::nullopt;
  LimitEstimate e;
  e.id = id;
  e.key = index.key();
  e.value = index.value(id);
  // Both keys' values are positive reals (the input check's); a run catalogued otherwise has no
  // place in a series towards zero.
  if (!(e.value > 0.0)) return std::nullopt;
  e.series.push_back(load_series_run(c, id, e.value, names));
  for (const std::string& other : others) {
    if (index.value(other) > 0.0) e.series.push_back(load_series_run(c, other, index.value(other), names));
  }
  // Nearest the limit first, then by id. No companion shares this run's value, so only other
  // runs can share one; the first by id of those stays.
  std::sort(e.series.begin(), e.series.end(), [](const SeriesRun& a, const SeriesRun& b) {
    return std::tie(a.value, a.id) < std::tie(b.value, b.id);
  });
  e.series.erase(std::unique(e.series.begin(), e.series.end(),
                             [](const SeriesRun& a, const SeriesRun& b) { return a.value == b.value; }),
                 e.series.end());
  if (e.series.size() < 2) return std::nullopt;
  // The partner: the value nearest to twice run 1's (in ratio; the smaller of two as near).
  const double v1 = e.series[0].value;  // run 1's value of the key
  for (std::size_t k = 2; k < e.series.size(); ++k) {
    if (std::abs(std::log(e.series[k].value / (2.0 * v1))) <
        std::abs(std::log(e.series[e.partner].value / (2.0 * v1))))
      e.partner = k;
  }
  const double factor = 1.0 / (e.series[e.partner].value / v1 - 1.0);
  const std::size_t self = static_cast<std::size_t>(
      std::find_if(e.series.begin(), e.series.end(), [&](const SeriesRun& r) { return r.id == id; }) -
      e.series.begin());
  const SeriesRun& run = e.series[self];
  e.load.vs_first = self == 0 ? 0.0 : curve_difference(e.series[0], run);
  e.load.first_error = curve_difference(e.series[0], e.series[e.partner]) * factor;
  const auto metric_of = [&](const SeriesRun& r, const std::string& name) {
    return metric_beside(run, r, name);
  };
  for (const SeriesRun::Metric& m : run.metrics) {
    // The runs hold every snapshot's form of a named snapshot metric, to meet the others' at one
    // displacement; the estimate is of the names asked for.
    if (!names.empty() && std::find(names.begin(), names.end(), m.name) == names.end()) continue;
    const std::optional<double> first = metric_of(e.series[0], m.name),
                                partner = metric_of(e.series[e.partner], m.name);
    if (!first || !partner) continue;
    e.metrics.push_back({m.name, m.unit, {std::abs(m.value - *first), std::abs(*first - *partner) * factor}});
  }
  return e;
}

const std::vector<std::pair<std::string, std::string>>& shortcut_keys() {
  static const std::vector<std::pair<std::string, std::string>> keys = {
      {"scene.symmetry", "the full box"},
      {"numerics.cfl", "the smallest CFL coefficient"},
      {"stages.lowering.speed", "the slowest trapdoor"},
      {"material.E", "the stiffest E"},
  };
  return keys;
}

std::optional<ShortcutEstimate> estimate_shortcut(catalog::Catalog& c, const SeriesIndex& index,
                                                  const std::string& id,
                                                  const std::vector<std::string>& names) {
  const std::string& key = index.key();
  // Whether a value is nearer the reference than b: the full box; the smaller CFL coefficient or
  // speed; the larger E.
  const auto nearer = [&key](const catalog::Value& a, const catalog::Value& b) {
    if (key == "scene.symmetry") {
      const auto* sa = std::get_if<std::string>(&a);
      const auto* sb = std::get_if<std::string>(&b);
      return sa != nullptr && *sa == "full" && (sb == nullptr || *sb != "full");
    }
    const double x = as_number(a), y = as_number(b);
    if (std::isnan(x)) return false;
    if (std::isnan(y)) return true;
    return key == "material.E" ? x > y : x < y;
  };
  if (std::none_of(shortcut_keys().begin(), shortcut_keys().end(),
                   [&](const auto& k) { return k.first == key; }))
    return std::nullopt;
  const std::vector<std::string> others = index.companions(id);  // by id; empty unless the run is done
  std::optional<std::string> reference;
  for (const std::string& other : others) {
    if (!reference || nearer(index.raw_value(other), index.raw_value(*reference))) reference = other;
  }
  const catalog::Value mine = index.raw_value(id);
  if (!reference || !nearer(index.raw_value(*reference), mine)) return std::nullopt;
  ShortcutEstimate e;
  e.id = id;
  e.key = key;
  e.value = mine;
  e.reference = *reference;
  e.reference_value = index.raw_value(*reference);
  const SeriesRun run = load_series_run(c, id, kNaN, names);
  const SeriesRun ref = load_series_run(c, *reference, kNaN, names);
  e.load = curve_difference(ref, run);
  for (const SeriesRun::Metric& m : run.metrics) {
    if (!names.empty() && std::find(names.begin(), names.end(), m.name) == names.end()) continue;
    if (const std::optional<double> r = metric_beside(run, ref, m.name))
      e.metrics.push_back({m.name, m.unit, std::abs(m.value - *r)});
  }
  return e;
}

}  // namespace caldera
