// The dummy particles' stress (Eq. A.13): the soil's, Shepard-averaged, plus the weight of the
// soil between, which makes a dummy above the soil's free surface tensile; with
// numerics.boundary_tension = false its normal stresses are capped at zero, and nothing else
// changes.

#include "sph/boundary.hpp"

#include <gtest/gtest.h>

#include "scene/trapdoor.hpp"
#include "sph/operators.hpp"

namespace caldera::sph {
namespace {

constexpr double kDx = 0.004, kH = 0.006, kHeight = 0.04, kRho = 1800.0, kG = 9.81;

/// A half box (its mirror wall rises above the soil) with the soil at the geostatic stress of
/// K = 0.5, its boundary particles extrapolated with or without tension.
Particles extrapolated(bool tension) {
  scene::TrapdoorGeometry g{.L = 0.064,
                            .H = kHeight,
                            .B = 0.024,
                            .dx = kDx,
                            .h = kH,
                            .rho = kRho,
                            .slot_depth = 0.004,
                            .half = true};
  scene::Scene s = scene::build_trapdoor(g);
  Particles& p = s.particles;
  for (std::size_t i = 0; i < p.n_soil; ++i) {
    const double syy = -kRho * kG * (kHeight - p.y[i]);
    p.set_stress(i, {0.5 * syy, syy, 0.5 * syy, 0.0});
  }
  const WendlandC2 kernel(kH);
  NeighbourList nl;
  NeighbourSearch search;
  search.build(p, kernel, 1, nl);
  Numerics num{.h = kH, .dt = 1e-6, .young = 1e7, .boundary_tension = tension, .threads = 1, .gy = -kG};
  StepFields f;
  ops::particle_quantities(p, num, f);
  extrapolate_boundary(p, nl, s.bodies, kernel, num, f);
  return p;
}

TEST(BoundaryStress, DummiesAboveTheSurfaceAreTensileUnlessCapped) {
  const Particles with = extrapolated(true), without = extrapolated(false);
  ASSERT_EQ(with.size(), without.size());
  int above = 0, compressive = 0;
  for (std::size_t b = with.n_soil; b < with.size(); ++b) {
    EXPECT_LE(without.sxx[b], 0.0) << b;
    EXPECT_LE(without.syy[b], 0.0) << b;
    EXPECT_LE(without.szz[b], 0.0) << b;
    EXPECT_EQ(without.sxy[b], with.sxy[b]) << b;
    if (with.y[b] > kHeight && with.syy[b] > 0.0) ++above;  // the mirror's particles over the soil
    if (with.syy[b] < 0.0) {
      EXPECT_EQ(without.syy[b], with.syy[b]) << b;  // where it is compressive, nothing changes
      ++compressive;
    }
  }
  EXPECT_GT(above, 0) << "no tensile dummy above the surface: the test sees nothing";
  EXPECT_GT(compressive, 20);  // the dummies within reach of the soil, below its surface
}

}  // namespace
}  // namespace caldera::sph
