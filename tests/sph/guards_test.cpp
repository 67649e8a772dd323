#include "sph/guards.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace caldera::sph {
namespace {

Particles three() {
  Particles p;
  for (int i = 0; i < 3; ++i) p.add(0.01 * (i + 1), 0.01, 1.0, 1000.0, kSoil);
  p.add(-0.01, 0.01, 1.0, 1000.0, 1);  // a wall particle: never checked
  p.vx[3] = 1e9;
  return p;
}

const GuardLimits kLimits{.max_speed = 1.0,
                          .x_min = 0.0,
                          .x_max = 0.1,
                          .y_min = 0.0,
                          .y_max = 0.1,
                          .rho_min = 500.0,
                          .rho_max = 1500.0};

TEST(Guards, HealthyStatePasses) { EXPECT_FALSE(check_guards(three(), kLimits).has_value()); }

TEST(Guards, SoilMayGoDownTheTrapdoorsSlotButNotThroughTheBase) {
  GuardLimits lim = kLimits;
  lim.gap_x0 = 0.015;
  lim.gap_x1 = 0.025;
  lim.gap_floor = -0.02;
  Particles p = three();
  p.y[1] = -0.015;  // x = 0.02: over the slot, above its floor
  EXPECT_FALSE(check_guards(p, lim).has_value());
  p.y[1] = -0.021;  // through the trapdoor
  ASSERT_TRUE(check_guards(p, lim).has_value());
  EXPECT_EQ(check_guards(p, lim)->particle, 1u);
  p = three();
  p.y[0] = -0.001;  // x = 0.01: through the fixed base beside the slot
  const auto v = check_guards(p, lim);
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->check, "left the box");
  EXPECT_EQ(v->particle, 0u);
}

TEST(Guards, EachCheckNamesTheParticle) {
  struct Case {
    void (*spoil)(Particles&);
    const char* check;
  };
  const Case cases[] = {
      {[](Particles& p) { p.sxy[1] = std::nan(""); }, "non-finite state"},
      {[](Particles& p) { p.vy[1] = -2.0; }, "speed"},
      {[](Particles& p) { p.x[1] = -0.001; }, "left the box"},
      {[](Particles& p) { p.y[1] = 0.2; }, "left the box"},
      {[](Particles& p) { p.rho[1] = 400.0; }, "density"},
      {[](Particles& p) { p.rho[1] = 1600.0; }, "density"},
  };
  for (const Case& c : cases) {
    Particles p = three();
    c.spoil(p);
    const auto v = check_guards(p, kLimits);
    ASSERT_TRUE(v.has_value()) << c.check;
    EXPECT_EQ(v->check, c.check);
    EXPECT_EQ(v->particle, 1u);
    EXPECT_FALSE(v->detail.empty());
  }
}

}  // namespace
}  // namespace caldera::sph
