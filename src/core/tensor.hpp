#pragma once
// Small fixed-size tensors for 2-D plane strain. A symmetric 3x3 tensor has four independent
// components because the xz and yz components vanish; zz is kept (sigma_zz evolves).

#include <cmath>

namespace caldera {

/// Symmetric 3x3 tensor in plane strain: components xx, yy, zz, xy (xz = yz = 0).
struct Sym3 {
  double xx = 0.0, yy = 0.0, zz = 0.0, xy = 0.0;

  constexpr double trace() const { return xx + yy + zz; }
  /// Full double contraction A:B counting xy twice (it stands for xy and yx).
  constexpr double dot(const Sym3& b) const { return xx * b.xx + yy * b.yy + zz * b.zz + 2.0 * xy * b.xy; }
  constexpr Sym3 deviator() const {
    const double m = trace() * (1.0 / 3.0);  // a multiplication: a division's latency is 3-4 times longer
    return {xx - m, yy - m, zz - m, xy};
  }
  /// Frobenius norm sqrt(A:A).
  double norm() const { return std::sqrt(dot(*this)); }

  constexpr Sym3& operator+=(const Sym3& b) {
    xx += b.xx;
    yy += b.yy;
    zz += b.zz;
    xy += b.xy;
    return *this;
  }
  constexpr Sym3& operator-=(const Sym3& b) {
    xx -= b.xx;
    yy -= b.yy;
    zz -= b.zz;
    xy -= b.xy;
    return *this;
  }
  constexpr Sym3& operator*=(double s) {
    xx *= s;
    yy *= s;
    zz *= s;
    xy *= s;
    return *this;
  }
  static constexpr Sym3 identity() { return {1.0, 1.0, 1.0, 0.0}; }
};

constexpr Sym3 operator+(Sym3 a, const Sym3& b) { return a += b; }
constexpr Sym3 operator-(Sym3 a, const Sym3& b) { return a -= b; }
constexpr Sym3 operator*(double s, Sym3 a) { return a *= s; }
constexpr Sym3 operator*(Sym3 a, double s) { return a *= s; }

/// General 2x2 matrix, row-major: [[a, b], [c, d]].
struct Mat2 {
  double a = 0.0, b = 0.0, c = 0.0, d = 0.0;
  constexpr double det() const { return a * d - b * c; }
};

}  // namespace caldera
