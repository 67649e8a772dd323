#include "study/measure.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "stage/stage.hpp"

namespace caldera {

const char* strain_measure_name(StrainMeasure m) { return kStrainMeasureNames[static_cast<std::size_t>(m)]; }

StrainMeasure strain_measure(std::string_view name) {
  std::string names;
  for (std::size_t k = 0; k < kStrainMeasureNames.size(); ++k) {
    if (name == kStrainMeasureNames[k]) return static_cast<StrainMeasure>(k);
    names += (k == 0 ? "" : " or ") + std::string(kStrainMeasureNames[k]);
  }
  throw InputError("--strain: expected " + names + ", got '" + std::string(name) + "'");
}

std::vector<int> chosen_snapshots(const std::vector<io::SnapshotHeader>& headers,
                                  const SnapshotChoice& choice) {
  std::vector<int> out;
  if (headers.empty()) return out;
  switch (choice.kind) {
    case SnapshotChoice::Kind::all:
      for (const io::SnapshotHeader& h : headers) out.push_back(h.index);
      break;
    case SnapshotChoice::Kind::last:
      out.push_back(headers.back().index);
      break;
    case SnapshotChoice::Kind::nearest: {
      const io::SnapshotHeader* best = &headers.front();
      for (const io::SnapshotHeader& h : headers) {
        if (std::abs(h.delta - choice.delta) < std::abs(best->delta - choice.delta)) best = &h;
      }
      out.push_back(best->index);
      break;
    }
  }
  return out;
}

Measured measure_results(const std::string& path, const MeasureSettings& settings,
                         const SnapshotChoice& choice) {
  if (settings.theta_count && *settings.theta_count < 2)
    throw InputError("--theta-count: expected at least 2 particles a side, got " +
                     std::to_string(*settings.theta_count));
  if (settings.extent_fraction && !(*settings.extent_fraction > 0.0 && *settings.extent_fraction < 1.0))
    throw InputError("--extent-fraction: expected a share between 0 and 1 (both excluded), got " +
                     format_value(*settings.extent_fraction));
  ParamSet params;
  const ParamOrigin origin{path, 0};
  for (auto& [key, value] : io::read_parameters(path)) params.set(key, std::move(value), origin);
  if (params.text("scene.type") != "trapdoor")
    throw InputError(path + ": scene.type is '" + params.text("scene.type") +
                     "': only a trapdoor has shear bands to fit");

  Measured out;
  out.settings = stage::run_band_settings(params, 0.0);
  if (settings.theta_count) out.settings.count = static_cast<std::size_t>(*settings.theta_count);
  if (settings.extent_fraction) out.settings.extent_fraction = *settings.extent_fraction;
  out.strain = settings.strain;
  const bool lowered = params.boolean("stages.lowering.enabled");
  const double speed = params.real("stages.lowering.speed");
  const double ramp =
      lowered ? std::min(stage::lowering_ramp(params), params.real("stages.lowering.delta_max")) : 0.0;
  const std::vector<io::SnapshotRead> chosen =
      choice.kind == SnapshotChoice::Kind::all
          ? io::read_snapshots(path)
          : io::read_snapshots(path, chosen_snapshots(io::read_snapshot_headers(path), choice));
  for (const io::SnapshotRead& r : chosen) {
    SnapshotBands s;
    s.index = r.header.index;
    s.delta = r.header.delta;
    s.door_speed = r.header.delta >= ramp ? speed : std::numeric_limits<double>::quiet_NaN();
    for (const io::NamedValue& a : r.header.attributes) {
      if (a.name == "door_speed") s.door_speed = a.value;
    }
    stage::BandSettings here = out.settings;
    here.door_speed = s.door_speed;
    const std::vector<double> strain = settings.strain == StrainMeasure::xy
                                           ? stage::xy_shear_strain(r.particles)
                                           : stage::shear_strain(r.particles);
    s.bands = stage::all_shear_bands(r.particles, strain, here);
    out.snapshots.push_back(std::move(s));
  }
  return out;
}

}  // namespace caldera
