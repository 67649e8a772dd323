#pragma once
// A run's own estimate of its error against a limit that no run can reach, from the catalogue.
// Two limits are estimated: dx -> 0 (the discretisation), along scene.dx, and a trapdoor
// lowered infinitely slowly (the quasi-static load), along stages.lowering.speed. The done runs
// that are the same physics but for the key form the run's series. Each run's error is bounded
// by the triangle inequality as
//
//   e_k = |X_k - X_1| + |X_1 - X_p| / (v_p / v_1 - 1)
//
// for a measure X (the F/F0 curve, as an RMS over delta, or a scalar metric such as a theta):
// its measured difference from the series' run 1 nearest the limit (the finest, or the
// slowest), plus that run's own error by Richardson's extrapolation with order 1 against a
// partner p, the run whose value v of the key is nearest to twice run 1's.
//
// Why order 1 in dx and not the order the runs would give: in the speed-accuracy charts the
// F/F0 curves of two neighbouring resolutions differ by about 1 % however close they are (2
// against 2.5 mm: 0.63 %; 4 against 5 mm: 1.24 %), so an order fitted to the runs of a series is
// ruled by that floor and comes out near zero, which would make every estimate many times the
// measured differences. The charts' regression against their finest run gives 1.24-1.36;
// order 1 overestimates the error of a method converging that fast, and the partner at 2 dx
// keeps the extrapolation's factor near 1. README, "The speed-accuracy chart".
//
// Why order 1 in the speed: in the critical-state box the two triples of speeds that reach 5 and
// 10 cm/s give the load an order of 1.7 and 1.3 in the speed, so order 1 gives the slowest run
// the larger error; below 2.5 cm/s the load's steps are within what the particles' start moves
// it. README, "The trapdoor's speed".

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "catalog/catalog.hpp"

namespace caldera {

/// One done run of a series.
struct SeriesRun {
  std::string id;
  double value = 0.0;               ///< the run's value of the series' key
  std::vector<double> delta, load;  ///< the load curve, load = F_y / F0
  /// A catalogued metric of the run.
  struct Metric {
    std::string name, unit;
    double value = 0.0;
  };
  /// The run's metrics that the estimate measures (estimate_limit's `names`), by name.
  std::vector<Metric> metrics;
  /// snapshot_k.delta of each snapshot k, for setting a snapshot's metrics beside those of
  /// another run's snapshot at the same displacement (the snapshots are not physics, so runs
  /// of a series may have other ones).
  std::map<int, double> snapshot_delta;
};

/// The estimate for one measure of one run.
struct MeasureEstimate {
  double vs_first = 0.0;     ///< |X_k - X_1| (0 for run 1, the finest or the slowest)
  double first_error = 0.0;  ///< run 1's own, |X_1 - X_p| / (v_p / v_1 - 1)
  double error() const { return vs_first + first_error; }
};

/// The RMS over the samples of `near` (the run nearer the limit, or the reference; up to the
/// smaller of the two runs' largest delta) of the difference between `far`'s F/F0, interpolated
/// linearly, and `near`'s. The speed-accuracy chart's F/F0 error (analysis/speed_accuracy.py),
/// the same arithmetic.
double curve_difference(const SeriesRun& near, const SeriesRun& far);

/// A run's series along a key and its estimates.
struct LimitEstimate {
  std::string id, key;
  double value = 0.0;             ///< the run's value of the key
  std::vector<SeriesRun> series;  ///< done runs, nearest the limit first, this run among them
  std::size_t partner = 1;        ///< the series' index of run 1's partner
  MeasureEstimate load;           ///< the F/F0 curve (RMS over delta)
  /// A metric's estimate, in the metric's unit.
  struct Metric {
    std::string name, unit;
    MeasureEstimate estimate;
  };
  /// Each measured metric of the run that run 1 and the partner have too, by name.
  std::vector<Metric> metrics;
};

/// The catalogue's done runs grouped by their physics parameters but one key, read in one pass
/// over the parameters: two runs are in one group when every other physics parameter is equal,
/// a parameter missing from a run's rows (catalogued before it existed) taken at its declared
/// default. A `caldera estimate` over many runs builds it once.
class SeriesIndex {
 public:
  SeriesIndex(catalog::Catalog& catalog, const std::string& key);
  /// The done runs in `id`'s group with another value of the key (`id` excluded; empty when
  /// `id` is not a done run).
  std::vector<std::string> companions(const std::string& id) const;
  /// The run's value of the key (NaN when it is not a real or the run is not a done one).
  double value(const std::string& id) const;
  /// The run's value of the key as catalogued (empty when the run is not a done one).
  catalog::Value raw_value(const std::string& id) const;
  const std::string& key() const { return key_; }

