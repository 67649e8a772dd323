// The analysis of a lowered trapdoor: the shear strain measure, the theta fits on particles
// placed along known lines, and the load-curve metrics.

#include "stage/analysis.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.hpp"

namespace caldera::stage {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(ShearStrain, SimpleShearAndUniaxialStrain) {
  sph::Particles p;
  p.add(0.0, 0.0, 1.0, 1.0, sph::kSoil);
  p.add(1.0, 0.0, 1.0, 1.0, sph::kSoil);
  p.add(2.0, 0.0, 1.0, 1.0, sph::kSoil);
  p.exy[0] = 0.05;             // simple shear, gamma = 0.1: eps_s = gamma / sqrt(3)
  p.eyy[1] = -0.03;            // confined compression: e = (0.01, -0.02, 0.01), eps_s = sqrt(2/3 * 6e-4)
  p.exx[2] = p.eyy[2] = 0.02;  // in-plane dilation still has the deviator (x, x, -2x)/3
  const std::vector<double> e = shear_strain(p);
  EXPECT_NEAR(e[0], 0.1 / std::sqrt(3.0), 1e-15);
  EXPECT_NEAR(e[1], std::sqrt(2.0 / 3.0 * 6e-4), 1e-15);
  EXPECT_NEAR(e[2], std::sqrt(2.0 / 3.0 * (2.0 * 0.02 * 0.02 / 9.0 + 0.04 * 0.04 / 9.0)), 1e-15);
}

TEST(ShearStrain, TheXyComponentIgnoresStretchAlongTheAxes) {
  sph::Particles p;
  p.add(0.0, 0.0, 1.0, 1.0, sph::kSoil);
  p.add(1.0, 0.0, 1.0, 1.0, sph::kSoil);
  p.add(2.0, 0.0, 1.0, 1.0, 1);  // a wall particle
  p.exy[0] = -0.05;              // simple shear either way round
  p.exx[1] = -0.06;              // shortening across and stretching up, as on the centre line
  p.eyy[1] = 0.15;
  const std::vector<double> xy = xy_shear_strain(p), es = shear_strain(p);
  ASSERT_EQ(xy.size(), 2u);  // soil only
  EXPECT_EQ(xy[0], 0.05);
  EXPECT_EQ(xy[1], 0.0);
  EXPECT_GT(es[1], 0.1);  // which eps_s counts as strongly sheared
}

/// Soil particles along x = x0 + b y on each side of the centre 0.5 (high strain), plus a cloud of
/// low-strain particles that the top-20 fit must ignore.
sph::Particles two_bands(double theta_left_deg, double theta_right_deg, std::vector<double>& eps) {
  sph::Particles p;
  const double bl = std::tan(theta_left_deg * kDeg);    // left: leaning over means x grows with y
  const double br = -std::tan(theta_right_deg * kDeg);  // right: x shrinks with y
  for (int k = 0; k < 30; ++k) {
    const double y = 0.01 * k;
    p.add(0.25 + bl * y, y, 1.0, 1.0, sph::kSoil);
    eps.push_back(1.0 + 0.01 * k);
    p.add(0.75 + br * y, y, 1.0, 1.0, sph::kSoil);
    eps.push_back(1.0 + 0.01 * k);
  }
  for (int k = 0; k < 40; ++k) {
    p.add(0.02 * k + 0.01, 0.13 + 0.001 * k, 1.0, 1.0, sph::kSoil);
    eps.push_back(0.1);
  }
  return p;
}

TEST(ShearBands, TopFitRecoversTheAnglesOfBothSides) {
  std::vector<double> eps;
  const sph::Particles p = two_bands(25.0, 35.0, eps);
  const ShearBands b = measure_shear_bands(p, eps, 0.5, 20, 0.25);
  EXPECT_NEAR(b.left.angle, 25.0, 1e-9);
  EXPECT_NEAR(b.right.angle, 35.0, 1e-9);
  EXPECT_NEAR(b.theta(), 30.0, 1e-9);
  EXPECT_EQ(b.left.count, 20u);
  EXPECT_EQ(b.right.count, 20u);
  // The extent threshold is 0.25 of each side's largest (1.29): it takes every band particle and
  // none of the cloud (0.1).
  EXPECT_EQ(b.extent_left.count, 30u);
  EXPECT_NEAR(b.extent_left.angle, 25.0, 1e-9);
  EXPECT_NEAR(b.extent_right.angle, 35.0, 1e-9);
}

TEST(ShearBands, SoilInTheTrapdoorsSlotDoesNotCount) {
  std::vector<double> eps;
  sph::Particles p = two_bands(25.0, 35.0, eps);
  // Soil that followed the trapdoor below the base, sheared hardest along the slot walls.
  for (int k = 1; k <= 10; ++k) {
    p.add(0.25, -0.002 * k, 1.0, 1.0, sph::kSoil);
    eps.push_back(10.0);
  }
  const ShearBands b = measure_shear_bands(p, eps, 0.5, 20, 0.25, 0.0);
  EXPECT_NEAR(b.left.angle, 25.0, 1e-9);
  EXPECT_EQ(b.extent_left.count, 30u);
}

TEST(ShearBands, LeaningAwayFromTheTrapdoorIsNegative) {
  std::vector<double> eps;
  const sph::Particles p = two_bands(-15.0, -5.0, eps);
  const ShearBands b = measure_shear_bands(p, eps, 0.5, 20, 0.25);
  EXPECT_NEAR(b.left.angle, -15.0, 1e-9);
  EXPECT_NEAR(b.right.angle, -5.0, 1e-9);
}

TEST(ShearBands, ALowExtentThresholdTakesInTheCloud) {
  std::vector<double> eps;
  const sph::Particles p = two_bands(25.0, 35.0, eps);
  const ShearBands b = measure_shear_bands(p, eps, 0.5, 20, 0.05);
  EXPECT_EQ(b.extent_left.count + b.extent_right.count, 100u);
  EXPECT_GT(std::abs(b.extent_left.angle - 25.0), 1.0);
}

TEST(ShearBands, DoNotDependOnStorageOrder) {
  std::vector<double> eps;
  sph::Particles p = two_bands(20.0, 20.0, eps);
  for (std::size_t i = 0; i < p.size(); ++i) p.id[i] = static_cast<std::uint32_t>(i);
  // Equal strains everywhere: the top 20 are chosen by id, so a permutation changes nothing.
  std::fill(eps.begin(), eps.end(), 1.0);
  const ShearBands a = measure_shear_bands(p, eps, 0.5, 20, 0.25);
  std::vector<std::uint32_t> order(p.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<std::uint32_t>(order.size() - 1 - i);
  p.permute(order);
  std::vector<double> eps2(eps.rbegin(), eps.rend());
  const ShearBands b = measure_shear_bands(p, eps2, 0.5, 20, 0.25);
  EXPECT_EQ(a.left.angle, b.left.angle);
  EXPECT_EQ(a.right.angle, b.right.angle);
}

TEST(ShearBands, AHorizontalRowIsNinetyDegrees) {
  sph::Particles p;
  std::vector<double> eps;
  for (int k = 0; k < 10; ++k) {
    p.add(0.04 * k, 0.1, 1.0, 1.0, sph::kSoil);
    eps.push_back(1.0);
  }
  const ShearBands b = measure_shear_bands(p, eps, 0.5, 20, 0.25);
  EXPECT_EQ(b.left.angle, 90.0);
  EXPECT_EQ(b.right.count, 0u);
  EXPECT_TRUE(std::isnan(b.right.angle));  // no particle on that side: no line
}

TEST(ShearBands, OneParticleAboveTheThresholdGivesNoAngle) {
  std::vector<double> eps;
  const sph::Particles p = two_bands(25.0, 35.0, eps);
  // 0.999 of each side's largest: only the most strained particle of each band is above it.
  const ShearBands b = measure_shear_bands(p, eps, 0.5, 20, 0.999);
  EXPECT_EQ(b.extent_left.count, 1u);
  EXPECT_TRUE(std::isnan(b.extent_left.angle));
  EXPECT_TRUE(std::isnan(b.extent_right.angle));
  EXPECT_NEAR(b.left.angle, 25.0, 1e-9);  // the top-20 fit is untouched
}

/// A lattice (spacing 0.01, rows half a spacing off the base as the trapdoor scene lays them) of
/// soil over 0 <= x < 1, 0 < y < 0.3, centre line x = 0.5, moving
/// down at `speed` inside two lines from (0.3, 0) and (0.7, 0) that lean over the centre at the
/// given angles, at rest outside them, and in between over a linear ramp 0.05 wide (horizontally)
/// that is half way at each line.
sph::Particles sliding_block(double theta_left_deg, double theta_right_deg, double speed) {
  sph::Particles p;
  const double bl = std::tan(theta_left_deg * kDeg), br = std::tan(theta_right_deg * kDeg);
  for (int j = 0; j < 30; ++j) {
    for (int i = 0; i < 100; ++i) {
      const double x = 0.01 * i, y = 0.01 * (j + 0.5);
      const double inward = x < 0.5 ? x - (0.3 + bl * y) : (0.7 - br * y) - x;  // from the line, inwards
      const double share = std::clamp(0.5 + inward / 0.05, 0.0, 1.0);
      p.add(x, y, 1.0, 1.0, sph::kSoil);
      p.vy.back() = -speed * share;
    }
  }
  for (std::size_t i = 0; i < p.size(); ++i) p.id[i] = static_cast<std::uint32_t>(i);
  return p;
}

TEST(KinematicBand, FindsWhereTheSoilMovesAtHalfTheTrapdoorsSpeed) {
  const sph::Particles p = sliding_block(20.0, 30.0, 0.05);
  const BandFit left = velocity_band(p, 0.5, 0.05, 0.01, 0.0, true);
  const BandFit right = velocity_band(p, 0.5, 0.05, 0.01, 0.0, false);
  EXPECT_NEAR(left.angle, 20.0, 1e-9);
  EXPECT_NEAR(right.angle, 30.0, 1e-9);
  EXPECT_NEAR(left.a, 0.3, 1e-12);  // x = a + b y passes through the trapdoor's edge
  EXPECT_NEAR(right.a, 0.7, 1e-12);
  EXPECT_EQ(left.count, 30u);  // one point per row
  // Another trapdoor speed is another contour: half of 0.08 is 0.8 of the block's 0.05, reached
  // 0.015 inside the line.
  EXPECT_NEAR(velocity_band(p, 0.5, 0.08, 0.01, 0.0, true).a, 0.3 + 0.015, 1e-12);
}

TEST(KinematicBand, LeaningAwayIsNegativeAndTheBaseCuts) {
  const sph::Particles p = sliding_block(-10.0, 15.0, 0.05);
  EXPECT_NEAR(velocity_band(p, 0.5, 0.05, 0.01, 0.0, true).angle, -10.0, 1e-9);
  const BandFit above = velocity_band(p, 0.5, 0.05, 0.01, 0.1, false);
  EXPECT_EQ(above.count, 20u);  // the rows at y = 0.105 ... 0.295
  EXPECT_NEAR(above.angle, 15.0, 1e-9);
}

TEST(KinematicBand, InterpolatesInYTooOnATiltedLattice) {
  // Rows tilted by 0.2 % (0.002 m over 1 m; less than a row's spacing across the band): the
  // speed is linear along a row, so each point is still exactly on the line.
  sph::Particles p = sliding_block(20.0, 30.0, 0.05);
  const double bl = std::tan(20.0 * kDeg);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.y[i] += 0.002 * p.x[i];
    const double inward = p.x[i] < 0.5 ? p.x[i] - (0.3 + bl * p.y[i]) : 1.0;
    if (p.x[i] < 0.5) p.vy[i] = -0.05 * std::clamp(0.5 + inward / 0.05, 0.0, 1.0);
  }
  const BandFit left = velocity_band(p, 0.5, 0.05, 0.01, 0.0, true);
  EXPECT_NEAR(left.angle, 20.0, 1e-9);
  EXPECT_NEAR(left.a, 0.3, 1e-12);
}

TEST(KinematicBand, TakesTheFirstJumpFromTheSideWall) {
  sph::Particles p = sliding_block(20.0, 20.0, 0.05);
  // A patch of soil near the left wall moving at the trapdoor's speed: its outer edge (half
  // way between x = 0.09 and 0.10) comes first going in, so every row's point is there.
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.x[i] > 0.095 && p.x[i] < 0.145) p.vy[i] = -0.05;
  }
  const BandFit first = velocity_band(p, 0.5, 0.05, 0.01, 0.0, true);
  EXPECT_NEAR(first.a, 0.095, 1e-12);
  EXPECT_NEAR(first.angle, 0.0, 1e-9);  // a vertical line
  // Soil against the wall moving that fast: the row's outermost particle is already past half
  // the speed, so no row gives a point.
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.x[i] < 0.015) p.vy[i] = -0.05;
  }
  EXPECT_TRUE(std::isnan(velocity_band(p, 0.5, 0.05, 0.01, 0.0, true).angle));
}

