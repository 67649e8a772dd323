#include "scene/trapdoor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>

namespace caldera::scene {
namespace {

TEST(TrapdoorScene, LatticeWallsAndTrapdoor) {
  const TrapdoorGeometry g{.L = 0.6, .H = 0.2, .B = 0.2, .dx = 0.004, .h = 0.006, .rho = 1800.0};
  const Scene s = build_trapdoor(g);
  const sph::Particles& p = s.particles;
  EXPECT_EQ(s.boundary_layers, 3);  // 2h = 3 dx
  EXPECT_EQ(p.n_soil, 150u * 50u);
  // Sides: 3 layers x 50 rows each; base: 3 rows under the soil and both side walls.
  EXPECT_EQ(p.size() - p.n_soil, 2u * 3u * 50u + 3u * (150u + 6u));
  std::size_t trapdoor = 0;
  double left = 1e9, right = -1e9;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_DOUBLE_EQ(p.mass[i], 1800.0 * 0.004 * 0.004);
    if (p.is_soil(i)) {
      EXPECT_GT(p.x[i], 0.0);
      EXPECT_LT(p.x[i], g.L);
      EXPECT_GT(p.y[i], 0.0);
      EXPECT_LT(p.y[i], g.H);
      continue;
    }
    const bool outside = p.x[i] < 0.0 || p.x[i] > g.L || p.y[i] < 0.0;
    EXPECT_TRUE(outside) << i;
    if (p.body[i] == s.trapdoor) {
      ++trapdoor;
      left = std::min(left, p.x[i]);
      right = std::max(right, p.x[i]);
      EXPECT_LT(p.y[i], 0.0);
    }
  }
  EXPECT_EQ(trapdoor, 3u * 50u);
  EXPECT_NEAR(left - 0.5 * g.dx, s.trapdoor_left(), 1e-12);
  EXPECT_NEAR(right + 0.5 * g.dx, s.trapdoor_right(), 1e-12);
  EXPECT_DOUBLE_EQ(s.trapdoor_right() - s.trapdoor_left(), g.B);
}

TEST(TrapdoorScene, WallsCoverTheKernelSupport) {
  const TrapdoorGeometry g{.L = 0.1, .H = 0.05, .B = 0.02, .dx = 0.005, .h = 0.01, .rho = 1000.0};
  const Scene s = build_trapdoor(g);
  EXPECT_EQ(s.boundary_layers, 4);  // 2h = 4 dx
  EXPECT_TRUE(s.bodies[s.trapdoor].name == "trapdoor");
}

TEST(TrapdoorScene, SlotWallsLineTheTrapdoorsPath) {
  const TrapdoorGeometry g{
      .L = 0.3, .H = 0.1, .B = 0.1, .dx = 0.005, .h = 0.0075, .rho = 1800.0, .slot_depth = 0.012};
  const Scene s = build_trapdoor(g);
  const sph::Particles& p = s.particles;
  // 3 columns beside each edge, ceil(0.012 / 0.005) = 3 rows below the base's 3 rows.
  std::size_t left = 0, right = 0;
  for (std::size_t i = p.n_soil; i < p.size(); ++i) {
    const std::string& name = s.bodies[p.body[i]].name;
    if (name != "left slot wall" && name != "right slot wall") continue;
    const bool is_left = name == "left slot wall";
    (is_left ? left : right) += 1;
    EXPECT_LT(p.y[i], -3.0 * g.dx);
    EXPECT_GT(p.y[i], -6.0 * g.dx);
    if (is_left) {
      EXPECT_LT(p.x[i], s.trapdoor_left());
      EXPECT_GT(p.x[i], s.trapdoor_left() - 3.0 * g.dx);
    } else {
      EXPECT_GT(p.x[i], s.trapdoor_right());
      EXPECT_LT(p.x[i], s.trapdoor_right() + 3.0 * g.dx);
    }
  }
  EXPECT_EQ(left, 9u);
  EXPECT_EQ(right, 9u);
}

TEST(TrapdoorScene, SlotWallsTakeTheirOwnCondition) {
  TrapdoorGeometry g{
      .L = 0.3, .H = 0.1, .B = 0.1, .dx = 0.005, .h = 0.0075, .rho = 1800.0, .slot_depth = 0.01};
  const auto body = [](const Scene& s, const std::string& name) {
    for (const sph::Body& b : s.bodies) {
      if (b.name == name) return b;
    }
    ADD_FAILURE() << "no body " << name;
    return sph::Body{};
  };
  // Default: no-slip box, free-slip slot.
  Scene s = build_trapdoor(g);
  EXPECT_FALSE(body(s, "base").free_slip);
  EXPECT_FALSE(body(s, "trapdoor").free_slip);
  EXPECT_TRUE(body(s, "left slot wall").free_slip);
  EXPECT_TRUE(body(s, "right slot wall").free_slip);
  g.free_slip = true;
  g.slot_free_slip = false;
  s = build_trapdoor(g);
  EXPECT_TRUE(body(s, "left wall").free_slip);
  EXPECT_FALSE(body(s, "left slot wall").free_slip);
  EXPECT_FALSE(body(s, "right slot wall").free_slip);
}

TEST(TrapdoorScene, SideWallsRiseAboveTheSoilWhenAsked) {
  TrapdoorGeometry g{.L = 0.6, .H = 0.2, .B = 0.2, .dx = 0.004, .h = 0.006, .rho = 1800.0};
  const Scene flush = build_trapdoor(g);
  g.wall_above = 0.012;  // three rows
  const Scene taller = build_trapdoor(g);
  EXPECT_EQ(taller.particles.n_soil, flush.particles.n_soil);
  EXPECT_EQ(taller.particles.size(), flush.particles.size() + 2u * 3u * 3u);
  double top_left = 0.0, top_right = 0.0;
  for (std::size_t i = taller.particles.n_soil; i < taller.particles.size(); ++i) {
    if (taller.particles.body[i] == 1) top_left = std::max(top_left, taller.particles.y[i]);
    if (taller.particles.body[i] == 2) top_right = std::max(top_right, taller.particles.y[i]);
  }
  EXPECT_NEAR(top_left, 0.2 + 0.012 - 0.002, 1e-12);
  EXPECT_NEAR(top_right, 0.2 + 0.012 - 0.002, 1e-12);
}

TEST(TrapdoorScene, AJitteredStartIsBoundedMirroredAndFixedBySeed) {
  TrapdoorGeometry g{.L = 0.6, .H = 0.2, .B = 0.2, .dx = 0.004, .h = 0.006, .rho = 1800.0};
  const Scene lattice = build_trapdoor(g);
  g.jitter = 0.1;
  const Scene a = build_trapdoor(g), again = build_trapdoor(g);
  g.jitter_seed = 2;
  const Scene other = build_trapdoor(g);
  const sph::Particles &p = a.particles, &q = lattice.particles;
  ASSERT_EQ(p.size(), q.size());
  const std::size_t columns = 150, rows = 50;
  double largest = 0.0, moved_by_seed = 0.0;
  std::set<double> shifts_x;
  std::size_t same_shift = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p.x[i], again.particles.x[i]);
    EXPECT_EQ(p.y[i], again.particles.y[i]);
    if (!p.is_soil(i)) {  // the walls stay on the lattice
      EXPECT_EQ(p.x[i], q.x[i]);
      EXPECT_EQ(p.y[i], q.y[i]);
      continue;
    }
    const double u = p.x[i] - q.x[i], v = p.y[i] - q.y[i];
    EXPECT_LE(std::abs(u), 0.1 * g.dx);
    EXPECT_LE(std::abs(v), 0.1 * g.dx);
    largest = std::max({largest, std::abs(u), std::abs(v)});
    shifts_x.insert(u);
    same_shift += u == v;
    moved_by_seed = std::max(moved_by_seed, std::abs(other.particles.x[i] - p.x[i]));
    // The particle that started at the mirror site sits at the mirror position.
    const std::size_t row = i / columns, col = i % columns, mirror = row * columns + (columns - 1 - col);
    EXPECT_NEAR(p.x[mirror], g.L - p.x[i], 1e-14);
    EXPECT_EQ(p.y[mirror], p.y[i]);
  }
  EXPECT_GT(largest, 0.09 * g.dx);  // the pattern uses its range
  EXPECT_GT(moved_by_seed, 0.05 * g.dx);
  EXPECT_EQ(p.n_soil, columns * rows);
  // Each particle draws its own shift (not one shift for the whole soil), x apart from y.
  EXPECT_GT(shifts_x.size(), p.n_soil / 4) << "distinct x shifts";
  EXPECT_LT(same_shift, p.n_soil / 100) << "particles shifted equally in x and y";

  // A half box is the full box's left half.
  g.jitter_seed = 1;
  g.half = true;
  const Scene half = build_trapdoor(g);
  ASSERT_EQ(half.particles.n_soil, columns / 2 * rows);
  for (std::size_t k = 0; k < half.particles.n_soil; ++k) {
    const std::size_t row = k / (columns / 2), col = k % (columns / 2);
    EXPECT_EQ(half.particles.x[k], p.x[row * columns + col]);
    EXPECT_EQ(half.particles.y[k], p.y[row * columns + col]);
  }
  g.jitter = 0.5;
  EXPECT_THROW(build_trapdoor(g), std::invalid_argument);
  g.jitter = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(build_trapdoor(g), std::invalid_argument);
}

TEST(TrapdoorScene, RefusesInconsistentGeometry) {
  EXPECT_THROW(build_trapdoor({.L = 0.1, .H = 0.05, .B = 0.1, .dx = 0.005}), std::invalid_argument);
  EXPECT_THROW(build_trapdoor({.L = 0.1, .H = 0.05, .B = 0.025, .dx = 0.005}), std::invalid_argument);
}

}  // namespace
}  // namespace caldera::scene
