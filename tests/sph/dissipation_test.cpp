// The artificial viscosity's power (sph::viscous_power) against the energy it takes out of a
// free elastic block: with no walls, no gravity and the plain kernel gradient, the stress
// power of the velocity gradient is the conjugate of the momentum sum's stress part, so the
// symplectic step keeps kinetic plus elastic energy but for what the viscosity dissipates.

#include "sph/dissipation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "material/elastic.hpp"
#include "sph/simulation.hpp"

namespace caldera::sph {
namespace {

struct Balance {
  double energy0 = 0.0, energy = 0.0, viscous = 0.0;
};

/// A 24 x 16 block squeezed along x and sheared, from rest stress, for `steps` steps; `speed`
/// scales its initial velocities.
Balance squeeze(double alpha, int steps, int threads = 1, double beta = 0.0, double speed = 1.0) {
  const double dx = 0.004, rho = 1800.0, E = 1e6;
  Particles p;
  const int nx = 24, ny = 16;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) p.add((i + 0.5) * dx, (j + 0.5) * dx, rho * dx * dx, rho, kSoil);
  }
  const double cx = 0.5 * nx * dx, cy = 0.5 * ny * dx;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double x = (p.x[i] - cx) / cx, y = (p.y[i] - cy) / cy;
    p.vx[i] = speed * (-0.005 * x + 0.002 * y);
    p.vy[i] = speed * 0.003 * std::sin(3.0 * x);
  }
  const material::Elastic elastic(E, 0.3);
  Numerics num{.h = 1.5 * dx,
               .dt = 0.02 * 1.5 * dx / std::sqrt(E / rho),
               .young = E,
               .alpha_visc = alpha,
               .beta_visc = beta,
               .kernel_correction = false,
               .threads = threads,
               .integrator = Integrator::kSymplectic};
  Simulation sim(std::move(p), {Body{.name = "soil"}}, elastic, num);
  Balance b;
  b.energy0 = sim.kinetic_energy() + sim.elastic_energy();
  const std::vector<double> weights{1.0};
  for (int s = 0; s < steps; ++s) {
    sim.step();
    b.viscous += viscous_power(sim, weights) * num.dt;
  }
  b.energy = sim.kinetic_energy() + sim.elastic_energy();
  return b;
}

TEST(ViscousPower, AccountsForTheEnergyAFreeBlockLoses) {
  const int steps = 2000;
  const Balance inviscid = squeeze(0.0, steps);
  EXPECT_EQ(inviscid.viscous, 0.0);
  // (At these speeds beta's term is a ten-thousandth of alpha's; the next test tries it alone.)
  for (const double alpha : {0.4, 1.0}) {
    const Balance b = squeeze(alpha, steps);
    const double lost = b.energy0 - b.energy;
    // The viscosity takes out a fair share of the energy, and the power accounts for it.
    EXPECT_GT(b.viscous, 0.05 * b.energy0) << alpha;
    EXPECT_NEAR(b.viscous / lost, 1.0, 0.02) << alpha << ": lost " << lost;
  }
  // Without the viscosity the step keeps the energy (to 0.1 %, at this small step; at the
  // default CFL of 0.1 symplectic Euler's staggered energy is off by about 0.5 %).
  EXPECT_NEAR(inviscid.energy, inviscid.energy0, 0.002 * inviscid.energy0);
}

// Monaghan's quadratic term on its own (alpha = 0). It grows with the square of the pairs'
// approach speed, so the block is squeezed 20 times as fast (0.1 m/s, against a sound speed of
// 24 m/s) and beta is large (400), for the term to take 8 % of the energy; the step's own
// energy error is then under 0.01 % of it.
TEST(ViscousPower, AccountsForWhatTheQuadraticTermAloneTakes) {
  const int steps = 2000;
  const Balance inviscid = squeeze(0.0, steps, 1, 0.0, 20.0);
  const Balance b = squeeze(0.0, steps, 1, 400.0, 20.0);
  const double lost = b.energy0 - b.energy;
  EXPECT_GT(b.viscous, 0.05 * b.energy0) << "lost " << lost;
  EXPECT_NEAR(b.viscous / lost, 1.0, 0.02) << "lost " << lost;
  EXPECT_NEAR(inviscid.energy, inviscid.energy0, 0.002 * inviscid.energy0);
}

TEST(ViscousPower, ItsSharesPerParticleAddUpToTheTotal) {
  const double dx = 0.004, rho = 1800.0, E = 1e6;
  Particles p;
  for (int j = 0; j < 10; ++j) {
    for (int i = 0; i < 10; ++i) {
      p.add((i + 0.5) * dx, (j + 0.5) * dx, rho * dx * dx, rho, kSoil);
      p.vx.back() = -0.01 * (i - 4.5);
      p.vy.back() = 0.004 * (j - 4.5) * (i - 4.5);
    }
  }
  const material::Elastic elastic(E, 0.3);
  Numerics num{.h = 1.5 * dx, .dt = 0.1 * 1.5 * dx / std::sqrt(E / rho), .young = E, .threads = 2};
  Simulation sim(std::move(p), {Body{.name = "soil"}}, elastic, num);
  std::vector<double> density;
  EXPECT_EQ(viscous_power(sim, {1.0}, &density), 0.0);  // no step yet
  ASSERT_EQ(density.size(), sim.particles().size());
  for (int s = 0; s < 5; ++s) sim.step();
  const double total = viscous_power(sim, {1.0});
  const double shared = viscous_power(sim, {1.0}, &density);
  EXPECT_GT(total, 0.0);
  EXPECT_NEAR(shared, total, 1e-12 * total);
  double sum = 0.0;
  const std::vector<SweepRecord>& rec = sim.fields().records;
  for (std::size_t i = 0; i < density.size(); ++i) {
    EXPECT_GE(density[i], 0.0) << i;
    sum += density[i] * rec[i].mass / rec[i].rho;  // the share times the particle's volume
  }
  EXPECT_NEAR(sum, total, 1e-12 * total);
}

TEST(ViscousPower, DoesNotDependOnTheThreadCount) {
  EXPECT_EQ(squeeze(0.4, 50, 1).viscous, squeeze(0.4, 50, 2).viscous);
}

}  // namespace
}  // namespace caldera::sph
