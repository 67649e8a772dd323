#include "sph/dissipation.hpp"

#include <cassert>
#include <cstddef>

namespace caldera::sph {

double viscous_power(const Simulation& sim, const std::vector<double>& pair_weight,
                     std::vector<double>* density) {
  const Particles& p = sim.particles();
  const NeighbourList& nl = sim.neighbours();
  const Numerics& num = sim.numerics();
  const std::vector<SweepRecord>& rec = sim.fields().records;
  const std::size_t n = p.n_soil;
  if (density != nullptr) density->assign(p.size(), 0.0);
  if (sim.steps() == 0 || rec.size() != p.size() || nl.offset.size() != p.size() + 1) return 0.0;
  const bool shares = density != nullptr;
  const double soil_weight = shares ? 0.5 : 1.0;
  assert(pair_weight.size() >= sim.bodies().size());
  const double h = num.h, alpha = num.alpha_visc, two_beta = 2.0 * num.beta_visc;
  std::vector<double> row(n, 0.0);
#pragma omp parallel for num_threads(num.threads < 1 ? 1 : num.threads) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const SweepRecord& ri = rec[i];
    double d = 0.0;
    for (std::size_t k = nl.offset[i]; k < nl.offset[i + 1]; ++k) {
      const std::size_t j = nl.index[k];
      if (!shares && j < i) continue;  // a soil pair, taken in the row of its first particle
      const double factor = nl.factor[k];
      if (factor == 0.0) continue;  // a pair in the Verlet skin
      const SweepRecord& rj = rec[j];
      const double rx = ri.x - rj.x, ry = ri.y - rj.y;
      const double vr = (ri.vx - rj.vx) * rx + (ri.vy - rj.vy) * ry;
      if (!(vr < 0.0)) continue;
      const double mu = h * vr / (rx * rx + ry * ry + 0.01 * h * h);
      const double pi = (-alpha * (ri.sound + rj.sound) * mu + two_beta * mu * mu) / (ri.rho + rj.rho);
      const double w = j < n ? soil_weight : pair_weight[p.body[j]];
      d += w * rj.mass * pi * vr * factor;
    }
    row[i] = ri.mass * d;
    if (shares) (*density)[i] = ri.rho * d;  // m_i d over m_i / rho_i
  }
  double total = 0.0;
  for (const double d : row) total += d;
  return total;
}

}  // namespace caldera::sph
