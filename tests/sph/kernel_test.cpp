#include "sph/kernel.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace caldera::sph {
namespace {

TEST(Kernel, TwoDimensionalConstant) {
  for (const double h : {0.006, 1.0, 20.0}) {
    const WendlandC2 w(h);
    EXPECT_DOUBLE_EQ(w.value(0.0), 7.0 / (4.0 * std::numbers::pi * h * h));
    EXPECT_DOUBLE_EQ(w.alpha(), w.value(0.0));
    EXPECT_DOUBLE_EQ(w.support(), 2.0 * h);
  }
}

TEST(Kernel, CompactSupport) {
  const WendlandC2 w(0.006);
  for (const double q : {2.0, 2.0000001, 2.5, 10.0}) {
    EXPECT_EQ(w.value(q * w.h()), 0.0) << q;
    EXPECT_EQ(w.derivative(q * w.h()), 0.0) << q;
    EXPECT_EQ(w.gradient_factor(q * w.h()), 0.0) << q;
  }
  for (const double q : {0.0, 0.5, 1.0, 1.5, 1.999}) {
    EXPECT_GT(w.value(q * w.h()), 0.0) << q;
  }
  // C2 at the edge: the value and slope go to zero continuously.
  EXPECT_LT(w.value(1.9999 * w.h()), 1e-14 * w.alpha());
}

TEST(Kernel, NormalisedOverThePlane) {
  const WendlandC2 w(0.3);
  // Simpson's rule of 2 pi r W(r) over [0, 2h].
  const int n = 20000;
  const double dr = w.support() / n;
  double sum = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double r = k * dr;
    const double weight = (k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    sum += weight * 2.0 * std::numbers::pi * r * w.value(r);
  }
  EXPECT_NEAR(sum * dr / 3.0, 1.0, 1e-12);
}

TEST(Kernel, DerivativeMatchesFiniteDifference) {
  const WendlandC2 w(0.5);
  for (const double q : {0.1, 0.7, 1.3, 1.9}) {
    const double r = q * w.h(), e = 1e-6;
    const double fd = (w.value(r + e) - w.value(r - e)) / (2.0 * e);
    EXPECT_NEAR(w.derivative(r), fd, 1e-7 * w.alpha() / w.h()) << q;
    EXPECT_NEAR(w.gradient_factor(r) * r, w.derivative(r), 1e-12 * w.alpha() / w.h()) << q;
  }
}

// On a square lattice the kernel sums to about one and its gradient sums to zero exactly
// (each neighbour has a mirror image), for the smoothing lengths the project uses.
TEST(Kernel, LatticeSums) {
  const double dx = 0.004;
  for (const double ratio : {1.2, 1.5, 2.0}) {
    const WendlandC2 w(ratio * dx);
    double s = 0.0, gx = 0.0, gy = 0.0, gabs = 0.0;
    for (int i = -6; i <= 6; ++i) {
      for (int j = -6; j <= 6; ++j) {
        const double rx = -i * dx, ry = -j * dx;  // x_i - x_j with x_i at the origin
        const double r = std::hypot(rx, ry);
        s += dx * dx * w.value(r);
        gx += dx * dx * w.gradient_factor(r) * rx;
        gy += dx * dx * w.gradient_factor(r) * ry;
        gabs += dx * dx * std::abs(w.derivative(r));
      }
    }
    EXPECT_NEAR(s, 1.0, 0.02) << ratio;
    EXPECT_LE(std::abs(gx), 1e-14 * gabs) << ratio;
    EXPECT_LE(std::abs(gy), 1e-14 * gabs) << ratio;
  }
}

}  // namespace
}  // namespace caldera::sph
