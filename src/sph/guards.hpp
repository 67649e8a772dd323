#pragma once
// Run-time guards: a failed run is detected, never reported as a result. Every few steps the
// stages check that no soil particle has a non-finite position, velocity or stress, moves far
// faster than the loading can explain, has left the box or passed through a wall, or has a
// density far from its initial one.

#include <cstddef>
#include <optional>
#include <string>

#include "sph/particles.hpp"

namespace caldera::sph {

struct GuardLimits {
  double max_speed = 0.0;           ///< m/s
  double x_min = 0.0, x_max = 0.0;  ///< soil must stay within [x_min, x_max]
  double y_min = 0.0, y_max = 0.0;  ///< and [y_min, y_max] (walls and a generous ceiling)
  /// A gap in the floor (the trapdoor's slot): soil with gap_x0 <= x <= gap_x1 may go down to
  /// gap_floor instead of y_min. No gap when gap_x1 <= gap_x0.
  double gap_x0 = 0.0, gap_x1 = 0.0, gap_floor = 0.0;
  double rho_min = 0.0, rho_max = 0.0;
};

struct GuardViolation {
  std::string check;       ///< "non-finite state", "speed", "left the box", "density"
  std::uint32_t particle;  ///< the particle's identity (its index at creation)
  double x, y;             ///< where it was
  std::string detail;      ///< the offending value against its limit
};

/// The first violation among the soil particles (in index order), or nothing.
std::optional<GuardViolation> check_guards(const Particles& p, const GuardLimits& limits);

}  // namespace caldera::sph
