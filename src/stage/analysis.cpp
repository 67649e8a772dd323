#include "stage/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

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

namespace {

/// The line x = a + b y through `members`; `left` says which side, for the sign of the angle.
BandFit fit_line(const sph::Particles& p, const std::vector<std::size_t>& members, bool left) {
  BandFit f;
  f.count = members.size();
  if (members.empty()) return f;
  // Sums in the fixed order of `members` (sorted by strain, then id), so the fit is bitwise
  // reproducible whatever the particles' storage order.
  double my = 0.0, mx = 0.0;
  for (const std::size_t i : members) {
    my += p.y[i];
    mx += p.x[i];
  }
  const double n = static_cast<double>(members.size());
  my /= n;
  mx /= n;
  double syy = 0.0, sxy = 0.0;
  for (const std::size_t i : members) {
    syy += (p.y[i] - my) * (p.y[i] - my);
    sxy += (p.y[i] - my) * (p.x[i] - mx);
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

void add_band_metrics(Metrics& metrics, const ShearBands& bands, const std::string& prefix) {
  metrics.add(prefix + "theta_left", bands.left.angle, "degrees");
  metrics.add(prefix + "theta_right", bands.right.angle, "degrees");
  metrics.add(prefix + "theta", bands.theta(), "degrees");
  metrics.add(prefix + "theta_extent_left", bands.extent_left.angle, "degrees");
  metrics.add(prefix + "theta_extent_right", bands.extent_right.angle, "degrees");
  metrics.add(prefix + "theta_extent", bands.theta_extent(), "degrees");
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
  const ShearBands bands = run_shear_bands(ctx, eps);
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

ShearBands run_shear_bands(const RunContext& ctx, const std::vector<double>& eps_s) {
  ShearBands bands = measure_shear_bands(ctx.sim.particles(), eps_s, ctx.scene.centre(),
                                         static_cast<std::size_t>(ctx.params.integer("analysis.theta_count")),
                                         ctx.params.real("analysis.extent_fraction"), 0.0);
  if (ctx.scene.half) {
    bands.right = bands.left;
    bands.extent_right = bands.extent_left;
  }
  return bands;
}

}  // namespace caldera::stage