 private:
  std::string signature(const std::map<std::string, catalog::Value>& params) const;
  std::string key_;
  std::map<std::string, std::string> signature_;                ///< run -> its group's signature
  std::map<std::string, std::vector<std::string>> groups_;      ///< signature -> runs, by id
  std::map<std::string, catalog::Value> value_;                 ///< run -> its value of the key
};

/// The done runs catalogued with the same physics parameters as `id` except `key`
/// (SeriesIndex). `id` itself is not among them.
std::vector<std::string> companions(catalog::Catalog& catalog, const std::string& id, const std::string& key);

/// A key estimate_limit extrapolates along, towards zero.
struct LimitKey {
  std::string key;    ///< the parameter
  std::string limit;  ///< what its limit is, as text
  std::string run1;   ///< what run 1 of a series is: the finest, the slowest
  std::string unit;   ///< the parameter's unit
};

/// The keys estimate_limit extrapolates along: scene.dx and stages.lowering.speed.
const std::vector<LimitKey>& limit_keys();

/// The estimate for a done run along index.key() (one of limit_keys()'s), or nothing when the run
/// is not done or has no companion along the key. Of other runs at one value (catalogued by
/// different builds) the first by id counts. Besides the F/F0 curve it measures the metrics
/// named in `names`, or, with `names` empty, theta, theta_extent, theta_velocity and their
/// snapshot_k. forms. The second form builds the index itself.
std::optional<LimitEstimate> estimate_limit(catalog::Catalog& catalog, const SeriesIndex& index,
                                            const std::string& id,
                                            const std::vector<std::string>& names = {});
std::optional<LimitEstimate> estimate_limit(catalog::Catalog& catalog, const std::string& key,
                                            const std::string& id,
                                            const std::vector<std::string>& names = {});

/// What a shortcut costs one run, measured: the difference between the run and its reference,
/// the done run the same but for the shortcut's key, at the value the shortcut departs from
/// (the full box for the half, the smallest CFL coefficient or trapdoor speed, the stiffest E).
/// It is the error the shortcut made at this point of the parameters, not a bound: a sweep's
/// other runs carry it only where they have a reference of their own.
struct ShortcutEstimate {
  std::string id, key;
  catalog::Value value, reference_value;
  std::string reference;  ///< the reference run's id
  double load = 0.0;      ///< the F/F0 curve's difference (RMS over delta, curve_difference)
  struct Metric {
    std::string name, unit;
    double difference = 0.0;  ///< |X - X_reference|
  };
  /// Each measured metric the reference has too (a snapshot's at the same displacement).
  std::vector<Metric> metrics;
};

/// The keys a shortcut estimate is made for, with the reference each takes, as text (for
/// `caldera show` and the command line's list of keys): scene.symmetry, numerics.cfl, stages.lowering.speed,
/// material.E.
const std::vector<std::pair<std::string, std::string>>& shortcut_keys();

/// The shortcut estimate of a done run along index.key() (one of shortcut_keys()), or nothing
/// when the run is not done, is itself at the reference value, or has no reference run. Of
/// several reference runs (catalogued by different builds) the first by id counts. `names` as
/// for estimate_limit.
std::optional<ShortcutEstimate> estimate_shortcut(catalog::Catalog& catalog, const SeriesIndex& index,
                                                  const std::string& id,
                                                  const std::vector<std::string>& names = {});

/// The names in `names` that no run of the catalogue has as a metric, in their order.
std::vector<std::string> unknown_metrics(catalog::Catalog& catalog, const std::vector<std::string>& names);

}  // namespace caldera
