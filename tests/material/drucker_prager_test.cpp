// One material point through the Drucker-Prager update (Eqs. 29-34).

#include "material/drucker_prager.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <span>
#include <vector>

namespace caldera::material {
namespace {

constexpr double kE = 1e7, kNu = 0.3;

DruckerPragerParams sand(double phi, double psi) {
  return {.E = kE, .nu = kNu, .c = 0.0, .phi0 = phi, .phir = phi, .psi0 = psi};
}

// A confined, compressed starting point: sigma_yy = -10 kPa, sigma_xx = sigma_zz = K0 sigma_yy.
Sym3 geostatic_point() { return {-0.5e4, -1e4, -0.5e4, 0.0}; }

TEST(DruckerPrager, PlaneStrainFits) {
  // alpha = sqrt(2) tan(phi) / sqrt(9 + 12 tan^2 phi): tan 45 = 1 gives sqrt(2)/sqrt(21).
  EXPECT_NEAR(dp_alpha(45.0), std::sqrt(2.0) / std::sqrt(21.0), 1e-15);
  EXPECT_NEAR(dp_kc(1000.0, 45.0), 3.0 * std::sqrt(2.0) * 1000.0 / std::sqrt(21.0), 1e-11);
  EXPECT_EQ(dp_alpha(0.0), 0.0);
}

TEST(DruckerPrager, ElasticBelowYield) {
  const DruckerPrager dp(sand(30.0, 10.0));
  std::vector<double> state = dp.initial_state();
  const Sym3 de{1e-7, -2e-7, 0.0, 0.5e-7};
  const Sym3 s = dp.update(geostatic_point(), de, state);
  const Sym3 elastic = geostatic_point() + dp.moduli().stress_increment(de);
  EXPECT_EQ(s.xx, elastic.xx);
  EXPECT_EQ(s.yy, elastic.yy);
  EXPECT_EQ(s.zz, elastic.zz);
  EXPECT_EQ(s.xy, elastic.xy);
  EXPECT_LT(dp.yield(s, 30.0), 0.0);
  EXPECT_EQ(state[DruckerPrager::kEpAcc], 0.0);
}

// Simple shear in small increments: the point yields, then stays on the cone.
void shear_to_the_cone(const DruckerPragerParams& params, int steps) {
  const DruckerPrager dp(params);
  std::vector<double> state = dp.initial_state();
  Sym3 s = geostatic_point();
  bool yielded = false;
  const double scale = 1e4;
  for (int k = 0; k < steps; ++k) {
    const Sym3 before{state[0], state[1], state[2], state[3]};
    s = dp.update(s, {0.0, 0.0, 0.0, 2e-5}, state);
    const double f = dp.yield(s, state[DruckerPrager::kPhi]);
    ASSERT_LE(f, 1e-9 * scale) << "step " << k;
    const Sym3 dep = Sym3{state[0], state[1], state[2], state[3]} - before;
    if (dep.norm() > 0.0) {
      yielded = true;
      EXPECT_NEAR(f, 0.0, 1e-9 * scale) << "plastic step " << k << " must end on the surface";
      // Plastic strain direction: dQ/dsigma = s/|s| + alpha_psi 1, so the plastic volume change
      // over the deviatoric plastic strain is 3 alpha_psi (the dilatancy ratio).
      const double psi = params.softening ? state[DruckerPrager::kPsi] : params.psi0;
      const double ratio = dep.trace() / dep.deviator().norm();
      EXPECT_NEAR(ratio, 3.0 * dp_alpha(psi), params.softening ? 0.05 : 1e-9) << "step " << k;
    }
  }
  EXPECT_TRUE(yielded);
}

TEST(DruckerPrager, OnTheConeAfterPlasticShearAssociative) { shear_to_the_cone(sand(30.0, 30.0), 40); }

TEST(DruckerPrager, OnTheConeAfterPlasticShearNonAssociative) {
  shear_to_the_cone(sand(49.0, 10.0), 40);
  shear_to_the_cone(sand(30.0, 0.0), 40);
}

TEST(DruckerPrager, OnTheSoftenedConeWithSoftening) {
  DruckerPragerParams p = sand(49.0, 30.0);
  p.phir = 15.0;
  p.softening = true;
  p.eta_c = 0.01;
  shear_to_the_cone(p, 200);
}

// The cone kept in the state is exactly the one of the state's angles, after gentle steps
// (the Newton steps settle the return) and after steps so large that the softening makes g
// strongly non-linear (the bracketed fallback settles it); every plastic step ends on the
// softened surface.
TEST(DruckerPrager, TheStateKeepsTheConeOfItsAngles) {
  for (const double increment : {2e-5, 5e-3}) {
    for (const double cohesion : {0.0, 500.0}) {
      SCOPED_TRACE(testing::Message() << "increment " << increment << ", c " << cohesion);
      DruckerPragerParams p = sand(49.0, 30.0);
      p.phir = 15.0;
      p.softening = true;
      p.eta_c = 0.002;
      p.c = cohesion;
      const DruckerPrager dp(p);
      std::vector<double> state = dp.initial_state();
      Sym3 s = geostatic_point();
      int plastic = 0;
      for (int k = 0; k < 60; ++k) {
        const double eps_before = state[DruckerPrager::kEpAcc];
        s = dp.update(s, {0.0, 0.0, 0.0, increment}, state);
        const double phi = state[DruckerPrager::kPhi], psi = state[DruckerPrager::kPsi];
        ASSERT_EQ(state[DruckerPrager::kAlphaPhi], dp_alpha(phi)) << k;
        ASSERT_EQ(state[DruckerPrager::kKc], dp_kc(cohesion, phi)) << k;
        ASSERT_EQ(state[DruckerPrager::kAlphaPsi], dp_alpha(psi)) << k;
        ASSERT_EQ(phi, dp.friction(state[DruckerPrager::kEpAcc])) << k;
        ASSERT_EQ(psi, dp.dilatancy(state[DruckerPrager::kEpAcc])) << k;
        if (state[DruckerPrager::kEpAcc] != eps_before) {
          ++plastic;
          EXPECT_NEAR(dp.yield(s, phi), 0.0, 1e-9 * 1e4) << "plastic step " << k;
        }
      }
      EXPECT_GT(plastic, 10);
      EXPECT_LT(state[DruckerPrager::kPhi], 45.0) << "the test never softened the material";
    }
  }
}

// The dilatancy cut-off: a constant psi dilates at 3 alpha_psi per unit of deviatoric plastic
// strain until the plastic volumetric strain reaches the cut-off, and not at all after it; the
// stress stays on the cone; without the cut-off the same shear goes on dilating.
TEST(DruckerPrager, TheDilatancyCutOffStopsTheDilation) {
  for (const bool softening : {false, true}) {
    SCOPED_TRACE(softening ? "softening" : "constant");
    DruckerPragerParams p = sand(30.0, 30.0);
    p.softening = softening;
    p.eta_c = 0.5;  // slow: psi is still large at the cut-off
    p.dilatancy_cutoff = 2e-4;
    const DruckerPrager dp(p);
    DruckerPragerParams free = p;
    free.dilatancy_cutoff = 0.0;
    const DruckerPrager unbounded(free);
    std::vector<double> state = dp.initial_state(), state_free = unbounded.initial_state();
    Sym3 s = geostatic_point(), s_free = s;
    int after = 0;
    for (int k = 0; k < 80; ++k) {
      const double trace_before = state[0] + state[1] + state[2];
      s = dp.update(s, {0.0, 0.0, 0.0, 2e-5}, state);
      s_free = unbounded.update(s_free, {0.0, 0.0, 0.0, 2e-5}, state_free);
      const double trace = state[0] + state[1] + state[2];
      ASSERT_LE(dp.yield(s, state[DruckerPrager::kPhi]), 1e-9 * 1e4) << k;
      if (trace_before >= p.dilatancy_cutoff) {
        ++after;
        EXPECT_EQ(state[DruckerPrager::kPsi], 0.0) << k;
        EXPECT_EQ(state[DruckerPrager::kAlphaPsi], 0.0) << k;
        EXPECT_NEAR(trace, trace_before, 1e-15) << "dilated past the cut-off at step " << k;
      }
    }
    EXPECT_GT(after, 20) << "the shear never reached the cut-off";
    const double trace = state[0] + state[1] + state[2];
    EXPECT_LT(trace, 1.5 * p.dilatancy_cutoff);  // one step's overshoot at most
    EXPECT_GT(state_free[0] + state_free[1] + state_free[2], 3.0 * p.dilatancy_cutoff);
  }
}

TEST(DruckerPrager, PureTensionReturnsToTheApex) {
  const DruckerPrager dp(sand(30.0, 10.0));
  std::vector<double> state = dp.initial_state();
  const Sym3 s = dp.update({}, {1e-4, 1e-4, 0.0, 0.0}, state);
  EXPECT_EQ(s.xx, 0.0);
  EXPECT_EQ(s.yy, 0.0);
  EXPECT_EQ(s.zz, 0.0);
  EXPECT_EQ(s.xy, 0.0);
  EXPECT_GT(state[DruckerPrager::kEpAcc], 0.0);
  // With cohesion the apex is the mean stress c cot(phi).
  DruckerPragerParams cohesive = sand(30.0, 10.0);
  cohesive.c = 1000.0;
  const DruckerPrager dc(cohesive);
  std::vector<double> st = dc.initial_state();
  const Sym3 t = dc.update({}, {1e-3, 1e-3, 0.0, 2e-4}, st);
  const double apex = 1000.0 / std::tan(30.0 * std::numbers::pi / 180.0);
  EXPECT_NEAR(t.xx, apex, 1e-9 * apex);
  EXPECT_NEAR(t.zz, apex, 1e-9 * apex);
  EXPECT_EQ(t.xy, 0.0);
  EXPECT_LE(dc.yield(t, 30.0), 1e-9 * apex);
}

TEST(DruckerPrager, SofteningCurveFollowsEqs33And34) {
  DruckerPragerParams p = sand(49.0, 30.0);
  p.phir = 15.0;
  p.softening = true;
  p.eta_c = 0.1;
  const DruckerPrager dp(p);
  for (const double e : {0.0, 0.05, 0.1, 0.3, 1.0}) {
    EXPECT_NEAR(dp.friction(e), 15.0 + 34.0 * std::exp(-e / 0.1), 1e-12) << e;
    EXPECT_NEAR(dp.dilatancy(e), 30.0 * std::exp(-e / 0.1), 1e-12) << e;
  }
  // Through the update: the state's angles follow its accumulated plastic strain.
  std::vector<double> state = dp.initial_state();
  Sym3 s = geostatic_point();
  for (int k = 0; k < 300; ++k) s = dp.update(s, {0.0, 0.0, 0.0, 1e-3}, state);
  const double eps = state[DruckerPrager::kEpAcc];
  EXPECT_GT(eps, 0.1);
  EXPECT_NEAR(state[DruckerPrager::kPhi], 15.0 + 34.0 * std::exp(-eps / 0.1), 1e-12);
  EXPECT_NEAR(state[DruckerPrager::kPsi], 30.0 * std::exp(-eps / 0.1), 1e-12);
  const Sym3 ep{state[0], state[1], state[2], state[3]};
  EXPECT_NEAR(eps, ep.norm(), 1e-15);
  // Constant parameters: the angles never move.
  const DruckerPrager constant(sand(30.0, 10.0));
  EXPECT_EQ(constant.friction(5.0), 30.0);
  EXPECT_EQ(constant.dilatancy(5.0), 10.0);
}

TEST(DruckerPrager, ABlockOfPointsGivesEachPointsOwnUpdateBitForBit) {
  // update_points takes the elastic trials of a chunk first and the plastic returns after: each
  // point's stress and state must still be update()'s, bit for bit, whatever its neighbours do.
  DruckerPragerParams p{.E = kE, .nu = kNu, .c = 200.0, .phi0 = 45.0, .phir = 30.0, .psi0 = 15.0};
  p.softening = true;
  p.eta_c = 0.05;
  const DruckerPrager dp(p);
  const std::size_t n = 700;  // three chunks, the last one short
  const std::size_t ns = dp.state_variables().size();
  std::vector<double> sxx(n), syy(n), szz(n), sxy(n), dxx(n), dyy(n), dxy(n), state;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = static_cast<double>(i);
    sxx[i] = -0.5e4 * (1.0 + 0.3 * std::sin(a));
    syy[i] = -1e4 * (1.0 + 0.2 * std::cos(1.7 * a));
    szz[i] = -0.6e4;
    sxy[i] = 2e3 * std::sin(0.37 * a);
    // Strain rates from well inside the cone to far outside it, and some in tension.
    const double amp = (i % 7 == 0 ? 3e-1 : i % 2 == 0 ? 3e-2 : 1e-5) * (i % 11 == 0 ? -1.0 : 1.0);
    dxx[i] = amp * std::cos(0.9 * a);
    dyy[i] = -amp * std::sin(1.3 * a);
    dxy[i] = amp * std::sin(2.1 * a);
    std::vector<double> s0 = dp.initial_state();
    state.insert(state.end(), s0.begin(), s0.end());
  }
  const double dt = 1e-2;
  // The reference: each point by itself, twice over (the second step starts from a softened state).
  std::vector<double> rxx = sxx, ryy = syy, rzz = szz, rxy = sxy, rstate = state;
  std::size_t plastic = 0;
  for (int step = 0; step < 2; ++step) {
    for (std::size_t i = 0; i < n; ++i) {
      const Sym3 s = dp.update({rxx[i], ryy[i], rzz[i], rxy[i]}, {dxx[i] * dt, dyy[i] * dt, 0.0, dxy[i] * dt},
                               std::span<double>(rstate.data() + i * ns, ns));
      rxx[i] = s.xx;
      ryy[i] = s.yy;
      rzz[i] = s.zz;
      rxy[i] = s.xy;
    }
    const PointArrays a{sxx.data(), syy.data(), szz.data(), sxy.data(), dxx.data(), dyy.data(), dxy.data(),
                        dt,         state.data(), ns};
    dp.update_points(a, 0, 300);  // two calls, so that a block may start mid-chunk
    dp.update_points(a, 300, n);
  }
  for (std::size_t i = 0; i < n; ++i) plastic += rstate[i * ns + DruckerPrager::kEpAcc] > 0.0 ? 1 : 0;
  EXPECT_GT(plastic, n / 5);
  EXPECT_LT(plastic, n);
  EXPECT_EQ(sxx, rxx);
  EXPECT_EQ(syy, ryy);
  EXPECT_EQ(szz, rzz);
  EXPECT_EQ(sxy, rxy);
  EXPECT_EQ(state, rstate);
}

TEST(DruckerPrager, DilatancyAboveFrictionIsRefused) {
  EXPECT_THROW(DruckerPrager(sand(30.0, 31.0)), std::invalid_argument);
  DruckerPragerParams p = sand(30.0, 10.0);
  p.phir = 35.0;
  EXPECT_THROW(DruckerPrager{p}, std::invalid_argument);
}

}  // namespace
}  // namespace caldera::material
