#include "sph/neighbours.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace caldera::sph {
namespace {

Particles random_particles(std::size_t n_soil, std::size_t n_boundary, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 0.1);
  Particles p;
  for (std::size_t i = 0; i < n_soil; ++i) p.add(u(rng), u(rng), 1.0, 1.0, kSoil);
  for (std::size_t i = 0; i < n_boundary; ++i) p.add(u(rng), u(rng) - 0.01, 1.0, 1.0, 1);
  return p;
}

TEST(Neighbours, MatchBruteForceInCellOrder) {
  const Particles p = random_particles(600, 150, 7);
  const WendlandC2 kernel(0.004);
  NeighbourSearch search;
  NeighbourList list;
  search.build(p, kernel, 2, list);
  ASSERT_EQ(list.offset.size(), p.size() + 1);
  const double r2max = kernel.support() * kernel.support();
  for (std::size_t i = 0; i < p.size(); ++i) {
    std::vector<std::uint32_t> expected;
    for (std::size_t j = 0; j < p.size(); ++j) {
      if (j == i || (!p.is_soil(i) && !p.is_soil(j))) continue;
      const double rx = p.x[i] - p.x[j], ry = p.y[i] - p.y[j];
      if (rx * rx + ry * ry < r2max) expected.push_back(static_cast<std::uint32_t>(j));
    }
    std::vector<std::uint32_t> got(list.index.begin() + static_cast<std::ptrdiff_t>(list.offset[i]),
                                   list.index.begin() + static_cast<std::ptrdiff_t>(list.offset[i + 1]));
    for (std::size_t k = list.offset[i]; k < list.offset[i + 1]; ++k) {
      const std::size_t j = list.index[k];
      const double rx = p.x[i] - p.x[j], ry = p.y[i] - p.y[j];
      const double r = std::sqrt(rx * rx + ry * ry);
      EXPECT_EQ(list.factor[k], kernel.gradient_factor(r));
    }
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, expected) << "particle " << i;
  }
}

TEST(Neighbours, ListIsTheSameOnOneAndTwoThreads) {
  const Particles p = random_particles(800, 100, 11);
  const WendlandC2 kernel(0.005);
  NeighbourSearch search;
  NeighbourList one, two;
  search.build(p, kernel, 1, one);
  search.build(p, kernel, 2, two);
  EXPECT_EQ(one.offset, two.offset);
  EXPECT_EQ(one.index, two.index);
  EXPECT_EQ(one.factor, two.factor);
}

TEST(Neighbours, CellOrderKeepsSoilFirstAndIsAPermutation) {
  Particles p = random_particles(300, 80, 3);
  NeighbourSearch search;
  const std::vector<std::uint32_t> order = search.cell_order(p, 0.01);
  ASSERT_EQ(order.size(), p.size());
  std::vector<std::uint32_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t k = 0; k < sorted.size(); ++k) EXPECT_EQ(sorted[k], k);
  for (std::size_t k = 0; k < order.size(); ++k) EXPECT_EQ(order[k] < p.n_soil, k < p.n_soil);
  const std::vector<std::uint32_t> ids_before = p.id;
  const std::vector<double> x_before = p.x;
  p.permute(order);
  for (std::size_t k = 0; k < order.size(); ++k) {
    EXPECT_EQ(p.id[k], ids_before[order[k]]);
    EXPECT_EQ(p.x[k], x_before[order[k]]);
  }
}

}  // namespace
}  // namespace caldera::sph
