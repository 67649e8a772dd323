// The analysis of a lowered trapdoor: the shear strain measure, the theta fits on particles
// placed along known lines, and the load-curve metrics.

#include "stage/analysis.hpp"

#include <gtest/gtest.h>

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
