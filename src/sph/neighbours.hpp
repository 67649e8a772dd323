#pragma once
// Cell-linked-list neighbour search. Cells are squares of the kernel support 2h laid over the
// particles' bounding box; each particle's neighbours are gathered from the 3x3 block of cells
// around it, in a fixed order (cell rows bottom to top, cells left to right, particles by
// index), so every sum over neighbours is independent of the number of threads.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "sph/kernel.hpp"
#include "sph/particles.hpp"

namespace caldera::sph {

/// Compressed rows: the neighbours of particle i are entries [offset[i], offset[i+1]).
/// A soil particle's row holds every particle within 2h (soil and boundary); a boundary
/// particle's row holds only soil particles (it needs them for its stress extrapolation).
struct NeighbourList {
  std::vector<std::size_t> offset;
  std::vector<std::uint32_t> index;
  std::vector<double> factor;  ///< F(r_ij) = W'(r_ij)/r_ij, so grad_i W_ij = F (x_i - x_j)
  std::vector<double> visc;    ///< Pi_ij of each entry, where ops::pair_terms computes it (else empty)

  /// Each pair once (NeighbourSearch::pair_up, for Numerics::pair_factors): the pairs of soil
  /// row i are [pair_offset[i], pair_offset[i+1]), those of its entries whose particle j is a
  /// boundary particle or a soil particle after i; pair u is entry here[u] of row i and entry
  /// there[u] of row j, the one that lists i. Every entry of the list is one of the two.
  /// Emptied by every build; `paired` says whether they belong to the current list.
  std::vector<std::size_t> pair_offset;
  std::vector<std::uint32_t> here, there;
  bool paired = false;

  std::size_t pairs() const { return index.size(); }
};

class NeighbourSearch {
 public:
  /// Rebuilds `out` for the particles' current positions: the pairs within the kernel's
  /// support, with their factors.
  void build(const Particles& p, const WendlandC2& kernel, int threads, NeighbourList& out);

  /// Lists the pairs closer than `radius` for the positions x, y (a soil row: soil and
  /// boundary particles; a boundary row: soil only), in the fixed order; leaves the factors to
  /// update_factors. With radius = support + skin the list stays complete until some particle
  /// has moved skin/2 (a Verlet list).
  void build_pairs(const std::vector<double>& x, const std::vector<double>& y, std::size_t n_soil, double radius,
                   int threads, NeighbourList& out);

  /// Fills `out`'s pair index (NeighbourList::here, there) from its rows. The rows list each
  /// other symmetrically (the same distance test both ways), so every pair is found twice;
  /// throws std::logic_error if one is not.
  static void pair_up(std::size_t n_soil, int threads, NeighbourList& out);

  /// Sets the factor F(r) of every listed pair in rows [first_row, n) for the particles' current
  /// positions; pairs beyond the support get exactly 0, so they add nothing to any sum.
  static void update_factors(const Particles& p, const WendlandC2& kernel, int threads, NeighbourList& out,
                             std::size_t first_row = 0);

  /// The permutation that sorts particles by cell (row-major), stably, soil and boundary
  /// particles each in their own range. Feed it to Particles::permute.
  std::vector<std::uint32_t> cell_order(const Particles& p, double cell_size);

 private:
  void bin(const std::vector<double>& x, const std::vector<double>& y, double cell_size);
  std::size_t cell_of(double px, double py) const;

  double x0_ = 0.0, y0_ = 0.0, inv_cell_ = 1.0;
  std::size_t nx_ = 0, ny_ = 0;
  std::vector<std::uint32_t> cell_start_;  // size nx*ny + 1
  std::vector<std::uint32_t> cell_items_;  // particle indices, grouped by cell, by index within
};

}  // namespace caldera::sph
