#pragma once
// The constitutive interface: (stress, strain increment, named state variables) -> new stress.
// A model declares its state variables by name, so checkpoints and outputs store any model's
// state without model-specific code.

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/tensor.hpp"

namespace caldera::material {

/// Isotropic elastic moduli; every model here has a linear elastic part.
struct ElasticModuli {
  double K = 0.0;  ///< bulk modulus (Pa)
  double G = 0.0;  ///< shear modulus (Pa)

  static ElasticModuli from_young_poisson(double E, double nu) {
    return {E / (3.0 * (1.0 - 2.0 * nu)), E / (2.0 * (1.0 + nu))};
  }
  /// P-wave (constrained) modulus K + 4G/3.
  double p_wave() const { return K + 4.0 * G / 3.0; }
  /// Hooke's law for an increment: K tr(de) 1 + 2G dev(de) (Eq. 28).
  Sym3 stress_increment(const Sym3& de) const {
    const Sym3 dev = de.deviator();
    const double p = K * de.trace();
    return {p + 2.0 * G * dev.xx, p + 2.0 * G * dev.yy, p + 2.0 * G * dev.zz, 2.0 * G * dev.xy};
  }
  /// Elastic strain energy density of a stress state: p^2/(2K) + s:s/(4G).
  double energy_density(const Sym3& s) const {
    const double p = s.trace() / 3.0;
    const Sym3 d = s.deviator();
    return p * p / (2.0 * K) + d.dot(d) / (4.0 * G);
  }
};

/// Many material points in arrays, for Material::update_points: point i's stress
/// (sxx[i], syy[i], szz[i], sxy[i]) and its state variables (state[i * n_state], ...) are
/// updated in place for the strain increment dt (dxx[i], dyy[i], 0, dxy[i]).
struct PointArrays {
  double* sxx;
  double* syy;
  double* szz;
  double* sxy;
  const double* dxx;
  const double* dyy;
  const double* dxy;
  double dt;
  double* state;
  std::size_t n_state;
};

/// update() of points [first, last) of `a`, in index order, by a model M whose update() the
/// compiler may inline (a final class, in the translation unit that defines its update).
template <class M>
void update_each(const M& model, const PointArrays& a, std::size_t first, std::size_t last) {
  for (std::size_t i = first; i < last; ++i) {
    const Sym3 de{a.dxx[i] * a.dt, a.dyy[i] * a.dt, 0.0, a.dxy[i] * a.dt};
    const Sym3 s = model.update({a.sxx[i], a.syy[i], a.szz[i], a.sxy[i]}, de,
                                std::span<double>(a.state + i * a.n_state, a.n_state));
    a.sxx[i] = s.xx;
    a.syy[i] = s.yy;
    a.szz[i] = s.zz;
    a.sxy[i] = s.xy;
  }
}

class Material {
 public:
  virtual ~Material() = default;

  virtual std::string_view name() const = 0;
  /// Names of the per-point state variables, in storage order (empty for elasticity).
  virtual std::vector<std::string> state_variables() const = 0;
  /// Units of the state variables, same order ("" for dimensionless; the default).
  virtual std::vector<std::string> state_units() const {
    return std::vector<std::string>(state_variables().size());
  }
  /// Initial values of the state variables of a fresh point (same order).
  virtual std::vector<double> initial_state() const = 0;
  virtual ElasticModuli moduli() const = 0;

  /// Advances one material point: `stress` (already rotated by the Jaumann terms) plus the
  /// response to the strain increment `de` (de_zz = 0 in plane strain). Updates `state` in place.
  virtual Sym3 update(const Sym3& stress, const Sym3& de, std::span<double> state) const = 0;

  /// update() of points [first, last), in index order, with the same results; a model
  /// overrides it to spare a virtual call, and the passing of its arguments, per point.
  virtual void update_points(const PointArrays& a, std::size_t first, std::size_t last) const {
    update_each(*this, a, first, last);
  }
};

}  // namespace caldera::material