TEST(KinematicBand, NoBandIsNaN) {
  sph::Particles p = sliding_block(20.0, 20.0, 0.05);
  EXPECT_TRUE(std::isnan(velocity_band(p, 0.5, 0.0, 0.01, 0.0, true).angle));    // the trapdoor at rest
  EXPECT_TRUE(std::isnan(velocity_band(p, 0.5, 0.05, 0.0, 0.0, true).angle));    // no row spacing
  EXPECT_TRUE(std::isnan(velocity_band(p, 0.5, 0.05, 0.01, 0.29, true).angle));  // one row: one point
  // All the soil moving with the trapdoor: every row's outermost particle is past half its speed.
  std::fill(p.vy.begin(), p.vy.end(), -0.05);
  EXPECT_TRUE(std::isnan(velocity_band(p, 0.5, 0.05, 0.01, 0.0, true).angle));
  // All of it at rest: no row straddles half the speed.
  std::fill(p.vy.begin(), p.vy.end(), 0.0);
  EXPECT_EQ(velocity_band(p, 0.5, 0.05, 0.01, 0.0, false).count, 0u);
}

TEST(KinematicBand, DoesNotDependOnStorageOrder) {
  sph::Particles p = sliding_block(12.0, 17.0, 0.05);
  for (std::size_t i = 0; i < p.size(); ++i) p.y[i] += 1e-4 * std::sin(0.37 * static_cast<double>(i));
  const BandFit a = velocity_band(p, 0.5, 0.05, 0.01, 0.0, true);
  std::vector<std::uint32_t> order(p.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<std::uint32_t>(order.size() - 1 - i);
  p.permute(order);
  const BandFit b = velocity_band(p, 0.5, 0.05, 0.01, 0.0, true);
  EXPECT_EQ(a.angle, b.angle);
  EXPECT_EQ(a.count, b.count);
}

LoadCurve curve_of(const std::vector<std::pair<double, double>>& points) {
  LoadCurve c;
  for (const auto& [d, f] : points) c.samples.push_back({.delta = d, .fy = f});
  return c;
}

TEST(LoadCurve, MinimumAfterTheRampAndFinalValue) {
  const LoadCurve c = curve_of({{0.0005, 50.0}, {0.001, 80.0}, {0.002, 60.0}, {0.003, 70.0}, {0.004, 75.0}});
  const LoadCurveSummary s = summarise_load_curve(c, 0.001);
  EXPECT_EQ(s.fy_min, 60.0);  // 50 lies inside the ramp
  EXPECT_EQ(s.delta_at_fy_min, 0.002);
  EXPECT_EQ(s.fy_final, 75.0);
}

TEST(LoadCurve, NoSampleAfterTheRampIsAnError) {
  const LoadCurve c = curve_of({{0.0005, 50.0}});
  EXPECT_THROW(summarise_load_curve(c, 0.001), RunError);
}

}  // namespace
}  // namespace caldera::stage
