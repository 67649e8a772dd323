#include "material/factory.hpp"

#include <gtest/gtest.h>

#include "material/drucker_prager.hpp"

namespace caldera::material {
namespace {

ParamSet dp_params() {
  ParamSet p;
  const ParamOrigin o{"test", 0};
  p.set("material.model", std::string("drucker-prager"), o);
  p.set("material.phi0", 49.0, o);
  p.set("material.phir", 15.0, o);
  p.set("material.psi0", 30.0, o);
  p.set("material.softening", true, o);
  return p;
}

TEST(MaterialFactory, BuildsEachModel) {
  EXPECT_EQ(make_material(ParamSet{})->name(), "elastic");
  const auto dp = make_material(dp_params());
  EXPECT_EQ(dp->name(), "drucker-prager");
  EXPECT_EQ(dp->state_variables().size(), static_cast<std::size_t>(DruckerPrager::kCount));
}

// eta_c = ell / h (Eq. 35): ell = 0.6 mm at h = 1.5 x 4 mm gives the paper's eta_c = 0.1.
TEST(MaterialFactory, EllSetsEtaCThroughTheSmoothingLength) {
  ParamSet p = dp_params();
  p.set("material.ell", 0.0006, {"test", 0});
  const auto m = make_material(p);
  const auto& dp = dynamic_cast<const DruckerPrager&>(*m);
  EXPECT_NEAR(dp.friction(0.1), 15.0 + 34.0 * std::exp(-1.0), 1e-12);
  p.set("scene.dx", 0.002, {"test", 0});  // h = 3 mm: eta_c = 0.2
  const auto finer = make_material(p);
  EXPECT_NEAR(dynamic_cast<const DruckerPrager&>(*finer).friction(0.2), 15.0 + 34.0 * std::exp(-1.0), 1e-12);
}

// material.dilatancy_cutoff reaches the model: sheared past it, a constant psi drops to 0;
// without the key it never does.
TEST(MaterialFactory, DilatancyCutOffReachesTheModel) {
  for (const bool cut : {false, true}) {
    ParamSet p = dp_params();
    p.set("material.softening", false, {"test", 0});
    if (cut) p.set("material.dilatancy_cutoff", 1e-4, {"test", 0});
    const auto m = make_material(p);
    std::vector<double> state = m->initial_state();
    Sym3 s{-0.5e4, -1e4, -0.5e4, 0.0};
    for (int k = 0; k < 100; ++k) s = m->update(s, {0.0, 0.0, 0.0, 2e-5}, state);
    EXPECT_EQ(state[DruckerPrager::kPsi], cut ? 0.0 : 30.0) << (cut ? "with" : "without") << " the cut-off";
  }
}

TEST(MaterialFactory, ResidualFrictionDefaultsToPeak) {
  ParamSet p;
  p.set("material.model", std::string("drucker-prager"), {"test", 0});
  p.set("material.phi0", 25.0, {"test", 0});
  p.set("material.softening", true, {"test", 0});
  const auto m = make_material(p);
  EXPECT_EQ(dynamic_cast<const DruckerPrager&>(*m).friction(10.0), 25.0);
}

}  // namespace
}  // namespace caldera::material
