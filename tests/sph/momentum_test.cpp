// With no walls and no gravity the momentum sum is antisymmetric pair by pair, so the total
// momentum of the particles stays constant to round-off.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "material/elastic.hpp"
#include "sph/simulation.hpp"

namespace caldera::sph {
namespace {

TEST(Momentum, ConservedWithoutWallsOrGravity) {
  const double dx = 0.004, rho = 1800.0, E = 1e7;
  Particles p;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int j = 0; j < 20; ++j) {
    for (int i = 0; i < 30; ++i) {
      p.add((i + 0.5 + 0.2 * u(rng)) * dx, (j + 0.5 + 0.2 * u(rng)) * dx, rho * dx * dx,
            rho * (1.0 + 0.01 * u(rng)), kSoil);
    }
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] = 0.5 * u(rng);
    p.vy[i] = 0.5 * u(rng);
    p.set_stress(i, {1e4 * u(rng), 1e4 * u(rng), 1e4 * u(rng), 1e4 * u(rng)});
  }
  const material::Elastic elastic(E, 0.3);
  Numerics num{.h = 1.5 * dx,
               .dt = 0.1 * 1.5 * dx / std::sqrt(E / rho),
               .young = E,
               .alpha_visc = 0.4,
               .beta_visc = 0.2,
               .threads = 2,
               .sort_every = 7};
  Simulation sim(std::move(p), {Body{.name = "soil"}}, elastic, num);

  const auto total = [&](double& px, double& py, double& scale) {
    const Particles& q = sim.particles();
    px = py = scale = 0.0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      px += q.mass[i] * q.vx[i];
      py += q.mass[i] * q.vy[i];
      scale += q.mass[i] * std::hypot(q.vx[i], q.vy[i]);
    }
  };
  double px0, py0, scale;
  total(px0, py0, scale);
  double max_accel = 0.0;
  for (int s = 0; s < 100; ++s) {
    sim.step();
    for (std::size_t i = 0; i < sim.particles().size(); ++i) {
      max_accel = std::max(max_accel, std::hypot(sim.fields().ax[i], sim.fields().ay[i]));
    }
  }
  double px, py, unused;
  total(px, py, unused);
  EXPECT_GT(max_accel * num.dt, 1e-3);  // the particles do push each other around
  EXPECT_LT(std::abs(px - px0), 1e-13 * scale);
  EXPECT_LT(std::abs(py - py0), 1e-13 * scale);
}

}  // namespace
}  // namespace caldera::sph
