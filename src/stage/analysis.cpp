#include "stage/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <utility>

#include "core/error.hpp"

namespace caldera::stage {

std::vector<double> shear_strain(const sph::Particles& p) {
  std::vector<double> eps(p.n_soil);
  for (std::size_t i = 0; i < p.n_soil; ++i) {
    const double mean = (p.exx[i] + p.eyy[i]) / 3.0;
    const double dxx = p.exx[i] - mean, dyy = p.eyy[i] - mean, dzz = -mean;
    const double ee = dxx * dxx + dyy * dyy + dzz * dzz + 2.0 * p.exy[i] * p.exy[i];
    eps[i] = std::sqrt(2.0 / 3.0 * ee);
  }
  return eps;
}

std::vector<double> xy_shear_strain(const sph::Particles& p) {
  std::vector<double> eps(p.n_soil);
  for (std::size_t i = 0; i < p.n_soil; ++i) eps[i] = std::abs(p.exy[i]);
  return eps;
}

namespace {

/// The least-squares line x = a + b y through the points (x[k], y[k]); `left` says which side,
/// for the sign of the angle. Sums run in the points' order, so the fit is bitwise reproducible
/// for points given in a fixed order.
BandFit fit_points(const std::vector<double>& x, const std::vector<double>& y, bool left) {
  BandFit f;
  f.count = x.size();
  // A line needs two points: through one, or none, the band has no angle.
  if (x.size() < 2) {
    f.angle = f.a = f.b = std::numeric_limits<double>::quiet_NaN();
    return f;
  }
  double my = 0.0, mx = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    my += y[k];
    mx += x[k];
  }
  const double n = static_cast<double>(x.size());
  my /= n;
  mx /= n;
  double syy = 0.0, sxy = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    syy += (y[k] - my) * (y[k] - my);
    sxy += (y[k] - my) * (x[k] - mx);
  }
  const double deg = 180.0 / std::numbers::pi;
  if (syy <= 1e-24 * std::max(1.0, my * my)) {
    f.angle = 90.0;
    f.a = mx;
    return f;
  }
  f.b = sxy / syy;
  f.a = mx - f.b * my;
  // Leaning over the trapdoor: going up, x moves toward the centre line (b > 0 on the left).
  const double lean = left ? f.b : -f.b;
  f.angle = std::copysign(std::atan(std::abs(f.b)) * deg, lean);
  return f;
}

/// The line through the particles `members`, taken in their order (sorted by strain, then id).
BandFit fit_line(const sph::Particles& p, const std::vector<std::size_t>& members, bool left) {
  std::vector<double> x, y;
  x.reserve(members.size());
  y.reserve(members.size());
  for (const std::size_t i : members) {
    x.push_back(p.x[i]);
    y.push_back(p.y[i]);
  }
  return fit_points(x, y, left);
}

}  // namespace

ShearBands measure_shear_bands(const sph::Particles& p, const std::vector<double>& eps_s, double centre,
                               std::size_t count, double extent_fraction, double base) {
  ShearBands bands;
  for (const bool left : {true, false}) {
    std::vector<std::size_t> side;
    for (std::size_t i = 0; i < p.n_soil; ++i) {
      if ((p.x[i] < centre) == left && p.y[i] >= base) side.push_back(i);
    }
    std::sort(side.begin(), side.end(), [&](std::size_t a, std::size_t b) {
      if (eps_s[a] != eps_s[b]) return eps_s[a] > eps_s[b];
      return p.id[a] < p.id[b];
    });
    std::vector<std::size_t> top(side.begin(), side.begin() + std::min(count, side.size()));
    std::vector<std::size_t> extent;
    if (!side.empty()) {
      const double threshold = extent_fraction * eps_s[side.front()];
      for (const std::size_t i : side) {
        if (eps_s[i] <= threshold) break;
        extent.push_back(i);
      }
    }
    (left ? bands.left : bands.right) = fit_line(p, top, left);
    (left ? bands.extent_left : bands.extent_right) = fit_line(p, extent, left);
  }
  return bands;
}

