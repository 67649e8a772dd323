#pragma once
// Geostatic initialisation: bring the box to rest under gravity before the trapdoor moves.
//
// init = "k0": start from the lithostatic state sigma_yy = -rho g (H - y),
//   sigma_xx = sigma_zz = K0 sigma_yy, sigma_xy = 0 (K0 defaults to nu/(1 - nu)), then relax.
// init = "gravity": start unstressed and let gravity load the soil.
// Either way the motion is damped by a -= c v with c = 2 zeta omega_1, zeta the fraction of
// critical damping for the fundamental mode of a laterally confined column of height H,
// omega_1 = (pi/2) sqrt((K + 4G/3)/rho) / H. The stage ends when the kinetic energy has stayed
// below kinetic_tol times the elastic strain energy for one period 2 pi/omega_1; then the
// velocities and the accumulated strain are set to zero, so the lowering starts from rest with
// the geostatic state as its reference configuration.

#include "stage/stage.hpp"

namespace caldera::stage {

class Geostatic final : public Stage {
 public:
  std::string_view name() const override { return "geostatic"; }
  /// Adds F0, F0_expected, geostatic.sigma_yy_error, geostatic.K0, geostatic.K0_target,
  /// geostatic.kinetic_ratio and geostatic.steps. Throws RunError when not converged.
  void run(RunContext& ctx) override;
};

/// sigma_yy = -rho g (H - y), sigma_xx = sigma_zz = K0 sigma_yy for every soil particle.
void set_lithostatic_stress(sph::Particles& p, double rho, double g, double H, double K0);

struct GeostaticCheck {
  double sigma_yy_error = 0.0;  ///< max |sigma_yy + rho g (H - y)| / (rho g H)
  double K0 = 0.0;              ///< mean sigma_xx / sigma_yy
  std::size_t count = 0;        ///< particles farther than 2h from every wall and the surface
};

/// The geostatic checks over the soil particles farther than 2h from every wall and from
/// the free surface. Throws RunError when no particle qualifies (the box is too small).
GeostaticCheck check_geostatic(const sph::Particles& p, const scene::Scene& s, double rho, double g);

}  // namespace caldera::stage
