#pragma once
// Non-associative Drucker-Prager plasticity with strain softening, the "simplified critical
// state" model of Mullet, Segall & Favero Neto 2023 (Eqs. 29-34):
//   F = sqrt(2 J2) + alpha_phi I1 - k_c <= 0,    Q = sqrt(2 J2) + alpha_psi I1,
//   alpha_phi = sqrt(2) tan(phi) / sqrt(9 + 12 tan^2 phi),  k_c = 3 sqrt(2) c / sqrt(9 + 12 tan^2 phi),
//   phi = phi_r + (phi_0 - phi_r) exp(-eps_acc/eta_c),  psi = psi_0 exp(-eps_acc/eta_c),
// with eps_acc the Frobenius norm of the accumulated plastic strain tensor.
//
// The update is a return to the yield surface in closed form along the plastic potential's
// gradient, d eps_p = dlambda (s/|s| + alpha_psi 1): the flow direction uses psi at the start
// of the step, and dlambda is found so that the stress ends on the surface of the softened phi
// at the end of the step, never outside it (secant steps from the closed-form return of the
// unsoftened cone, then a bracketed regula falsi if those do not settle it). When the return to
// the cone would flip the deviator, the stress returns to the apex I1 = k_c/alpha_phi
// (tension cut-off; the zero stress for c = 0).
//
// Not in the paper: an optional dilatancy cut-off (DruckerPragerParams::dilatancy_cutoff) sets
// psi to 0 once the plastic volumetric strain reaches a limit, as geotechnical codes bound the
// dilation of a constant-psi Mohr-Coulomb soil at its loosest state. Without it a constant psi
// dilates without bound wherever the soil shears without bound.

#include "material/material.hpp"

namespace caldera::material {

struct DruckerPragerParams {
  double E = 1e7, nu = 0.3;
  double c = 0.0;          ///< cohesion (Pa)
  double phi0 = 30.0;      ///< initial friction angle (degrees)
  double phir = 30.0;      ///< residual friction angle (degrees)
  double psi0 = 0.0;       ///< initial dilatancy angle (degrees)
  bool softening = false;  ///< phi and psi follow Eqs. 33-34; otherwise constant
  double eta_c = 0.1;      ///< characteristic plastic strain of the softening
  /// Dilatancy cut-off: once the plastic volumetric strain tr(eps_p) (dilation positive) reaches
  /// it, psi is 0 from the next step on, so the point dilates no further than the one step that
  /// crosses it; 0: no cut-off (the paper's model).
  double dilatancy_cutoff = 0.0;
};

/// alpha of Eqs. 30 and 32 for an angle in degrees.
double dp_alpha(double angle_degrees);
/// k_c of Eq. 30.
double dp_kc(double cohesion, double phi_degrees);

class DruckerPrager final : public Material {
 public:
  /// Throws std::invalid_argument when psi0 > phi0 or phir > phi0 (negative plastic work or
  /// hardening), or a parameter is out of its physical range.
  explicit DruckerPrager(const DruckerPragerParams& params);

  std::string_view name() const override { return "drucker-prager"; }
  /// ep_xx, ep_yy, ep_zz, ep_xy: accumulated plastic strain tensor; ep_acc: its Frobenius
  /// norm; phi, psi: the current angles (degrees); alpha_phi, k_c: the yield cone of phi
  /// (Eq. 30), alpha_psi: the potential's slope of psi (Eq. 32). The last three are
  /// functions of phi and psi, kept so that a step needs no tangent for a particle that stays
  /// elastic; they are exactly what dp_alpha and dp_kc give.
  std::vector<std::string> state_variables() const override;
  std::vector<std::string> state_units() const override;
  std::vector<double> initial_state() const override;
  ElasticModuli moduli() const override { return moduli_; }
  Sym3 update(const Sym3& stress, const Sym3& de, std::span<double> state) const override;
  void update_points(const PointArrays& a, std::size_t first, std::size_t last) const override;

  /// phi and psi (degrees) after an accumulated plastic strain eps_acc (Eqs. 33-34).
  double friction(double eps_acc) const;
  double dilatancy(double eps_acc) const;
  /// The yield function F of Eq. 29 for a stress and a friction angle (degrees).
  double yield(const Sym3& stress, double phi_degrees) const;

  enum State : std::size_t { kEpXX, kEpYY, kEpZZ, kEpXY, kEpAcc, kPhi, kPsi, kAlphaPhi, kKc, kAlphaPsi, kCount };

 private:
  DruckerPragerParams p_;
  ElasticModuli moduli_;
  double alpha0_ = 0.0, kc0_ = 0.0;  ///< alpha_phi and k_c at phi0, the angle most particles have
};

}  // namespace caldera::material
