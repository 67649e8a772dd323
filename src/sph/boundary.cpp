#include "sph/boundary.hpp"

#include <algorithm>
#include <cmath>

#include "sph/parallel.hpp"

namespace caldera::sph {

void extrapolate_boundary(Particles& p, const NeighbourList& nl, const std::vector<Body>& bodies,
                          const WendlandC2& kernel, const Numerics& num, StepFields& f) {
  const std::size_t n = p.size();
  const auto cost = [&](std::size_t b) { return static_cast<double>(nl.offset[b]) + static_cast<double>(b); };
  parallel_rows(p.n_soil, n, num.threads, cost, [&](std::size_t b) {
    double wsum = 0.0, sxx = 0.0, syy = 0.0, szz = 0.0, sxy = 0.0, vx = 0.0, vy = 0.0;
    for (std::size_t k = nl.offset[b]; k < nl.offset[b + 1]; ++k) {
      const std::size_t d = nl.index[k];
      const double rx = p.x[b] - p.x[d];
      const double ry = p.y[b] - p.y[d];
      const double w = f.volume[d] * kernel.value(std::sqrt(rx * rx + ry * ry));
      const double weight = p.rho[d] * (num.gx * rx + num.gy * ry);  // rho_d g . (x_b - x_d)
      wsum += w;
      sxx += w * (p.sxx[d] - weight);
      syy += w * (p.syy[d] - weight);
      szz += w * (p.szz[d] - weight);
      sxy += w * p.sxy[d];
      vx += w * p.vx[d];
      vy += w * p.vy[d];
    }
    const Body& body = bodies[p.body[b]];
    if (wsum > 0.0) {
      const double inv = 1.0 / wsum;
      p.sxx[b] = sxx * inv;
      p.syy[b] = syy * inv;
      p.szz[b] = szz * inv;
      if (!num.boundary_tension) {
        p.sxx[b] = std::min(p.sxx[b], 0.0);
        p.syy[b] = std::min(p.syy[b], 0.0);
        p.szz[b] = std::min(p.szz[b], 0.0);
      }
      p.sxy[b] = body.free_slip ? -sxy * inv : sxy * inv;
      if (body.free_slip) {
        const double vt = (vx * body.ny - vy * body.nx) * inv;  // tangent (ny, -nx)
        const double vn = body.vx * body.nx + body.vy * body.ny;
        p.vx[b] = vn * body.nx + vt * body.ny;
        p.vy[b] = vn * body.ny - vt * body.nx;
      }
    } else {
      p.sxx[b] = p.syy[b] = p.szz[b] = p.sxy[b] = 0.0;
    }
    SweepRecord& r = f.records[b];  // what the soil sweep reads of b
    r.vx = p.vx[b];
    r.vy = p.vy[b];
    r.sxx = p.sxx[b];
    r.syy = p.syy[b];
    r.sxy = p.sxy[b];
  });
}

void apply_body_velocities(Particles& p, const std::vector<Body>& bodies) {
  for (std::size_t b = p.n_soil; b < p.size(); ++b) {
    p.vx[b] = bodies[p.body[b]].vx;
    p.vy[b] = bodies[p.body[b]].vy;
  }
}

}  // namespace caldera::sph
