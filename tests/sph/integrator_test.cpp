// The two time steps (numerics.integrator) on an undamped elastic box: the paper's, which
// advances velocity and stress together from the step's start, lets the waves grow; the
// symplectic one, which updates the stress first and the velocity from the new stress, keeps
// their energy bounded.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>

#include "sph/operators.hpp"
#include "study/runner.hpp"

namespace caldera {
namespace {

/// A weightless elastic box without artificial viscosity: nothing damps its waves.
Assembled ringing_box(const std::string& integrator, double cfl) {
  ParamSet p;
  const ParamOrigin o{"test", 0};
  p.set("scene.L", 0.12, o);
  p.set("scene.H", 0.06, o);
  p.set("scene.B", 0.04, o);
  p.set("scene.dx", 0.004, o);
  p.set("scene.g", 0.0, o);
  p.set("material.E", 1e6, o);
  p.set("numerics.alpha_visc", 0.0, o);
  p.set("numerics.cfl", cfl, o);
  p.set("numerics.threads", std::int64_t{1}, o);
  p.set("numerics.integrator", integrator, o);
  Assembled a = assemble(p);
  // A smooth velocity field and a checkerboard at the lattice's scale, the mode the kernel
  // resolves worst: every wavelength is excited.
  sph::Particles& q = a.sim->particles();
  const double L = 0.12, H = 0.06;
  for (std::size_t i = 0; i < q.n_soil; ++i) {
    const double sx = std::sin(std::numbers::pi * q.x[i] / L), sy = std::sin(std::numbers::pi * q.y[i] / H);
    const auto cell = static_cast<long>(std::floor(q.x[i] / 0.004) + std::floor(q.y[i] / 0.004));
    q.vx[i] = 1e-3 * sx * sy + 1e-4 * (cell % 2 == 0 ? 1.0 : -1.0);
    q.vy[i] = 1e-3 * sx * sx * sy;
  }
  return a;
}

double energy(const Assembled& a) { return a.sim->kinetic_energy() + a.sim->elastic_energy(); }

struct EnergyRange {
  double lowest, largest;  ///< over the steps, relative to the start's
};

EnergyRange energy_range(Assembled& a, int steps) {
  const double e0 = energy(a);
  EnergyRange r{1.0, 1.0};
  for (int s = 0; s < steps; ++s) {
    a.sim->step();
    r.lowest = std::min(r.lowest, energy(a) / e0);
    r.largest = std::max(r.largest, energy(a) / e0);
  }
  return r;
}

TEST(Integrator, ThePapersStepGrowsUndampedWaves) {
  Assembled a = ringing_box("paper", 0.1);
  EXPECT_GT(energy_range(a, 600).largest, 100.0);  // 1,800 times when written
}

TEST(Integrator, TheSymplecticStepKeepsTheirEnergyBounded) {
  for (double cfl : {0.1, 0.3}) {
    SCOPED_TRACE(cfl);
    Assembled a = ringing_box("symplectic", cfl);
    const EnergyRange r = energy_range(a, 600);
    // Kinetic and elastic energy trade places (0.86-1.00 of the start's when written: the
    // discrete system conserves its own energy, not exactly this one), neither growing nor
    // damped away.
    EXPECT_LT(r.largest, 1.1);
    EXPECT_GT(r.lowest, 0.8);
  }
}

void expect_parts_give_the_whole_sweeps_bits(const sph::Numerics& num) {
  // From the same records, the kinematics part gives the whole sweep's d, omega and drho and
  // its factors, and the momentum part, reading those factors back, its accelerations.
  Assembled a = ringing_box("paper", 0.1);
  for (int s = 0; s < 20; ++s) a.sim->step();  // stressed, moving soil
  const sph::Simulation& sim = *a.sim;
  const sph::Particles& p = sim.particles();
  const std::size_t ns = p.n_soil;
  sph::NeighbourList nl = sim.neighbours(), nl2 = sim.neighbours();
  sph::StepFields whole = sim.fields(), parts = sim.fields();
  sph::ops::soil_rows(p, nl, num, whole, 0, ns, sph::ops::SweepPart::kAll);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::fill(nl2.factor.begin(), nl2.factor.end(), nan);
  for (auto* v : {&parts.dxx, &parts.dyy, &parts.dxy, &parts.wxy, &parts.drho, &parts.ax, &parts.ay})
    std::fill(v->begin(), v->end(), nan);
  sph::ops::soil_rows(p, nl2, num, parts, 0, ns, sph::ops::SweepPart::kKinematics);
  EXPECT_TRUE(std::isnan(parts.ax[0])) << "the kinematics part wrote the momentum";
  sph::ops::soil_rows(p, nl2, num, parts, 0, ns, sph::ops::SweepPart::kMomentum);
  double moving = 0.0;
  for (std::size_t i = 0; i < ns; ++i) moving = std::max(moving, std::abs(whole.ax[i]));
  ASSERT_GT(moving, 0.0);
  const auto same = [](const std::vector<double>& x, const std::vector<double>& y, std::size_t n) {
    return std::memcmp(x.data(), y.data(), n * sizeof(double)) == 0;
  };
  EXPECT_TRUE(same(whole.dxx, parts.dxx, ns));
  EXPECT_TRUE(same(whole.dyy, parts.dyy, ns));
  EXPECT_TRUE(same(whole.dxy, parts.dxy, ns));
  EXPECT_TRUE(same(whole.wxy, parts.wxy, ns));
  EXPECT_TRUE(same(whole.drho, parts.drho, ns));
  EXPECT_TRUE(same(whole.ax, parts.ax, ns));
  EXPECT_TRUE(same(whole.ay, parts.ay, ns));
  EXPECT_TRUE(same(nl.factor, nl2.factor, nl.offset[ns]));  // every soil row's pairs
}

TEST(Integrator, TheTwoSweepPartsGiveTheBitsOfTheWholeSweep) {
  Assembled a = ringing_box("paper", 0.1);
  expect_parts_give_the_whole_sweeps_bits(a.sim->numerics());
}

TEST(Integrator, TheTwoSweepPartsGiveTheBitsOfTheWholeSweepWithTheWallsRepulsion) {
  // A range past dx, so that the bottom row, dx from the first dummy layer, is repelled.
  Assembled a = ringing_box("paper", 0.1);
  sph::Numerics num = a.sim->numerics();
  num.repulsion = 5.0;
  num.repulsion_r0 = 0.005;
  expect_parts_give_the_whole_sweeps_bits(num);
}

}  // namespace
}  // namespace caldera
