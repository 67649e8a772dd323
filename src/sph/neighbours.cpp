#include "sph/neighbours.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/error.hpp"
#include "sph/parallel.hpp"

namespace caldera::sph {

std::size_t NeighbourSearch::cell_of(double px, double py) const {
  const auto cx = static_cast<std::size_t>((px - x0_) * inv_cell_);
  const auto cy = static_cast<std::size_t>((py - y0_) * inv_cell_);
  return std::min(cy, ny_ - 1) * nx_ + std::min(cx, nx_ - 1);
}

void NeighbourSearch::bin(const std::vector<double>& x, const std::vector<double>& y, double cell_size) {
  const std::size_t n = x.size();
  if (n == 0) throw std::logic_error("NeighbourSearch: no particles");
  double xmin = x[0], xmax = x[0], ymin = y[0], ymax = y[0];
  for (std::size_t i = 1; i < n; ++i) {
    xmin = std::min(xmin, x[i]);
    xmax = std::max(xmax, x[i]);
    ymin = std::min(ymin, y[i]);
    ymax = std::max(ymax, y[i]);
  }
  if (!std::isfinite(xmin + xmax + ymin + ymax)) {
    throw RunError("neighbour search: a particle position is not finite (the run blew up)");
  }
  x0_ = xmin;
  y0_ = ymin;
  inv_cell_ = 1.0 / cell_size;
  const double ex = std::floor((xmax - xmin) * inv_cell_) + 1.0;
  const double ey = std::floor((ymax - ymin) * inv_cell_) + 1.0;
  if (ex * ey > 4.0 * static_cast<double>(n) + 1e6) {
    // Particles scattered far apart (a blown-up run): a dense grid would exhaust memory.
    throw RunError("neighbour search: particles are spread over too many cells (the run blew up)");
  }
  nx_ = static_cast<std::size_t>(ex);
  ny_ = static_cast<std::size_t>(ey);
  const std::size_t ncell = nx_ * ny_;
  cell_start_.assign(ncell + 1, 0);
  std::vector<std::uint32_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    key[i] = static_cast<std::uint32_t>(cell_of(x[i], y[i]));
    ++cell_start_[key[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_items_.resize(n);
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) cell_items_[fill[key[i]]++] = static_cast<std::uint32_t>(i);
}

std::vector<std::uint32_t> NeighbourSearch::cell_order(const Particles& p, double cell_size) {
  bin(p.x, p.y, cell_size);
  std::vector<std::uint32_t> order;
  order.reserve(p.size());
  // cell_items_ lists particles by cell and by index within a cell: take soil first, then the rest.
  for (const std::uint32_t i : cell_items_) {
    if (i < p.n_soil) order.push_back(i);
  }
  for (const std::uint32_t i : cell_items_) {
    if (i >= p.n_soil) order.push_back(i);
  }
  return order;
}

void NeighbourSearch::build(const Particles& p, const WendlandC2& kernel, int threads, NeighbourList& out) {
  build_pairs(p.x, p.y, p.n_soil, kernel.support(), threads, out);
  update_factors(p, kernel, threads, out);
}

void NeighbourSearch::build_pairs(const std::vector<double>& x, const std::vector<double>& y, std::size_t n_soil,
                                  double radius, int threads, NeighbourList& out) {
  bin(x, y, radius);
  const std::size_t n = x.size();
  const double r2max = radius * radius;
  out.offset.assign(n + 1, 0);
  const int nthreads = std::max(threads, 1);

#pragma omp parallel num_threads(nthreads)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto nt = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t begin = n * t / nt;
    const std::size_t end = n * (t + 1) / nt;
    // Each thread lists its rows into a vector of its own, then copies it into place. The
    // vector is freed afterwards: with a Verlet list builds are rare, and a million particles'
    // spare copy of the list would be 100 MB.
    std::vector<std::uint32_t> idx;
    idx.reserve((end - begin) * 32);
    for (std::size_t i = begin; i < end; ++i) {
      const double xi = x[i], yi = y[i];
      const bool soil = i < n_soil;
      const auto cx =
          static_cast<std::ptrdiff_t>(std::min(static_cast<std::size_t>((xi - x0_) * inv_cell_), nx_ - 1));
      const auto cy =
          static_cast<std::ptrdiff_t>(std::min(static_cast<std::size_t>((yi - y0_) * inv_cell_), ny_ - 1));
      std::size_t count = 0;
      for (std::ptrdiff_t gy = std::max<std::ptrdiff_t>(cy - 1, 0);
           gy <= std::min<std::ptrdiff_t>(cy + 1, static_cast<std::ptrdiff_t>(ny_) - 1); ++gy) {
        for (std::ptrdiff_t gx = std::max<std::ptrdiff_t>(cx - 1, 0);
             gx <= std::min<std::ptrdiff_t>(cx + 1, static_cast<std::ptrdiff_t>(nx_) - 1); ++gx) {
          const std::size_t c = static_cast<std::size_t>(gy) * nx_ + static_cast<std::size_t>(gx);
          for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
            const std::uint32_t j = cell_items_[k];
            if (j == i || (!soil && j >= n_soil)) continue;
            const double rx = xi - x[j], ry = yi - y[j];
            if (rx * rx + ry * ry >= r2max) continue;
            idx.push_back(j);
            ++count;
          }
        }
      }
      out.offset[i + 1] = count;
    }
#pragma omp barrier
#pragma omp single
    {
      for (std::size_t i = 0; i < n; ++i) out.offset[i + 1] += out.offset[i];
      out.index.resize(out.offset[n]);
      out.factor.resize(out.offset[n]);
      // The pair index and the stored viscosities belong to the old list; freed, so that a run
      // switched back to per-row factors does not keep them.
      std::vector<double>().swap(out.visc);
      std::vector<std::size_t>().swap(out.pair_offset);
      std::vector<std::uint32_t>().swap(out.here);
      std::vector<std::uint32_t>().swap(out.there);
      out.paired = false;
    }
    if (!idx.empty()) {
      std::memcpy(out.index.data() + out.offset[begin], idx.data(), idx.size() * sizeof(std::uint32_t));
    }
  }
}

