// Plastic collapse on a coarse box (H = B = 0.1 m, dx = 5 mm): the paper's contrast between
// constant-parameter and critical-state sand (Mullet, Segall & Favero Neto 2023, Fig. 8). With
// softening the load on the trapdoor recovers after its minimum; with constant phi and psi it
// does not.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.hpp"
#include "study/runner.hpp"

namespace caldera {
namespace {

Study coarse_sand(bool softening) {
  Study s;
  s.name = softening ? "critical-state" : "constant";
  s.path = "(test)";
  const ParamOrigin o{"test", 0};
  ParamSet& p = s.params;
  p.set("scene.L", 0.3, o);
  p.set("scene.H", 0.1, o);
  p.set("scene.B", 0.1, o);
  p.set("scene.dx", 0.005, o);
  p.set("material.model", std::string("drucker-prager"), o);
  p.set("material.E", 1e6, o);
  p.set("material.phi0", 49.0, o);
  p.set("material.psi0", 30.0, o);
  if (softening) {
    p.set("material.softening", true, o);
    p.set("material.phir", 15.0, o);
    p.set("material.eta_c", 0.1, o);
  }
  p.set("stages.lowering.speed", 0.025, o);
  p.set("stages.lowering.delta_max", 0.01, o);
  return s;
}

TEST(Collapse, CriticalStateLoadRecoversAfterItsMinimum) {
  const RunResult r = run_study(coarse_sand(true), {});
  const stage::Metrics& m = r.metrics;
  EXPECT_LT(m.at("Fy_min_ratio"), 0.7);
  EXPECT_GE(m.at("Fy_final_ratio") - m.at("Fy_min_ratio"), 0.05)
      << "Fy_min/F0 " << m.at("Fy_min_ratio") << " at " << m.at("delta_at_Fy_min") << " m, Fy_final/F0 "
      << m.at("Fy_final_ratio");
}

TEST(Collapse, ConstantParameterLoadDoesNotRecover) {
  const RunResult r = run_study(coarse_sand(false), {});
  const stage::Metrics& m = r.metrics;
  // Eq. 4 by hand: G = E / (2 (1 + nu)) = 1e6 / 2.6 Pa, rho g H^2 tan 49 = 1800 9.81 0.01 1.15037 N/m,
  // at the final displacement (the last sample, within a sample of delta_max = 1 cm).
  const double weight = 1800.0 * 9.81 * 0.01 * std::tan(49.0 * std::numbers::pi / 180.0), G = 1e6 / 2.6;
  EXPECT_NEAR(m.at("delta_lambda_ep_3"), 3.0 * weight / G, 1e-12 * weight / G);
  EXPECT_NEAR(m.at("lambda_ep"), G * 0.01 / weight, 0.01 * G * 0.01 / weight);
  // alpha sqrt(E / rho) V / (g H) by hand: 0.4 sqrt(1e6 / 1800) 0.025 / (9.81 0.1).
  EXPECT_NEAR(m.at("viscous_number"), 0.4 * 23.570226039551585 * 0.025 / 0.981, 1e-12);
  EXPECT_LT(m.at("Fy_min_ratio"), 0.7);
  EXPECT_LT(m.at("Fy_final_ratio") - m.at("Fy_min_ratio"), 0.02)
      << "Fy_min/F0 " << m.at("Fy_min_ratio") << " at " << m.at("delta_at_Fy_min") << " m, Fy_final/F0 "
      << m.at("Fy_final_ratio");
}

}  // namespace
}  // namespace caldera
