// The corrected velocity gradient (Eqs. A.11-A.12) is exact for linear velocity fields, in the
// interior, next to the walls and at the free surface, on a lattice and off it.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "scene/trapdoor.hpp"
#include "sph/operators.hpp"

namespace caldera::sph {
namespace {

struct Linear {
  double axx, axy, ayx, ayy, bx, by;  // v = A x + b, A_ab = dv_a/dx_b
};

struct Evaluated {
  Particles p;
  StepFields f;
};

Evaluated evaluate(const Linear& v, bool correction, double jitter, bool vary_density) {
  scene::TrapdoorGeometry g{.L = 0.064, .H = 0.04, .B = 0.024, .dx = 0.004, .h = 0.006, .rho = 1800.0};
  Evaluated e{scene::build_trapdoor(g).particles, {}};
  Particles& p = e.p;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t i = 0; i < p.n_soil; ++i) {
    p.x[i] += jitter * g.dx * u(rng);
    p.y[i] += jitter * g.dx * u(rng);
    if (vary_density) p.rho[i] *= 1.0 + 0.05 * u(rng);
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] = v.axx * p.x[i] + v.axy * p.y[i] + v.bx;
    p.vy[i] = v.ayx * p.x[i] + v.ayy * p.y[i] + v.by;
  }
  const WendlandC2 kernel(g.h);
  NeighbourSearch search;
  NeighbourList nl;
  search.build(p, kernel, 1, nl);
  Numerics num{.h = g.h, .dt = 1e-6, .young = 1e7, .kernel_correction = correction, .threads = 1};
  ops::particle_quantities(p, num, e.f);
  ops::velocity_gradient(p, nl, num, e.f);
  return e;
}

double max_error(const Evaluated& e, const Linear& v) {
  double err = 0.0;
  for (std::size_t i = 0; i < e.p.n_soil; ++i) {
    err = std::max({err, std::abs(e.f.dxx[i] - v.axx), std::abs(e.f.dyy[i] - v.ayy),
                    std::abs(e.f.dxy[i] - 0.5 * (v.axy + v.ayx)),
                    std::abs(e.f.wxy[i] - 0.5 * (v.axy - v.ayx))});
  }
  return err;
}

const Linear kField{0.3, -1.2, 0.7, -0.5, 2.0, -3.0};

TEST(CorrectedGradient, ExactForLinearFieldsOnTheLattice) {
  const Evaluated e = evaluate(kField, true, 0.0, false);
  EXPECT_LT(max_error(e, kField), 1e-11);
}

TEST(CorrectedGradient, ExactForLinearFieldsOffTheLatticeWithVaryingVolumes) {
  const Evaluated e = evaluate(kField, true, 0.25, true);
  EXPECT_LT(max_error(e, kField), 1e-11);
}

TEST(CorrectedGradient, ContinuityIsExactForUniformDensity) {
  const Evaluated e = evaluate(kField, true, 0.25, false);
  for (std::size_t i = 0; i < e.p.n_soil; ++i) {
    EXPECT_NEAR(e.f.drho[i], -1800.0 * (kField.axx + kField.ayy), 1e-8) << i;
  }
}

// Without the correction the free surface and the jittered interior are visibly wrong: the
// test above could fail.
TEST(CorrectedGradient, UncorrectedGradientIsNotExact) {
  const Evaluated e = evaluate(kField, false, 0.25, false);
  EXPECT_GT(max_error(e, kField), 1e-2);
}

TEST(CorrectedGradient, SingularMatrixFallsBackToIdentity) {
  const Mat2 l = ops::correction_inverse({1e-3, 0.0, 0.0, 1e-3}, true);
  EXPECT_EQ(l.a, 1.0);
  EXPECT_EQ(l.b, 0.0);
  EXPECT_EQ(l.c, 0.0);
  EXPECT_EQ(l.d, 1.0);
  const Mat2 inv = ops::correction_inverse({2.0, 1.0, 0.0, 0.5}, true);
  EXPECT_DOUBLE_EQ(inv.a, 0.5);
  EXPECT_DOUBLE_EQ(inv.b, -1.0);
  EXPECT_DOUBLE_EQ(inv.d, 2.0);
}

TEST(SoilRates, TheLaneSweepMatchesThePairByPairGathersToRoundOff) {
  Evaluated e = evaluate(kField, true, 0.2, true);
  Particles& p = e.p;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t i = 0; i < p.size(); ++i) p.set_stress(i, {1e4 * u(rng), 1e4 * u(rng), 1e4 * u(rng), 1e3 * u(rng)});
  // Velocities with a part that is not linear, so that the viscosity acts on some pairs only.
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] += 0.1 * u(rng);
    p.vy[i] += 0.1 * u(rng);
  }
  const WendlandC2 kernel(0.006);
  NeighbourSearch search;
  NeighbourList nl;
  // A list with a skin, so that some listed pairs lie beyond the support.
  search.build_pairs(p.x, p.y, p.n_soil, kernel.support() + 0.3 * 0.006, 1, nl);
  NeighbourSearch::update_factors(p, kernel, 1, nl);
  const std::vector<double> factors = nl.factor;
  std::size_t skin_pairs = 0;
  for (double fk : factors) skin_pairs += fk == 0.0 ? 1 : 0;
  ASSERT_GT(skin_pairs, 0u);
  Numerics num{.h = 0.006, .dt = 1e-6, .young = 1e7, .threads = 1, .gy = -9.81, .damping = 3.0};
  StepFields separate, one, two;
  ops::particle_quantities(p, num, separate);
  ops::velocity_gradient(p, nl, num, separate);
  ops::momentum(p, nl, num, separate);
  ops::particle_quantities(p, num, one);
  std::fill(nl.factor.begin(), nl.factor.end(), -1.0);
  ops::soil_rates(p, nl, num, one);
  // The soil rows' factors, recomputed in the sweep, are update_factors' bits.
  for (std::size_t k = 0; k < nl.offset[p.n_soil]; ++k) ASSERT_EQ(nl.factor[k], factors[k]) << k;
  num.threads = 2;
  ops::particle_quantities(p, num, two);
  ops::soil_rates(p, nl, num, two);
  for (auto field : {&StepFields::ax, &StepFields::ay, &StepFields::drho, &StepFields::dxx, &StepFields::dyy,
                     &StepFields::dxy, &StepFields::wxy}) {
    const std::vector<double>& a = separate.*field;
    const std::vector<double>& b = one.*field;
    double scale = 0.0, worst = 0.0;
    for (std::size_t i = 0; i < p.n_soil; ++i) {
      scale = std::max(scale, std::abs(a[i]));
      worst = std::max(worst, std::abs(a[i] - b[i]));
    }
    // The lane sums reorder each sum of about 30 terms: round-off of a few 1e-16 of the scale.
    EXPECT_GT(scale, 0.0);
    EXPECT_LE(worst, 1e-13 * scale);
    EXPECT_EQ(b, two.*field) << "one and two threads differ";
  }
}

}  // namespace
}  // namespace caldera::sph