void NeighbourSearch::pair_up(std::size_t n_soil, int threads, NeighbourList& out) {
  if (out.pairs() > std::numeric_limits<std::uint32_t>::max()) {
    throw std::length_error("neighbour list: too many entries for 32-bit pair indices");
  }
  const auto owns = [&](std::size_t i, std::uint32_t j) { return j > i; };  // boundary j > every soil i
  out.pair_offset.assign(n_soil + 1, 0);
  parallel_for(0, n_soil, threads, [&](std::size_t i) {
    std::size_t count = 0;
    for (std::size_t k = out.offset[i]; k < out.offset[i + 1]; ++k) count += owns(i, out.index[k]) ? 1 : 0;
    out.pair_offset[i + 1] = count;
  });
  for (std::size_t i = 0; i < n_soil; ++i) out.pair_offset[i + 1] += out.pair_offset[i];
  const std::size_t total = out.pair_offset[n_soil];
  if (2 * total != out.pairs()) {
    throw std::logic_error("neighbour list: " + std::to_string(out.pairs()) + " entries are not twice the " +
                           std::to_string(total) + " pairs of the soil rows");
  }
  out.here.resize(total);
  out.there.resize(total);
  std::size_t unmatched = 0;
#pragma omp parallel for num_threads(std::max(threads, 1)) schedule(static) reduction(+ : unmatched)
  for (std::size_t i = 0; i < n_soil; ++i) {
    std::size_t u = out.pair_offset[i];
    for (std::size_t k = out.offset[i]; k < out.offset[i + 1]; ++k) {
      const std::uint32_t j = out.index[k];
      if (!owns(i, j)) continue;
      std::size_t m = out.offset[j];
      while (m < out.offset[j + 1] && out.index[m] != i) ++m;
      unmatched += m == out.offset[j + 1] ? 1 : 0;
      out.here[u] = static_cast<std::uint32_t>(k);
      out.there[u] = static_cast<std::uint32_t>(m);
      ++u;
    }
  }
  if (unmatched != 0) {
    throw std::logic_error("neighbour list: " + std::to_string(unmatched) +
                           " pairs are listed in one row only");
  }
  out.paired = true;
}

void NeighbourSearch::update_factors(const Particles& p, const WendlandC2& kernel, int threads, NeighbourList& out,
                                     std::size_t first_row) {
  const std::size_t n = p.size();
  const auto cost = [&](std::size_t i) { return static_cast<double>(out.offset[i]) + static_cast<double>(i); };
  parallel_rows(first_row, n, threads, cost, [&](std::size_t i) {
    const double xi = p.x[i], yi = p.y[i];
    for (std::size_t k = out.offset[i]; k < out.offset[i + 1]; ++k) {
      const std::uint32_t j = out.index[k];
      const double rx = xi - p.x[j], ry = yi - p.y[j];
      out.factor[k] = kernel.gradient_factor(std::sqrt(rx * rx + ry * ry));
    }
  });
}

}  // namespace caldera::sph
