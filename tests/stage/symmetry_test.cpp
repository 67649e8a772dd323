// The half box (scene.symmetry = "half"): half the soil, a free-slip mirror wall on the
// trapdoor's centre line, loads and energies reported for the whole box. On the quickstart's
// coarse critical-state box (dx = 5 mm, lowered 1 cm), where the full solution is symmetric, it
// must give the full box's F0 and F/F0 curve within 1 % of F0 and its theta within 1 degree.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "scene/scene.hpp"
#include "study/runner.hpp"
#include "study/identity.hpp"
#include "study/study.hpp"

namespace caldera {
namespace {

Study coarse_box(const std::string& symmetry) {
  Study s = load_study(std::string(CALDERA_WORKFLOWS) + "/quickstart.toml",
                       {"scene.symmetry=" + symmetry, "output.snapshots=[]", "numerics.threads=1"});
  return s;
}

TEST(Symmetry, TheHalfBoxHasHalfTheSoilAndAMirrorThatMovesWithTheTrapdoor) {
  const Study full = coarse_box("full"), half = coarse_box("half");
  const scene::Scene a = scene::build_scene(full.params), b = scene::build_scene(half.params);
  EXPECT_EQ(b.particles.n_soil * 2, a.particles.n_soil);
  EXPECT_TRUE(b.half);
  ASSERT_EQ(b.moves_with_trapdoor.size(), 1u);
  const sph::Body& mirror = b.bodies[b.moves_with_trapdoor[0]];
  EXPECT_TRUE(mirror.free_slip);
  EXPECT_EQ(mirror.nx, -1.0);
  for (std::size_t i = 0; i < b.particles.n_soil; ++i) ASSERT_LT(b.particles.x[i], 0.5 * b.L);
  // The full run's id is the one it had before the key existed; the half run's differs.
  EXPECT_EQ(run_id(full.params), run_id(coarse_box("full").params));
  EXPECT_NE(run_id(full.params), run_id(half.params));
}

TEST(Symmetry, AHalfBoxNeedsAnEvenNumberOfColumns) {
  EXPECT_THROW(load_study(std::string(CALDERA_WORKFLOWS) + "/quickstart.toml",
                          {"scene.symmetry=half", "scene.L=0.305", "scene.B=0.105"}),
               InputError);
}

TEST(Symmetry, TheHalfBoxGivesTheFullBoxsLoadCurveAndTheta) {
  const RunResult full = run_study(coarse_box("full"), {});
  const RunResult half = run_study(coarse_box("half"), {});
  const double f0 = full.metrics.at("F0");
  EXPECT_NEAR(half.metrics.at("F0"), f0, 0.01 * f0);
  ASSERT_EQ(full.curve.samples.size(), half.curve.samples.size());
  double sum = 0.0;
  for (std::size_t k = 0; k < full.curve.samples.size(); ++k) {
    ASSERT_EQ(full.curve.samples[k].delta, half.curve.samples[k].delta) << k;
    const double d = (half.curve.samples[k].fy - full.curve.samples[k].fy) / f0;
    sum += d * d;
  }
  const double rms = std::sqrt(sum / static_cast<double>(full.curve.samples.size()));
  EXPECT_LT(rms, 0.01) << "RMS of (F_half - F_full)/F0 over the load curve";
  EXPECT_NEAR(half.metrics.at("Fy_min_ratio"), full.metrics.at("Fy_min_ratio"), 0.01);
  EXPECT_NEAR(half.metrics.at("Fy_final_ratio"), full.metrics.at("Fy_final_ratio"), 0.01);
  EXPECT_NEAR(half.metrics.at("theta"), full.metrics.at("theta"), 1.0);
  EXPECT_NEAR(half.metrics.at("theta_extent"), full.metrics.at("theta_extent"), 1.0);
  // The half box reports the whole box's energies: the quasi-static measure stays comparable.
  EXPECT_NEAR(half.metrics.at("lowering.kinetic_ratio_max"), full.metrics.at("lowering.kinetic_ratio_max"),
              0.5 * full.metrics.at("lowering.kinetic_ratio_max"));
}

}  // namespace
}  // namespace caldera