BandFit velocity_band(const sph::Particles& p, double centre, double door_speed, double dx, double base,
                      bool left) {
  BandFit none;
  none.angle = std::numeric_limits<double>::quiet_NaN();
  if (!(door_speed > 0.0) || !(dx > 0.0)) return none;
  // The side's soil above the base, row by row (rows dx apart in the current positions), each
  // row from the side wall inwards: farthest from the centre line first, ties by id.
  std::vector<std::pair<long, std::size_t>> side;  // (row, particle)
  for (std::size_t i = 0; i < p.n_soil; ++i) {
    if ((p.x[i] < centre) == left && p.y[i] >= base)
      side.emplace_back(static_cast<long>(std::floor((p.y[i] - base) / dx)), i);
  }
  std::sort(side.begin(), side.end(), [&](const auto& a, const auto& b) {
    if (a.first != b.first) return a.first < b.first;
    const double da = std::abs(p.x[a.second] - centre), db = std::abs(p.x[b.second] - centre);
    if (da != db) return da > db;
    return p.id[a.second] < p.id[b.second];
  });
  const double half = 0.5 * door_speed;
  std::vector<double> x, y;
  for (std::size_t k = 0; k < side.size();) {
    std::size_t end = k;
    while (end < side.size() && side[end].first == side[k].first) ++end;
    // The first neighbours in the row, going in, whose downward speeds straddle half the
    // trapdoor's; a row whose outermost particle already moves that fast has no band in it.
    if (-p.vy[side[k].second] < half) {
      for (std::size_t j = k; j + 1 < end; ++j) {
        const std::size_t a = side[j].second, b = side[j + 1].second;
        const double sa = -p.vy[a], sb = -p.vy[b];
        if (sa < half && sb >= half) {
          const double t = (half - sa) / (sb - sa);
          x.push_back(p.x[a] + t * (p.x[b] - p.x[a]));
          y.push_back(p.y[a] + t * (p.y[b] - p.y[a]));
          break;
        }
      }
    }
    k = end;
  }
  if (x.size() < 2) return none;
  return fit_points(x, y, left);
}

void add_band_metrics(Metrics& metrics, const ShearBands& bands, const std::string& prefix) {
  metrics.add(prefix + "theta_left", bands.left.angle, "degrees");
  metrics.add(prefix + "theta_right", bands.right.angle, "degrees");
  metrics.add(prefix + "theta", bands.theta(), "degrees");
  metrics.add(prefix + "theta_extent_left", bands.extent_left.angle, "degrees");
  metrics.add(prefix + "theta_extent_right", bands.extent_right.angle, "degrees");
  metrics.add(prefix + "theta_extent", bands.theta_extent(), "degrees");
  metrics.add(prefix + "theta_velocity_left", bands.velocity_left.angle, "degrees");
  metrics.add(prefix + "theta_velocity_right", bands.velocity_right.angle, "degrees");
  metrics.add(prefix + "theta_velocity", bands.theta_velocity(), "degrees");
}

LoadCurveSummary summarise_load_curve(const LoadCurve& curve, double ramp) {
  LoadCurveSummary s;
  bool any = false;
  for (const LoadSample& sample : curve.samples) {
    if (sample.delta < ramp) continue;
    if (!any || sample.fy < s.fy_min) {
      s.fy_min = sample.fy;
      s.delta_at_fy_min = sample.delta;
    }
    any = true;
  }
  if (!any) {
    throw RunError("analysis: the load curve has no sample after the ramp (delta >= " + std::to_string(ramp) +
                   " m); lower stages.lowering.record_every or stages.lowering.ramp");
  }
  s.fy_final = curve.samples.back().fy;
  return s;
}

