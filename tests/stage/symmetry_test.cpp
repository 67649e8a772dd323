// The half box (scene.symmetry = "half"): half the soil, a free-slip mirror wall on the
// trapdoor's centre line, loads and energies reported for the whole box. On the quickstart's
// coarse critical-state box (dx = 5 mm, lowered 1 cm), where the full solution is symmetric, it
// must give the full box's F0 and F/F0 curve within 1 % of F0 and its theta within 1 degree.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/error.hpp"
#include "scene/scene.hpp"
#include "scene/trapdoor.hpp"
#include "stage/analysis.hpp"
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
  // The full run's id is the one it had before the key existed (the key is not in its canonical
  // parameters, and the quickstart's id is the one the README shows); the half run's differs.
  EXPECT_EQ(canonical_physics(full.params).find("scene.symmetry"), std::string::npos);
  EXPECT_NE(canonical_physics(half.params).find("scene.symmetry = \"half\""), std::string::npos);
  EXPECT_EQ(run_id(full.params), "efaf57394a198714");
  EXPECT_NE(run_id(full.params), run_id(half.params));
}

TEST(Symmetry, TheAsymmetryMeasureSeesAFieldThatIsNotMirrored) {
  scene::TrapdoorGeometry g{.L = 0.064, .H = 0.04, .B = 0.024, .dx = 0.004, .h = 0.006};
  scene::Scene s = scene::build_trapdoor(g);
  sph::Particles& p = s.particles;
  const std::size_t columns = 16;
  // Storage order must not matter: reverse the soil.
  std::vector<std::uint32_t> order(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) order[i] = static_cast<std::uint32_t>(i);
  std::reverse(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(p.n_soil));
  p.permute(order);
  std::vector<double> eps(p.n_soil);
  for (std::size_t i = 0; i < p.n_soil; ++i) eps[i] = std::abs(p.x[i] - 0.032) + p.y[i];  // mirrored
  EXPECT_EQ(stage::mirror_asymmetry(p, eps, columns), 0.0);
  for (std::size_t i = 0; i < p.n_soil; ++i) {
    if (p.x[i] < 0.032) eps[i] *= 1.1;  // the left side strained 10 % more
  }
  const double a = stage::mirror_asymmetry(p, eps, columns);
  EXPECT_GT(a, 0.05);
  EXPECT_LT(a, 0.1);
}

TEST(Symmetry, AHalfBoxNeedsAnEvenNumberOfColumns) {
  EXPECT_THROW(load_study(std::string(CALDERA_WORKFLOWS) + "/quickstart.toml",
                          {"scene.symmetry=half", "scene.L=0.305", "scene.B=0.105"}),
               InputError);
  // Half a trapdoor of 4 dx is narrower than the boundary's 3 layers that carry its other half.
  EXPECT_THROW(load_study(std::string(CALDERA_WORKFLOWS) + "/quickstart.toml", {"scene.symmetry=half", "scene.B=0.02"}),
               InputError);
  EXPECT_NO_THROW(load_study(std::string(CALDERA_WORKFLOWS) + "/quickstart.toml", {"scene.symmetry=half", "scene.B=0.03"}));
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
  // The full run was symmetric (to round-off), which is what makes the half box valid; a half
  // run cannot see an asymmetric mode and reports no asymmetry.
  EXPECT_LT(full.metrics.at("asymmetry"), 1e-6);
  EXPECT_LT(full.metrics.at("asymmetry_theta"), 1e-6);
  EXPECT_THROW(half.metrics.at("asymmetry"), std::out_of_range);
  // The half box reports the whole box's energies: the quasi-static measure stays comparable.
  EXPECT_NEAR(half.metrics.at("lowering.kinetic_ratio_max"), full.metrics.at("lowering.kinetic_ratio_max"),
              0.5 * full.metrics.at("lowering.kinetic_ratio_max"));
  // So does its viscous work (the mirror wall's pairs, which count half, add a thousandth of it
  // here: across the centre line the soil barely closes on its image).
  EXPECT_NEAR(half.metrics.at("lowering.viscous_work_ratio"), full.metrics.at("lowering.viscous_work_ratio"),
              0.05 * full.metrics.at("lowering.viscous_work_ratio"));
}

}  // namespace
}  // namespace caldera
