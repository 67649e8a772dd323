#include "scene/trapdoor.hpp"

#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace caldera::scene {
namespace {

constexpr sph::BodyId kLeft = 1, kRight = 2, kBase = 3, kTrapdoor = 4, kSlotLeft = 5, kSlotRight = 6;

long cells(double length, double dx) { return std::lround(length / dx); }

// SplitMix64's finaliser (Steele, Lea & Flood 2014): a fixed, well-mixed hash.
std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// A number in [-1, 1) from the hash of (seed, a, b, which).
double unit(std::uint64_t seed, long a, long b, int which) {
  std::uint64_t z = mix(seed + 0x9e3779b97f4a7c15ULL);
  z = mix(z ^ static_cast<std::uint64_t>(a));
  z = mix(z ^ static_cast<std::uint64_t>(b));
  z = mix(z ^ static_cast<std::uint64_t>(which));
  return static_cast<double>(z >> 11) * 0x1.0p-52 - 1.0;
}

}  // namespace

Scene build_trapdoor(const TrapdoorGeometry& g) {
  const long nx = cells(g.L, g.dx), ny = cells(g.H, g.dx), nb = cells(g.B, g.dx);
  if (nx < 1 || ny < 1 || nb < 1 || nb >= nx || (nx - nb) % 2 != 0) {
    throw std::invalid_argument("build_trapdoor: L, H, B must be multiples of dx with B < L");
  }
  const long layers_needed = std::max(3L, static_cast<long>(std::ceil(2.0 * g.h / g.dx - 1e-9)));
  if (g.half && (nx % 2 != 0 || nb % 2 != 0 || nb / 2 < layers_needed)) {
    throw std::invalid_argument("build_trapdoor: a half box needs L/dx and B/dx even and B/(2 dx) >= the layers");
  }
  Scene s;
  s.type = "trapdoor";
  s.L = g.L;
  s.H = g.H;
  s.B = g.B;
  s.dx = g.dx;
  s.h = g.h;
  s.trapdoor = kTrapdoor;
  s.half = g.half;
  if (g.half) s.moves_with_trapdoor = {kRight};
  s.boundary_layers = std::max(3, static_cast<int>(std::ceil(2.0 * g.h / g.dx - 1e-9)));

  const bool slip = g.free_slip;
  s.bodies = {
      {.name = "soil"},
      {.name = "left wall", .nx = 1.0, .free_slip = slip},
      g.half ? sph::Body{.name = "mirror (centre line)", .nx = -1.0, .free_slip = true}
             : sph::Body{.name = "right wall", .nx = -1.0, .free_slip = slip},
      {.name = "base", .ny = 1.0, .free_slip = slip},
      {.name = "trapdoor", .ny = 1.0, .free_slip = slip},
      {.name = "left slot wall", .nx = 1.0, .free_slip = g.slot_free_slip},
      {.name = "right slot wall", .nx = -1.0, .free_slip = g.slot_free_slip},
  };
  // A mirror stands for the other half of the soil, which carries tension across it.
  for (sph::Body& body : s.bodies)
    body.separates =
        g.separating && (body.nx != 0.0 || body.ny != 0.0) && !(g.half && &body == &s.bodies[kRight]);

  const double m = g.rho * g.dx * g.dx;
  const auto at = [&](long k) { return (static_cast<double>(k) + 0.5) * g.dx; };
  sph::Particles& p = s.particles;
  const long ns = g.half ? nx / 2 : nx;  // soil columns
  if (!(g.jitter >= 0.0 && g.jitter < 0.5))
    throw std::invalid_argument("build_trapdoor: jitter must be in [0, 0.5)");
  for (long j = 0; j < ny; ++j) {
    for (long i = 0; i < ns; ++i) {
      double x = at(i), y = at(j);
      if (g.jitter > 0.0) {
        const long from_centre = std::min(i, nx - 1 - i);  // a column and its mirror image share it
        const double side = 2 * i + 1 < nx ? 1.0 : (2 * i + 1 > nx ? -1.0 : 0.0);
        x += side * g.jitter * g.dx * unit(g.jitter_seed, from_centre, j, 0);
        y += g.jitter * g.dx * unit(g.jitter_seed, from_centre, j, 1);
      }
      p.add(x, y, m, g.rho, sph::kSoil);
    }
  }
  const long layers = s.boundary_layers;
  const long i0 = (nx - nb) / 2, i1 = g.half ? ns : i0 + nb;  // trapdoor columns [i0, i1)
  const long slot = static_cast<long>(std::ceil(g.slot_depth / g.dx - 1e-9));
  const long wall_top = ny + static_cast<long>(std::ceil(g.wall_above / g.dx - 1e-9));  // rows of the side walls
  const long mirror_top = std::max(wall_top, ny + slot + layers);                        // and of the mirror
  for (long j = -layers; j < std::max(wall_top, g.half ? mirror_top : ny); ++j) {
    for (long i = -layers; i < ns + layers; ++i) {
      const bool inside_x = i >= 0 && i < ns;
      if (j >= 0 && inside_x) continue;  // soil, or the open space above it
      const bool mirror = g.half && i >= ns;
      if (j >= (mirror ? mirror_top : wall_top)) continue;
      sph::BodyId b;
      if (g.half && i >= ns) {
        b = j < 0 ? kTrapdoor : kRight;  // the trapdoor's corner below the base, the mirror above
      } else if (j < 0) {
        // The base runs under the side walls: with free slip, corner particles given no normal
        // (or no slip) next to free-slip walls feed a slowly growing shear mode at the corners.
        b = (i >= i0 && i < i1) ? kTrapdoor : kBase;
      } else {
        b = i < 0 ? kLeft : kRight;
      }
      p.add(at(i), at(j), m, g.rho, b);
    }
  }
  for (long j = -layers - slot; j < -layers; ++j) {
    for (long k = 0; k < layers; ++k) {
      p.add(at(i0 - 1 - k), at(j), m, g.rho, kSlotLeft);
      if (!g.half) p.add(at(i1 + k), at(j), m, g.rho, kSlotRight);
    }
  }
  return s;
}

}  // namespace caldera::scene
