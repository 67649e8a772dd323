#pragma once
// The SPH operators of one step, each a gather over the neighbour list: particle i sums its
// own neighbours in list order and writes only its own outputs, so results do not depend on
// how particles are split between threads.

#include <vector>

#include "sph/neighbours.hpp"
#include "sph/particles.hpp"
#include "sph/simulation.hpp"

namespace caldera::sph::ops {

/// Volume m/rho, 1/rho and the numerical sound speed sqrt(E/rho) of every particle.
void particle_quantities(const Particles& p, const Numerics& num, StepFields& f);
/// The same for particles [first, last) only, on the calling thread (`f` already sized).
void particle_quantities(const Particles& p, const Numerics& num, StepFields& f, std::size_t first,
                         std::size_t last);

/// Velocity gradient with the kernel gradient correction (Eqs. A.11-A.12):
///   G_i = sum_j V_j (v_j - v_i) (x) grad_i W_ij,  M_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij,
///   grad v_i = G_i M_i^-1,  d = sym(grad v),  omega = skew(grad v),
/// and continuity (Eq. 20) with the corrected gradient: drho_i/dt = sum_j m_j v_ij . M_i^-T grad_i W_ij.
/// Fills f.dxx, f.dyy, f.dxy, f.wxy and f.drho for soil particles.
void velocity_gradient(const Particles& p, const NeighbourList& nl, const Numerics& num, StepFields& f);

/// Momentum (Eq. 19 with A.8-A.10), with the uncorrected kernel gradient so that momentum is
/// conserved: a_i = sum_j m_j [(sigma_i + sigma_j)/(rho_i rho_j) - Pi_ij 1] . grad_i W_ij + g - c v_i,
/// plus the boundary particles' repulsion where Numerics::repulsion is on.
/// Fills f.ax, f.ay for soil particles.
void momentum(const Particles& p, const NeighbourList& nl, const Numerics& num, StepFields& f);

/// velocity_gradient and momentum in one sweep over the neighbours, eight pairs at a time: each
/// sum is kept as eight lane sums, added as ((0 + 1) + (2 + 3)) + ((4 + 5) + (6 + 7)) at the
/// end, so the results differ from the one-pair-at-a-time gathers above by round-off only, and
/// never depend on the thread count or the instruction set. It computes the soil rows' factors F(r) from the
/// current positions, as NeighbourSearch::update_factors would (the same bits), and stores them in the list
/// (with Numerics::pair_factors it reads those, and the viscosity, that pair_terms stored); M is summed once
/// for its two equal off-diagonal entries.
void soil_rates(const Particles& p, NeighbourList& nl, const Numerics& num, StepFields& f);
/// Each pair's factor F(r) and, with `viscosity`, its artificial viscosity Pi_ij (Eq. A.9; 0
/// where the pair does not approach), computed once from the particles' records in the soil
/// sweep's operations and stored in both of the pair's entries (NeighbourList::factor and visc,
/// through the pair index of NeighbourSearch::pair_up): the numbers each row's sweep would
/// compute, to the bit, since both are symmetric in i and j. With Numerics::pair_factors the
/// step calls this in place of NeighbourSearch::update_factors, once the boundary particles'
/// records are filled, and the soil sweep and boundary_forces read them.
void pair_terms(const Particles& p, const Numerics& num, NeighbourList& nl, const StepFields& f,
                bool viscosity);

/// Which of the soil sweep's sums a pass computes: all of them (the paper's step, one pass), or
/// the kinematics and the momentum in two passes over the same positions (the symplectic step,
/// Integrator::kSymplectic): kKinematics computes and stores the factors F(r) (or, with
/// Numerics::pair_factors, reads those of pair_terms) and fills d, omega and drho; kMomentum
/// reads the factors back and fills a. Each part gives the same
/// bits as kAll does for its outputs from the same records.
enum class SweepPart { kAll, kKinematics, kMomentum };

/// soil_rates for the soil rows [first, last) only, on the calling thread (`f` filled by
/// particle_quantities and the boundary extrapolation).
void soil_rows(const Particles& p, NeighbourList& nl, const Numerics& num, StepFields& f, std::size_t first,
               std::size_t last, SweepPart part = SweepPart::kAll);

/// Opens the contact of every boundary particle of a separating body (Body::separates) whose
/// force on the soil, from the particles' records as they are, would pull the soil towards the
/// body: its record's mass and volume become zero for the rest of the step, so that the soil's
/// sweeps leave it out. The symplectic step calls it before its kinematics sweep, so that an
/// open particle is out of both of the step's sweeps; boundary_forces opens the others.
void open_contacts(const Particles& p, const NeighbourList& nl, const std::vector<Body>& bodies,
                   const Numerics& num, StepFields& f);

/// The force the soil exerts on each boundary particle (the negative of its share in the
/// momentum sums above) and, summed in index order, on each body (Body::fx, fy). It reads the
/// particles' values from their records, as the soil sweep does. A particle of a separating
/// body whose pairs' force pulls it into the soil, or whose contact open_contacts opened, gets
/// only the repulsion's reaction, and its record's mass and volume become zero, so that the
/// soil's momentum sweep that follows leaves it out too.
/// With `stored_viscosity` each pair's Pi_ij is read from the list (pair_terms).
void boundary_forces(const Particles& p, const NeighbourList& nl, std::vector<Body>& bodies,
                     const Numerics& num, StepFields& f, bool stored_viscosity = false);

/// Smallest det(M) for which the correction is applied (det M is about 1 inside the soil,
/// about 0.5 at a flat free surface and 0.25 at a free corner).
inline constexpr double kMinCorrectionDet = 0.05;

/// Inverse of the correction matrix M, or the identity where the correction is off or M is
/// too close to singular (a particle with too few neighbours): then the plain gradient is used.
/// Inline, for both sweeps (operators.cpp and operators_simd.cpp) to inline it in their rows.
inline Mat2 correction_inverse(const Mat2& m, bool enabled) {
  const double det = m.det();
  if (!enabled || !(det > kMinCorrectionDet)) return {1.0, 0.0, 0.0, 1.0};
  const double inv = 1.0 / det;
  return {m.d * inv, -m.b * inv, -m.c * inv, m.a * inv};
}

}  // namespace caldera::sph::ops
