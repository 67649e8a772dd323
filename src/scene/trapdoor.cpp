#include "scene/trapdoor.hpp"

#include <cmath>
#include <stdexcept>

namespace caldera::scene {
namespace {

constexpr sph::BodyId kLeft = 1, kRight = 2, kBase = 3, kTrapdoor = 4, kSlotLeft = 5, kSlotRight = 6;

long cells(double length, double dx) { return std::lround(length / dx); }

}  // namespace

Scene build_trapdoor(const TrapdoorGeometry& g) {
  const long nx = cells(g.L, g.dx), ny = cells(g.H, g.dx), nb = cells(g.B, g.dx);
  if (nx < 1 || ny < 1 || nb < 1 || nb >= nx || (nx - nb) % 2 != 0) {
    throw std::invalid_argument("build_trapdoor: L, H, B must be multiples of dx with B < L");
  }
  Scene s;
  s.type = "trapdoor";
  s.L = g.L;
  s.H = g.H;
  s.B = g.B;
  s.dx = g.dx;
  s.h = g.h;
  s.trapdoor = kTrapdoor;
  s.boundary_layers = std::max(3, static_cast<int>(std::ceil(2.0 * g.h / g.dx - 1e-9)));

  const bool slip = g.free_slip;
  s.bodies = {
      {.name = "soil"},
      {.name = "left wall", .nx = 1.0, .free_slip = slip},
      {.name = "right wall", .nx = -1.0, .free_slip = slip},
      {.name = "base", .ny = 1.0, .free_slip = slip},
      {.name = "trapdoor", .ny = 1.0, .free_slip = slip},
      {.name = "left slot wall", .nx = 1.0, .free_slip = g.slot_free_slip},
      {.name = "right slot wall", .nx = -1.0, .free_slip = g.slot_free_slip},
  };

  const double m = g.rho * g.dx * g.dx;
  const auto at = [&](long k) { return (static_cast<double>(k) + 0.5) * g.dx; };
  sph::Particles& p = s.particles;
  for (long j = 0; j < ny; ++j) {
    for (long i = 0; i < nx; ++i) p.add(at(i), at(j), m, g.rho, sph::kSoil);
  }
  const long layers = s.boundary_layers;
  const long i0 = (nx - nb) / 2, i1 = i0 + nb;  // trapdoor columns [i0, i1)
  for (long j = -layers; j < ny; ++j) {
    for (long i = -layers; i < nx + layers; ++i) {
      const bool inside_x = i >= 0 && i < nx;
      if (j >= 0 && inside_x) continue;  // soil
      sph::BodyId b;
      if (j < 0) {
        // The base runs under the side walls: with free slip, corner particles given no normal
        // (or no slip) next to free-slip walls feed a slowly growing shear mode at the corners.
        b = (i >= i0 && i < i1) ? kTrapdoor : kBase;
      } else {
        b = i < 0 ? kLeft : kRight;
      }
      p.add(at(i), at(j), m, g.rho, b);
    }
  }
  const long slot = static_cast<long>(std::ceil(g.slot_depth / g.dx - 1e-9));
  for (long j = -layers - slot; j < -layers; ++j) {
    for (long k = 0; k < layers; ++k) {
      p.add(at(i0 - 1 - k), at(j), m, g.rho, kSlotLeft);
      p.add(at(i1 + k), at(j), m, g.rho, kSlotRight);
    }
  }
  return s;
}

}  // namespace caldera::scene