void Analysis::run(RunContext& ctx) {
  const double ramp = lowering_ramp(ctx.params);
  const LoadCurveSummary s = summarise_load_curve(ctx.curve, ramp);
  const double f0 = ctx.metrics.at("F0");
  ctx.metrics.add("Fy_min", s.fy_min, "N/m");
  ctx.metrics.add("delta_at_Fy_min", s.delta_at_fy_min, "m");
  ctx.metrics.add("Fy_final", s.fy_final, "N/m");
  ctx.metrics.add("Fy_min_ratio", s.fy_min / f0);
  ctx.metrics.add("Fy_final_ratio", s.fy_final / f0);
  const sph::Particles& p = ctx.sim.particles();
  const std::vector<double> eps = shear_strain(p);
  // The lowering caps its ramp at delta_max, and its last step comes after the ramp has ended:
  // the final state is that of the trapdoor moving at the lowering's speed.
  const ShearBands bands = run_shear_bands(ctx, eps, ctx.params.real("stages.lowering.speed"));
  add_band_metrics(ctx.metrics, bands, "");
  // The elastoplastic regime number of Eq. 4, Lambda_ep = G delta / (rho g H^2 tan phi0), at the
  // final displacement, and the displacement where it reaches 3: below it elastic strains
  // matter (the paper's Section 5.5), so that is where a softened E changes the answer.
  const ParamSet& prm = ctx.params;
  const double tan_phi = std::tan(prm.real("material.phi0") * std::numbers::pi / 180.0);
  const double weight = prm.real("material.rho") * prm.real("scene.g") * prm.real("scene.H") * prm.real("scene.H");
  if (tan_phi > 0.0 && weight > 0.0) {
    const double G = prm.real("material.E") / (2.0 * (1.0 + prm.real("material.nu")));
    ctx.metrics.add("lambda_ep", G * ctx.curve.samples.back().delta / (weight * tan_phi));
    ctx.metrics.add("delta_lambda_ep_3", 3.0 * weight * tan_phi / G, "m");
  }
  // The scale of the artificial viscosity's stress against the soil's weight at depth H:
  // Monaghan's term (Eq. A.9) grows with alpha, the sound speed sqrt(E / rho) and the speed at
  // which neighbours close, which the trapdoor's speed V sets. Runs with one number carry about
  // one viscous stress whatever their E and V; in the theta-psi box the extent fit follows it
  // (README, "The stiffness").
  const double gh = prm.real("scene.g") * prm.real("scene.H");
  if (gh > 0.0) {
    const double sound = std::sqrt(prm.real("material.E") / prm.real("material.rho"));
    ctx.metrics.add("viscous_number",
                    prm.real("numerics.alpha_visc") * sound * prm.real("stages.lowering.speed") / gh);
  }
  if (!ctx.scene.half) {
    // Whether a half box (scene.symmetry = "half") would have given this run's answer: it
    // assumes a solution symmetric about the centre line.
    const auto columns = static_cast<std::size_t>(std::lround(ctx.scene.L / ctx.scene.dx));
    ctx.metrics.add("asymmetry", mirror_asymmetry(p, eps, columns));
    ctx.metrics.add("asymmetry_theta", std::abs(bands.left.angle - bands.right.angle), "degrees");
  }
}

double mirror_asymmetry(const sph::Particles& p, const std::vector<double>& eps_s, std::size_t columns) {
  const std::size_t n = p.n_soil;
  std::vector<std::size_t> index_of(n, n);
  for (std::size_t i = 0; i < n; ++i) {
    if (p.id[i] < n) index_of[p.id[i]] = i;
  }
  double diff = 0.0, norm = 0.0;
  for (std::size_t id = 0; id < n; ++id) {
    const std::size_t row = id / columns, col = id % columns;
    const std::size_t partner = row * columns + (columns - 1 - col);
    const std::size_t a = index_of[id], b = partner < n ? index_of[partner] : n;
    if (a == n || b == n) return std::numeric_limits<double>::quiet_NaN();  // not such a lattice
    const double d = eps_s[a] - eps_s[b];
    diff += d * d;
    norm += eps_s[a] * eps_s[a];
  }
  return norm > 0.0 ? std::sqrt(diff / norm) : std::numeric_limits<double>::quiet_NaN();
}

ShearBands all_shear_bands(const sph::Particles& p, const std::vector<double>& eps_s, const BandSettings& s) {
  ShearBands bands = measure_shear_bands(p, eps_s, s.centre, s.count, s.extent_fraction, 0.0);
  bands.velocity_left = velocity_band(p, s.centre, s.door_speed, s.dx, 0.0, true);
  bands.velocity_right =
      s.half ? bands.velocity_left : velocity_band(p, s.centre, s.door_speed, s.dx, 0.0, false);
  if (s.half) {
    bands.right = bands.left;
    bands.extent_right = bands.extent_left;
  }
  return bands;
}

BandSettings run_band_settings(const ParamSet& params, double door_speed) {
  BandSettings s;
  s.centre = 0.5 * params.real("scene.L");
  s.count = static_cast<std::size_t>(params.integer("analysis.theta_count"));
  s.extent_fraction = params.real("analysis.extent_fraction");
  s.dx = params.real("scene.dx");
  s.door_speed = door_speed;
  s.half = params.text("scene.symmetry") == "half";
  return s;
}

ShearBands run_shear_bands(const RunContext& ctx, const std::vector<double>& eps_s, double door_speed) {
  BandSettings s = run_band_settings(ctx.params, door_speed);
  s.centre = ctx.scene.centre();
  s.half = ctx.scene.half;
  return all_shear_bands(ctx.sim.particles(), eps_s, s);
}

}  // namespace caldera::stage
