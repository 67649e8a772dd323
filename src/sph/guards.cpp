#include "sph/guards.hpp"

#include <cmath>
#include <sstream>

namespace caldera::sph {
namespace {

std::string describe(double value, const char* relation, double limit) {
  std::ostringstream s;
  s.precision(6);
  s << value << " " << relation << " " << limit;
  return s.str();
}

}  // namespace

std::optional<GuardViolation> check_guards(const Particles& p, const GuardLimits& lim) {
  for (std::size_t i = 0; i < p.n_soil; ++i) {
    const auto fail = [&](std::string check, std::string detail) {
      return GuardViolation{std::move(check), p.id[i], p.x[i], p.y[i], std::move(detail)};
    };
    const double state_sum =
        p.x[i] + p.y[i] + p.vx[i] + p.vy[i] + p.rho[i] + p.sxx[i] + p.syy[i] + p.szz[i] + p.sxy[i];
    if (!std::isfinite(state_sum))
      return fail("non-finite state", "position, velocity, density or stress is NaN or Inf");
    const double speed = std::hypot(p.vx[i], p.vy[i]);
    if (speed > lim.max_speed) return fail("speed", "|v| = " + describe(speed, ">", lim.max_speed) + " m/s");
    if (p.x[i] < lim.x_min) return fail("left the box", "x = " + describe(p.x[i], "<", lim.x_min) + " m");
    if (p.x[i] > lim.x_max) return fail("left the box", "x = " + describe(p.x[i], ">", lim.x_max) + " m");
    const bool over_gap = lim.gap_x1 > lim.gap_x0 && p.x[i] >= lim.gap_x0 && p.x[i] <= lim.gap_x1;
    const double floor = over_gap ? lim.gap_floor : lim.y_min;
    if (p.y[i] < floor) return fail("left the box", "y = " + describe(p.y[i], "<", floor) + " m");
    if (p.y[i] > lim.y_max) return fail("left the box", "y = " + describe(p.y[i], ">", lim.y_max) + " m");
    if (p.rho[i] < lim.rho_min)
      return fail("density", "rho = " + describe(p.rho[i], "<", lim.rho_min) + " kg/m^3");
    if (p.rho[i] > lim.rho_max)
      return fail("density", "rho = " + describe(p.rho[i], ">", lim.rho_max) + " kg/m^3");
  }
  return std::nullopt;
}

}  // namespace caldera::sph
