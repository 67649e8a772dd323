// A contact that opens in tension (scene.contact = "separating", sph::Body::separates): a dummy
// particle that would pull the soil towards its body drops out of the step, so that the body
// feels no pull and the soil no grip; where the soil presses on the body nothing changes, to
// the bit, and a half box's mirror, which stands for the other half of the soil, stays bonded.

#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "scene/trapdoor.hpp"
#include "sph/boundary.hpp"
#include "sph/operators.hpp"

namespace caldera::sph {
namespace {

constexpr double kDx = 0.004, kH = 0.006, kHeight = 0.04, kRho = 1800.0, kG = 9.81;

struct Box {
  scene::Scene scene;
  NeighbourList nl;
  StepFields f;
};

/// A box of soil at a uniform isotropic stress `s` (tension positive) plus the geostatic
/// weight when `weight`, its boundary extrapolated and the boundary forces computed.
Box forces(double s, bool weight, bool separating, bool half = false) {
  scene::TrapdoorGeometry g{.L = 0.064,
                            .H = kHeight,
                            .B = 0.024,
                            .dx = kDx,
                            .h = kH,
                            .rho = kRho,
                            .separating = separating,
                            .slot_depth = 0.004,
                            .half = half};
  Box box{scene::build_trapdoor(g), {}, {}};
  Particles& p = box.scene.particles;
  for (std::size_t i = 0; i < p.n_soil; ++i) {
    const double syy = s - (weight ? kRho * kG * (kHeight - p.y[i]) : 0.0);
    p.set_stress(i, {s + 0.5 * (syy - s), syy, s + 0.5 * (syy - s), 0.0});
  }
  const WendlandC2 kernel(kH);
  NeighbourSearch search;
  search.build(p, kernel, 1, box.nl);
  Numerics num{.h = kH, .dt = 1e-6, .young = 1e7, .threads = 1, .gy = -kG};
  ops::particle_quantities(p, num, box.f);
  extrapolate_boundary(p, box.nl, box.scene.bodies, kernel, num, box.f);
  ops::boundary_forces(p, box.nl, box.scene.bodies, num, box.f);
  return box;
}

std::size_t opened(const Box& box) {
  std::size_t n = 0;
  const Particles& p = box.scene.particles;
  for (std::size_t b = p.n_soil; b < p.size(); ++b) n += box.f.records[b].mass == 0.0 ? 1 : 0;
  return n;
}

TEST(Contact, ASoilInTensionPullsABondedTrapdoorButNotASeparatingOne) {
  const double s = 2000.0;  // 2 kPa of tension, against rho g H = 0.71 kPa
  const Box bonded = forces(s, false, false), open = forces(s, false, true);
  const std::size_t trapdoor = bonded.scene.trapdoor;
  // The bonded trapdoor is pulled up into the soil: F_y < 0.
  EXPECT_GT(bonded.scene.bodies[trapdoor].fy, 0.0);
  EXPECT_EQ(opened(bonded), 0u);
  // Every dummy particle the soil reaches would pull: every one within reach drops out, and no
  // body feels a force.
  EXPECT_GT(opened(open), 50u);
  for (const Body& body : open.scene.bodies) {
    EXPECT_EQ(body.fx, 0.0) << body.name;
    EXPECT_EQ(body.fy, 0.0) << body.name;
  }
  // The soil's sweep then sees no dummy particle: its accelerations are those of the soil
  // alone, which differ from the bonded soil's next to the walls.
  Box a = open, b = bonded;
  const Particles& p = a.scene.particles;
  Numerics num{.h = kH, .dt = 1e-6, .young = 1e7, .threads = 1, .gy = -kG};
  ops::soil_rates(p, a.nl, num, a.f);
  ops::soil_rates(b.scene.particles, b.nl, num, b.f);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < p.n_soil; ++i) differ += a.f.ay[i] != b.f.ay[i] ? 1 : 0;
  EXPECT_GT(differ, 20u);
}

TEST(Contact, WhereTheSoilPressesOnTheBodiesNothingChanges) {
  const Box bonded = forces(0.0, true, false), open = forces(0.0, true, true);
  EXPECT_EQ(opened(open), 0u);
  for (std::size_t k = 0; k < bonded.scene.bodies.size(); ++k) {
    EXPECT_EQ(std::memcmp(&bonded.scene.bodies[k].fx, &open.scene.bodies[k].fx, sizeof(double)), 0) << k;
    EXPECT_EQ(std::memcmp(&bonded.scene.bodies[k].fy, &open.scene.bodies[k].fy, sizeof(double)), 0) << k;
  }
  EXPECT_LT(bonded.scene.bodies[bonded.scene.trapdoor].fy, 0.0);  // pressed down
}

TEST(Contact, AHalfBoxsMirrorStaysBonded) {
  const Box half = forces(2000.0, false, true, /*half=*/true);
  const Particles& p = half.scene.particles;
  std::size_t mirror = 0, mirror_open = 0, other_open = 0;
  for (std::size_t b = p.n_soil; b < p.size(); ++b) {
    const bool is_mirror = half.scene.bodies[p.body[b]].name.find("mirror") != std::string::npos;
    const bool is_open = half.f.records[b].mass == 0.0;
    mirror += is_mirror ? 1 : 0;
    mirror_open += is_mirror && is_open ? 1 : 0;
    other_open += !is_mirror && is_open ? 1 : 0;
  }
  EXPECT_GT(mirror, 0u);
  EXPECT_EQ(mirror_open, 0u);
  EXPECT_GT(other_open, 20u);
  for (const Body& body : half.scene.bodies) {
    const bool has_normal = body.nx != 0.0 || body.ny != 0.0;
    EXPECT_EQ(body.separates, has_normal && body.name.find("mirror") == std::string::npos) << body.name;
  }
}

}  // namespace
}  // namespace caldera::sph
