#pragma once
// Linear isotropic elasticity (Eq. 28 of Mullet, Segall & Favero Neto 2023):
//   d sigma = K tr(d eps) 1 + 2G dev(d eps).

#include "material/material.hpp"

namespace caldera::material {

class Elastic final : public Material {
 public:
  Elastic(double E, double nu) : moduli_(ElasticModuli::from_young_poisson(E, nu)) {}

  std::string_view name() const override { return "elastic"; }
  std::vector<std::string> state_variables() const override { return {}; }
  std::vector<double> initial_state() const override { return {}; }
  ElasticModuli moduli() const override { return moduli_; }
  Sym3 update(const Sym3& stress, const Sym3& de, std::span<double>) const override {
    return stress + moduli_.stress_increment(de);
  }
  void update_points(const PointArrays& a, std::size_t first, std::size_t last) const override {
    update_each(*this, a, first, last);
  }

 private:
  ElasticModuli moduli_;
};

}  // namespace caldera::material
