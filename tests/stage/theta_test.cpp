// theta tracks psi (Mullet, Segall & Favero Neto 2023, Fig. 5A): on a coarse, shallow box
// (H = 0.1 m, B = 0.2 m, dx = 4 mm, 25 particles deep) of associative sand, phi = psi = 10 and 30
// degrees, the top-20 shear-band angle lies within 5 degrees of psi. The box is twice as wide as
// deep so that the two bands, leaning over the trapdoor at psi, do not meet below the surface
// (Eq. 36: they would where H/B = 1/(2 tan psi), 0.87 for psi = 30 degrees). It is measured at
// delta = 0.05 H, the displacement of the paper's Fig. 4 (1 cm at H = 0.2 m).

#include <gtest/gtest.h>

#include "study/runner.hpp"

namespace caldera {
namespace {

stage::Metrics lower_associative(double psi) {
  Study s;
  s.name = "theta";
  s.path = "(test)";
  const ParamOrigin o{"test", 0};
  ParamSet& p = s.params;
  p.set("scene.L", 0.4, o);
  p.set("scene.H", 0.1, o);
  p.set("scene.B", 0.2, o);
  p.set("scene.dx", 0.004, o);
  p.set("material.model", std::string("drucker-prager"), o);
  p.set("material.E", 1e6, o);
  p.set("material.phi0", psi, o);
  p.set("material.psi0", psi, o);
  p.set("stages.lowering.speed", 0.05, o);
  p.set("stages.lowering.delta_max", 0.005, o);
  return run_study(s, {}).metrics;
}

void expect_theta_near_psi(double psi) {
  const stage::Metrics m = lower_associative(psi);
  EXPECT_NEAR(m.at("theta_left"), psi, 5.0);
  EXPECT_NEAR(m.at("theta_right"), psi, 5.0);
  // The box and the loading are symmetric; the sums are not taken in mirrored order, so the two
  // sides may differ by rounding that the flow amplifies, but not by much.
  EXPECT_NEAR(m.at("theta_left"), m.at("theta_right"), 1.0);
}

TEST(Theta, TracksPsiAt10Degrees) { expect_theta_near_psi(10.0); }
TEST(Theta, TracksPsiAt30Degrees) { expect_theta_near_psi(30.0); }

}  // namespace
}  // namespace caldera
