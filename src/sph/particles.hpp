#pragma once
// Particles as a structure of arrays. Soil particles occupy [0, n_soil); boundary (dummy)
// particles follow. Every per-particle array is visited by for_each_array, so sorting,
// checkpoints and outputs handle new arrays without further code.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/tensor.hpp"

namespace caldera::sph {

/// Index of the body a particle belongs to: 0 is the soil, others are rigid boundary bodies.
using BodyId = std::uint8_t;
inline constexpr BodyId kSoil = 0;

struct Particles {
  std::size_t n_soil = 0;

  std::vector<double> x, y;                // position (m)
  std::vector<double> vx, vy;              // velocity (m/s)
  std::vector<double> mass;                // per unit thickness (kg/m)
  std::vector<double> rho;                 // density (kg/m^3)
  std::vector<double> sxx, syy, szz, sxy;  // Cauchy stress, tension positive (Pa)
  std::vector<double> exx, eyy, exy;       // accumulated total strain (Eq. A.6); ezz = 0
  std::vector<BodyId> body;                // kSoil or a boundary body
  std::vector<std::uint32_t> id;           // identity: the index at creation, kept through sorting

  /// Material state variables, particle-major: state[i * n_state + k].
  std::size_t n_state = 0;
  std::vector<std::string> state_names;
  std::vector<std::string> state_units;  ///< same order; "" for dimensionless
  std::vector<double> state;

  std::size_t size() const { return x.size(); }
  bool is_soil(std::size_t i) const { return i < n_soil; }

  Sym3 stress(std::size_t i) const { return {sxx[i], syy[i], szz[i], sxy[i]}; }
  void set_stress(std::size_t i, const Sym3& s) {
    sxx[i] = s.xx;
    syy[i] = s.yy;
    szz[i] = s.zz;
    sxy[i] = s.xy;
  }

  /// Appends one particle (all fields zero except those given); soil particles must all be added
  /// before the first boundary particle.
  void add(double px, double py, double m, double density, BodyId b);

  /// Declares the material's state variables and sizes `state` (zero-filled). `units` may be
  /// empty (all dimensionless).
  void set_state_variables(std::vector<std::string> names, std::vector<std::string> units = {});

  /// Calls f(name, vector) for every per-particle double array with one value per particle.
  template <class F>
  void for_each_array(F&& f) {
    visit_arrays(*this, f);
  }
  template <class F>
  void for_each_array(F&& f) const {
    visit_arrays(*this, f);
  }

  /// Reorders every array so that new index k holds old particle order[k]. `order` must keep
  /// soil particles in [0, n_soil).
  void permute(const std::vector<std::uint32_t>& order);

 private:
  template <class Self, class F>
  static void visit_arrays(Self& p, F& f) {
    f("x", p.x);
    f("y", p.y);
    f("vx", p.vx);
    f("vy", p.vy);
    f("mass", p.mass);
    f("rho", p.rho);
    f("sxx", p.sxx);
    f("syy", p.syy);
    f("szz", p.szz);
    f("sxy", p.sxy);
    f("exx", p.exx);
    f("eyy", p.eyy);
    f("exy", p.exy);
  }
};

}  // namespace caldera::sph
