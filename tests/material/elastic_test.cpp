#include "material/elastic.hpp"

#include <gtest/gtest.h>

namespace caldera::material {
namespace {

TEST(Elastic, ModuliFromYoungAndPoisson) {
  const ElasticModuli m = ElasticModuli::from_young_poisson(1e7, 0.25);
  EXPECT_DOUBLE_EQ(m.K, 1e7 / 1.5);
  EXPECT_DOUBLE_EQ(m.G, 4e6);
}

// Plane strain, uniaxial compression: d eps_yy only. sigma_xx/sigma_yy = nu/(1 - nu) and
// sigma_zz = sigma_xx.
TEST(Elastic, ConfinedCompressionGivesTheElasticK0) {
  const double nu = 0.3;
  const Elastic e(1e7, nu);
  const Sym3 s = e.update({}, {0.0, -1e-4, 0.0, 0.0}, {});
  EXPECT_NEAR(s.xx / s.yy, nu / (1.0 - nu), 1e-14);
  EXPECT_NEAR(s.zz, s.xx, 1e-9);
  EXPECT_NEAR(s.yy, -1e-4 * 1e7 * (1 - nu) / ((1 + nu) * (1 - 2 * nu)), 1e-6);
  EXPECT_EQ(s.xy, 0.0);
}

TEST(Elastic, ShearAndEnergy) {
  const Elastic e(1e7, 0.3);
  const double G = e.moduli().G;
  const Sym3 s = e.update({}, {0.0, 0.0, 0.0, 1e-4}, {});
  EXPECT_DOUBLE_EQ(s.xy, 2.0 * G * 1e-4);
  // w = s:s/(4G) = 2 sxy^2 / (4G) = (1/2) sigma:eps with eps_xy counted twice.
  EXPECT_NEAR(e.moduli().energy_density(s), 0.5 * 2.0 * s.xy * 1e-4, 1e-12);
  EXPECT_TRUE(e.state_variables().empty());
}

}  // namespace
}  // namespace caldera::material
