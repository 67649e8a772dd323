#pragma once
// What the artificial viscosity (Eq. A.9 of Mullet, Segall & Favero Neto 2023) takes out of the
// particles' motion: a diagnostic read from a step just taken, never part of one.

#include <vector>

#include "sph/simulation.hpp"

namespace caldera::sph {

/// The power (W per metre of thickness) that the artificial viscosity dissipated in the last
/// step, from the records and kernel factors that step's momentum read. The viscous part of
/// the momentum sum, a_i = -sum_j m_j Pi_ij grad_i W_ij, and its reaction on the walls take out
///   D = sum over pairs of m_i m_j Pi_ij (v_ij . x_ij) F(r_ij) >= 0
/// (Pi_ij > 0 only where v_ij . x_ij < 0, and F < 0): for a pair of soil particles D is
/// -m_i v_i . a_i - m_j v_j . a_j of that pair's terms. Each soil row sums its
/// own neighbours: a pair of two soil particles once, in the row of the first, and a pair with a
/// boundary particle of body b, weighted by `pair_weight[b]` (1 for a wall, whose particles have
/// no rows; 1/2 for a half box's mirror wall, whose pairs stand for the full box's pairs across
/// the centre line, of which the mirror factor would count each twice). The rows are summed in
/// index order, so the result does not depend on the thread count. Zero before the first step.
///
/// With `density`, it also fills density[i] for every particle with soil particle i's share
/// of D per unit of its volume m_i/rho_i (W/m^3): half of each soil pair, and each pair with a
/// boundary particle at its weight (all of a wall's, half of a mirror's, whose other half is
/// the mirror image's); 0 for the boundary particles. That visits every soil pair twice, so
/// it costs twice the plain sum; the total it returns is then the sum of the shares.
double viscous_power(const Simulation& sim, const std::vector<double>& pair_weight,
                     std::vector<double>* density = nullptr);

}  // namespace caldera::sph
