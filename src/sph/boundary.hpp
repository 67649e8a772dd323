#pragma once
// Dummy boundary particles (Appendix A of Mullet, Segall & Favero Neto 2023; Bui & Nguyen 2021).

#include <vector>

#include "sph/kernel.hpp"
#include "sph/neighbours.hpp"
#include "sph/particles.hpp"
#include "sph/simulation.hpp"

namespace caldera::sph {

/// Stress of every boundary particle b, a Shepard average over its soil neighbours d (Eq. A.13)
/// with the weight of the soil between them added (Bui & Nguyen 2021), tension positive:
///   sigma_b = sum_d V_d W_bd [sigma_d - rho_d (g . (x_b - x_d)) 1] / sum_d V_d W_bd.
/// A particle of a free-slip body takes the mirror image of the shear stress (sigma_xy -> -sigma_xy),
/// so that the wall transmits no tangential traction, and the velocity the soil sees is the
/// body's normal velocity plus the tangential part of the Shepard average of the soil velocity,
/// so that the soil's tangential motion continues smoothly across the wall. A no-slip particle
/// keeps its body's velocity (Appendix A). Without soil neighbours the stress is zero and the
/// velocity the body's. The boundary particles' sweep records (f.records, filled by
/// ops::particle_quantities) get the new stress and velocity.
void extrapolate_boundary(Particles& p, const NeighbourList& nl, const std::vector<Body>& bodies,
                          const WendlandC2& kernel, const Numerics& num, StepFields& f);

/// Sets every boundary particle's velocity to its body's (before the extrapolation above).
void apply_body_velocities(Particles& p, const std::vector<Body>& bodies);

}  // namespace caldera::sph
