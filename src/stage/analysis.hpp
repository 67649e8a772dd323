#pragma once
// Analysis of a lowered trapdoor (PHYSICS.md, "Stages" 3): the load-curve metrics and the
// shear-band angle theta, measured as in Mullet, Segall & Favero Neto 2023 (Fig. 2, Fig. 5).

#include <cstddef>
#include <vector>

#include "scene/scene.hpp"
#include "sph/particles.hpp"
#include "stage/stage.hpp"

namespace caldera::stage {

/// Equivalent deviatoric strain eps_s = sqrt(2/3 e:e), e = dev(eps), of each soil particle's
/// accumulated total strain (ezz = 0 in plane strain). Index i is particle i.
std::vector<double> shear_strain(const sph::Particles& p);

/// |eps_xy|, the shear component of each soil particle's accumulated total strain in the box's
/// axes. The paper fits its bands to a "shear strain" it does not define; this is the other
/// reading of it, beside eps_s. Unlike eps_s it is zero where the soil only stretches and
/// shortens along x and y, as on the trapdoor's centre line, where exy vanishes by symmetry.
std::vector<double> xy_shear_strain(const sph::Particles& p);

/// A least-squares line x = a + b y through a set of particles on one side of the trapdoor.
struct BandFit {
  /// atan|b| in degrees, positive when the band leans over the trapdoor; 90 for points on one
  /// horizontal line, NaN for fewer than two points
  double angle = 0.0;
  double a = 0.0, b = 0.0;
  std::size_t count = 0;  ///< particles in the fit
};

struct ShearBands {
  BandFit left, right;                ///< top-`count` fits
  BandFit extent_left, extent_right;  ///< fits through every particle above the extent threshold
  BandFit velocity_left, velocity_right;  ///< the kinematic bands (velocity_band)
  double theta() const { return 0.5 * (left.angle + right.angle); }
  double theta_extent() const { return 0.5 * (extent_left.angle + extent_right.angle); }
  double theta_velocity() const { return 0.5 * (velocity_left.angle + velocity_right.angle); }
};

/// Fits the shear bands on both sides of the trapdoor's centre line x = `centre`: through the
/// `count` soil particles of largest eps_s on each side (ties broken by particle id, so the
/// choice does not depend on storage order), and through every soil particle on that side whose
/// eps_s exceeds `extent_fraction` times that side's largest. Only particles at or above `base`
/// count: below the base (y = 0) soil has followed the trapdoor into its slot, where it shears
/// along the slot walls, not in the band. A side whose chosen particles all sit at one height has
/// a horizontal band: its angle is +90 degrees.
ShearBands measure_shear_bands(const sph::Particles& p, const std::vector<double>& eps_s, double centre,
                               std::size_t count, double extent_fraction, double base = 0.0);

/// The kinematic band on one side of the centre line x = `centre` (`left` or right): where the
/// soil's speed changes from the outer soil's rest to the trapdoor's `door_speed`. The soil
/// above `base` is cut into rows `dx` apart, by current position. In each row, going in from
/// the side wall (farthest from the centre line first, ties by id), the first pair of
/// neighbours whose downward speeds straddle door_speed / 2 gives one point, interpolated
/// linearly between them. The band is the least-squares line through the points.
///
/// It measures where the velocity jumps, as the kinematic argument for theta = psi has it (a
/// block sliding down past its dilating band), not where the accumulated strain is largest.
/// A wide, lopsided jump can put the largest strain on its inner side.
///
/// A row gives no point when its outermost particle already moves at door_speed / 2, or when
/// no pair in it straddles that speed (in the trapdoor runs, rows above the point where the
/// two bands meet). The trapdoor scene lays its rows half a spacing off the base, in the middle
/// of these rows. Soil that has moved down by more than half a spacing sits near a row's edge,
/// so a row can hold particles of two lattice rows; it still gives one point. The angle is NaN
/// with fewer than two points, or when door_speed or dx is not positive.
BandFit velocity_band(const sph::Particles& p, double centre, double door_speed, double dx, double base,
                      bool left);

/// How far a full box's solution is from mirror symmetry about its centre line: the RMS over
/// soil particles of eps_s(p) - eps_s(p'), p' being the particle that started at p's mirror
/// position, over the RMS of eps_s. The soil must have been built on a lattice of `columns`
/// columns, row by row (ids j * columns + i), as build_trapdoor does. 0 for a symmetric
/// solution; NaN when no particle has strained.
double mirror_asymmetry(const sph::Particles& p, const std::vector<double>& eps_s, std::size_t columns);

/// What a run's shear bands are measured with.
struct BandSettings {
  double centre = 0.0;            ///< the trapdoor's centre line x = centre
  std::size_t count = 20;         ///< analysis.theta_count
  double extent_fraction = 0.25;  ///< analysis.extent_fraction
  double dx = 0.0;                ///< scene.dx: the kinematic band's rows
  double door_speed = 0.0;        ///< the trapdoor's speed (the kinematic band's reference)
  bool half = false;              ///< a half box: the right bands mirror the left ones
};

/// The settings a run with `params` measures its bands with, the trapdoor moving at
/// `door_speed`: centre L/2, scene.dx, analysis.theta_count and analysis.extent_fraction, a
/// half box where scene.symmetry = "half".
BandSettings run_band_settings(const ParamSet& params, double door_speed);

/// The shear bands (measure_shear_bands) and kinematic bands (velocity_band) of `p`, from the
/// soil above the base y = 0. A half box has only the left bands; the right ones are their
/// mirror image, so theta is the left band's angle.
ShearBands all_shear_bands(const sph::Particles& p, const std::vector<double>& eps_s, const BandSettings& s);

/// The run's shear bands (analysis.theta_count, analysis.extent_fraction) about the scene's
/// centre line, from the soil above the base, and its kinematic bands with the trapdoor moving
/// at `door_speed`. A half box (scene.symmetry = "half") has only the left band; the right one is
/// its mirror image, so theta is the left band's angle.
ShearBands run_shear_bands(const RunContext& ctx, const std::vector<double>& eps_s, double door_speed);

/// Adds theta_left, theta_right, theta, theta_extent_left, theta_extent_right, theta_extent,
/// theta_velocity_left, theta_velocity_right and theta_velocity (degrees) to `metrics`, each name
/// prefixed by `prefix`.
void add_band_metrics(Metrics& metrics, const ShearBands& bands, const std::string& prefix);

/// The load-curve metrics over the samples recorded after the ramp (delta >= ramp): Fy_min,
/// delta_at_Fy_min, Fy_final and, with F0, Fy_min_ratio and Fy_final_ratio.
struct LoadCurveSummary {
  double fy_min = 0.0, delta_at_fy_min = 0.0, fy_final = 0.0;
};
LoadCurveSummary summarise_load_curve(const LoadCurve& curve, double ramp);

/// The analysis stage: load-curve metrics and theta of the final state. Needs the lowering
/// stage's curve in the context.
class Analysis final : public Stage {
 public:
  std::string_view name() const override { return "analysis"; }
  void run(RunContext& ctx) override;
};

}  // namespace caldera::stage
