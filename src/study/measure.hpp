#pragma once
// Measuring a run's shear bands again from its results file, with other settings than the run
// had: another analysis.theta_count or analysis.extent_fraction, or another strain to rank the
// particles by, without running it again. The snapshots keep every particle's position,
// velocity and accumulated strain, which is all the fits read (stage/analysis.hpp), so with the
// run's own settings the angles come out as the run recorded them, bit for bit. Nothing is
// written: not the results file, not the catalogue.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/results.hpp"
#include "stage/analysis.hpp"

namespace caldera {

/// The strain the top and extent fits rank particles by. A run always fits eps_s; the other is
/// for asking how much of theta is that choice (stage::xy_shear_strain).
enum class StrainMeasure {
  equivalent,  ///< eps_s = sqrt(2/3 e:e), the run's own (stage::shear_strain)
  xy,          ///< |eps_xy| (stage::xy_shear_strain)
};

/// Each StrainMeasure's name, in the enum's order: what `caldera measure --strain` takes.
inline constexpr std::array<const char*, 2> kStrainMeasureNames = {"equivalent", "xy"};

/// The name of `m` in kStrainMeasureNames.
const char* strain_measure_name(StrainMeasure m);

/// The measure kStrainMeasureNames names `name`; throws InputError naming --strain and the names
/// it takes for any other.
StrainMeasure strain_measure(std::string_view name);

/// Settings that replace the run's own; unset ones keep the run's.
struct MeasureSettings {
  std::optional<std::int64_t> theta_count;
  std::optional<double> extent_fraction;
  StrainMeasure strain = StrainMeasure::equivalent;
};

struct SnapshotBands {
  int index = 0;
  double delta = 0.0;
  /// The trapdoor's speed in the snapshot's step: as the results file records it, or for a
  /// file older than that record the lowering's speed once past the ramp, and NaN within it
  /// (the kinematic bands are then NaN).
  double door_speed = 0.0;
  stage::ShearBands bands;
};

struct Measured {
  stage::BandSettings settings;  ///< door_speed aside, what every snapshot was measured with
  StrainMeasure strain = StrainMeasure::equivalent;
  std::vector<SnapshotBands> snapshots;
};

/// Which of a results file's snapshots measure_results measures.
struct SnapshotChoice {
  enum class Kind {
    all,      ///< every snapshot
    last,     ///< the last one written (the run's end, for a run that finished)
    nearest,  ///< the one nearest `delta`; of two as near, the earlier
  };
  Kind kind = Kind::all;
  double delta = 0.0;  ///< for Kind::nearest: the trapdoor's displacement (m), not NaN
};

/// The indices of the snapshots `choice` picks from `headers` (in the order written).
std::vector<int> chosen_snapshots(const std::vector<io::SnapshotHeader>& headers,
                                  const SnapshotChoice& choice);

/// The snapshots of the results file at `path` that `choice` picks, measured with the run's
/// settings but those `settings` replace; the others' particles are not read. Throws
/// InputError for a file that is not a caldera results file, or a setting out of its declared
/// range (naming the option), and RunError for a damaged file.
Measured measure_results(const std::string& path, const MeasureSettings& settings,
                         const SnapshotChoice& choice = {});

}  // namespace caldera
