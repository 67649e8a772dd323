#pragma once
// The Wendland C2 kernel in two dimensions (Wendland 1995), support radius 2h:
//   W(r, h) = 7 / (4 pi h^2) (1 - q/2)^4 (1 + 2q),  q = r/h <= 2.

#include <numbers>

namespace caldera::sph {

class WendlandC2 {
 public:
  explicit constexpr WendlandC2(double h)
      : h_(h),
        inv_h_(1.0 / h),
        half_inv_h_(0.5 / h),
        alpha_(7.0 / (4.0 * std::numbers::pi * h * h)),
        gradient_scale_(-5.0 * alpha_ * inv_h_ * inv_h_) {}

  constexpr double h() const { return h_; }
  constexpr double support() const { return 2.0 * h_; }
  /// The normalisation constant 7/(4 pi h^2), equal to W(0).
  constexpr double alpha() const { return alpha_; }

  constexpr double value(double r) const {
    const double q = r * inv_h_;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    const double t2 = t * t;
    return alpha_ * t2 * t2 * (1.0 + 2.0 * q);
  }

  /// dW/dr = -5 alpha q (1 - q/2)^3 / h.
  constexpr double derivative(double r) const {
    const double q = r * inv_h_;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    return -5.0 * alpha_ * q * t * t * t * inv_h_;
  }

  /// (dW/dr) / r = -5 alpha (1 - q/2)^3 / h^2, finite at r = 0: the gradient is
  /// grad_i W_ij = F(r) (x_i - x_j). The soil sweep evaluates it in these same operations.
  constexpr double gradient_factor(double r) const {
    const double half_q = r * half_inv_h_;
    if (half_q >= 1.0) return 0.0;
    const double t = 1.0 - half_q;
    return gradient_scale_ * (t * t * t);
  }
  constexpr double half_inv_h() const { return half_inv_h_; }
  /// -5 alpha / h^2, the factor F at r = 0.
  constexpr double gradient_scale() const { return gradient_scale_; }

 private:
  double h_;
  double inv_h_;
  double half_inv_h_;
  double alpha_;
  double gradient_scale_;
};

}  // namespace caldera::sph
