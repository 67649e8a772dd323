#include "sph/operators.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstring>
#ifdef __AVX__
#include <immintrin.h>
#endif

#include "sph/kernel.hpp"
#include "sph/parallel.hpp"

namespace caldera::sph::ops {
namespace {

/// What the momentum term reads of one particle; a sweep loads its own particle's once.
struct Side {
  double x, y, vx, vy, sxx, syy, sxy, inv_rho, sound, rho;
};

inline Side side(const Particles& p, const StepFields& f, std::size_t i) {
  return {p.x[i], p.y[i], p.vx[i], p.vy[i], p.sxx[i], p.syy[i], p.sxy[i], f.inv_rho[i], f.sound[i], p.rho[i]};
}

/// The same values from the particle's record (a copy of them, made for the step).
inline Side side(const SweepRecord& r) {
  return {r.x, r.y, r.vx, r.vy, r.sxx, r.syy, r.sxy, r.inv_rho, r.sound, r.rho};
}

/// [(sigma_i + sigma_j)/(rho_i rho_j) - Pi_ij 1] . grad_i W_ij for soil particle i and neighbour j;
/// Pi_ij from `stored_pi` where given (pair_terms's), else computed.
inline void pair_term(const Side& i, const Side& j, const Numerics& num, double factor, double& tx,
                      double& ty, const double* stored_pi = nullptr) {
  const double rx = i.x - j.x;
  const double ry = i.y - j.y;
  const double gx = factor * rx;
  const double gy = factor * ry;
  const double sxx = i.sxx + j.sxx;
  const double syy = i.syy + j.syy;
  const double sxy = i.sxy + j.sxy;
  const double k = i.inv_rho * j.inv_rho;
  tx = k * (sxx * gx + sxy * gy);
  ty = k * (sxy * gx + syy * gy);
  const double vr = (i.vx - j.vx) * rx + (i.vy - j.vy) * ry;  // v_ij . x_ij
  if (vr < 0.0) {
    double pi;
    if (stored_pi != nullptr) {
      pi = *stored_pi;
    } else {
      // Eq. A.9 with the means c_ij and rho_ij taken as sums, in the lane sweep's operations
      // (SoilSweep::rows), so that Pi_ij is pair_terms's number to the bit.
      const double h = num.h;
      const double mu = h * vr / (rx * rx + ry * ry + 0.01 * h * h);
      pi = (-num.alpha_visc * (i.sound + j.sound) * mu + 2.0 * num.beta_visc * mu * mu) / (i.rho + j.rho);
    }
    tx -= pi * gx;
    ty -= pi * gy;
  }
}

/// The wall repulsion's D [(r0/r)^12 - (r0/r)^4] / r^2 for a soil particle at r^2 = `r2` < r0^2
/// from a boundary particle (Numerics::repulsion), in the operations of the lane sweep, so that
/// the reaction on the wall is the same number.
inline double wall_push(const Numerics& num, double r2) {
  const double inv_r2 = 1.0 / r2, q2 = num.repulsion_r0 * num.repulsion_r0 * inv_r2, q4 = q2 * q2;
  return num.repulsion * (q4 * q4 * q4 - q4) * inv_r2;
}

/// The plain gather over the soil particles' neighbours, one pair at a time in list order,
/// computing the velocity gradient and continuity (kGradient) or the momentum sum (kMomentum)
/// with the list's factors: the reference that the lane sweep of soil_rates is tested against.
/// It reads masses and volumes from the particles, not the records, so it knows nothing of a
/// separating contact's open particles (Body::separates): it is the bonded contact's reference.
template <bool kGradient, bool kMomentum>
void soil_sweep(const Particles& p, const NeighbourList& nl, const Numerics& num, StepFields& f) {
  const std::size_t n = p.n_soil;
#pragma omp parallel for num_threads(num.threads) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    Mat2 m, g, dm;  // correction matrix, velocity gradient sum, mass-weighted sum for continuity
    double ax = 0.0, ay = 0.0;
    const Side si = side(p, f, i);
    for (std::size_t k = nl.offset[i]; k < nl.offset[i + 1]; ++k) {
      const std::size_t j = nl.index[k];
      const Side sj = side(p, f, j);
      const double fk = nl.factor[k];
      // A pair in the Verlet skin, beyond the support: every term it would add is an exact
      // zero, which changes no sum (each starts at +0).
      if (fk == 0.0) continue;
      if constexpr (kGradient) {
        const double ex = sj.x - si.x;
        const double ey = sj.y - si.y;
        const double gx = -fk * ex;  // grad_i W_ij = F (x_i - x_j)
        const double gy = -fk * ey;
        const double vj = f.volume[j];
        m.a += vj * ex * gx;
        m.b += vj * ex * gy;
        m.c += vj * ey * gx;
        m.d += vj * ey * gy;
        const double dvx = sj.vx - si.vx;
        const double dvy = sj.vy - si.vy;
        g.a += vj * dvx * gx;
        g.b += vj * dvx * gy;
        g.c += vj * dvy * gx;
        g.d += vj * dvy * gy;
        const double mj = p.mass[j];
        dm.a -= mj * dvx * gx;
        dm.b -= mj * dvx * gy;
        dm.c -= mj * dvy * gx;
        dm.d -= mj * dvy * gy;
      }
      if constexpr (kMomentum) {
        double tx, ty;
        pair_term(si, sj, num, fk, tx, ty);
        ax += p.mass[j] * tx;
        ay += p.mass[j] * ty;
        const double rx = si.x - sj.x, ry = si.y - sj.y, r2 = rx * rx + ry * ry;
        if (num.repulsion > 0.0 && j >= p.n_soil && r2 < num.repulsion_r0 * num.repulsion_r0) {
          const double push = wall_push(num, r2);
          ax += push * rx;
          ay += push * ry;
        }
      }
    }
    if constexpr (kGradient) {
      const Mat2 l = correction_inverse(m, num.kernel_correction);
      // grad v = G L, row-major: (grad v)_ab = dv_a/dx_b.
      const double vxx = g.a * l.a + g.b * l.c;
      const double vxy = g.a * l.b + g.b * l.d;
      const double vyx = g.c * l.a + g.d * l.c;
      const double vyy = g.c * l.b + g.d * l.d;
      f.dxx[i] = vxx;
      f.dyy[i] = vyy;
      f.dxy[i] = 0.5 * (vxy + vyx);
      f.wxy[i] = 0.5 * (vxy - vyx);
      // sum_j m_j v_ij . L^T grad W = sum_ab Dm_ab L_ba
      f.drho[i] = dm.a * l.a + dm.b * l.c + dm.c * l.b + dm.d * l.d;
    }
    if constexpr (kMomentum) {
      f.ax[i] = ax + num.gx - num.damping * si.vx;
      f.ay[i] = ay + num.gy - num.damping * si.vy;
    }
  }
}

}  // namespace

void velocity_gradient(const Particles& p, const NeighbourList& nl, const Numerics& num, StepFields& f) {
  soil_sweep<true, false>(p, nl, num, f);
}

void momentum(const Particles& p, const NeighbourList& nl, const Numerics& num, StepFields& f) {
  soil_sweep<false, true>(p, nl, num, f);
}

namespace {

/// The soil's force on boundary particle b, whole (fx, fy, summed as the bonded contact always
/// has), its pairs' part alone (px, py) and its repulsion's (rfx, rfy).
struct RowForce {
  double fx = 0.0, fy = 0.0, px = 0.0, py = 0.0, rfx = 0.0, rfy = 0.0;
};

RowForce row_force(const Particles& p, const NeighbourList& nl, const Numerics& num, const StepFields& f,
                   std::size_t b, bool stored_viscosity) {
  RowForce r;
  const Side sb = side(f.records[b]);
  for (std::size_t k = nl.offset[b]; k < nl.offset[b + 1]; ++k) {
    const std::size_t i = nl.index[k];  // a soil particle
    double tx, ty;
    pair_term(side(f.records[i]), sb, num, nl.factor[k], tx, ty, stored_viscosity ? &nl.visc[k] : nullptr);
    const double mm = p.mass[i] * p.mass[b];
    r.fx -= mm * tx;
    r.fy -= mm * ty;
    r.px -= mm * tx;
    r.py -= mm * ty;
    if (num.repulsion > 0.0) {  // the reaction to b's repulsion of i (soil_rows)
      const double rx = f.records[i].x - f.records[b].x, ry = f.records[i].y - f.records[b].y;
      const double r2 = rx * rx + ry * ry;
      if (r2 < num.repulsion_r0 * num.repulsion_r0) {
        const double push = wall_push(num, r2);
        r.fx -= p.mass[i] * push * rx;
        r.fy -= p.mass[i] * push * ry;
        r.rfx -= p.mass[i] * push * rx;
        r.rfy -= p.mass[i] * push * ry;
      }
    }
  }
  return r;
}

/// Whether the pairs' force on b pulls it into the soil, so that a separating contact opens.
bool pulls(const RowForce& r, const Body& body) {
  return body.separates && r.px * body.nx + r.py * body.ny > 0.0;
}

/// Opens b's contact for the rest of the step: with no mass and no volume b adds nothing to the
/// soil's sweeps (nor to the viscous power).
void open_contact(StepFields& f, std::size_t b) {
  f.records[b].mass = 0.0;
  f.records[b].volume = 0.0;
}

/// Whether b's contact was opened earlier in this step (ops::open_contacts).
bool is_open(const Particles& p, const StepFields& f, std::size_t b) {
  return f.records[b].mass == 0.0 && p.mass[b] != 0.0;
}

}  // namespace

void open_contacts(const Particles& p, const NeighbourList& nl, const std::vector<Body>& bodies,
                   const Numerics& num, StepFields& f) {
  const std::size_t n = p.size();
  const auto cost = [&](std::size_t b) { return static_cast<double>(nl.offset[b]) + static_cast<double>(b); };
  parallel_rows(p.n_soil, n, num.threads, cost, [&](std::size_t b) {
    const Body& body = bodies[p.body[b]];
    if (body.separates && pulls(row_force(p, nl, num, f, b, /*stored_viscosity=*/false), body))
      open_contact(f, b);
  });
}

void boundary_forces(const Particles& p, const NeighbourList& nl, std::vector<Body>& bodies,
                     const Numerics& num, StepFields& f, bool stored_viscosity) {
  const std::size_t n = p.size();
  const auto cost = [&](std::size_t b) { return static_cast<double>(nl.offset[b]) + static_cast<double>(b); };
  parallel_rows(p.n_soil, n, num.threads, cost, [&](std::size_t b) {
    const RowForce r = row_force(p, nl, num, f, b, stored_viscosity);
    if (is_open(p, f, b) || pulls(r, bodies[p.body[b]])) {
      // The soil pulls b into it, or did at the step's kinematics: the contact is open, and
      // b's body feels only the repulsion, which the soil still feels from b.
      open_contact(f, b);
      f.bfx[b] = r.rfx;
      f.bfy[b] = r.rfy;
    } else {
      f.bfx[b] = r.fx;
      f.bfy[b] = r.fy;
    }
  });
  serially([&] {
    for (Body& body : bodies) body.fx = body.fy = 0.0;
    for (std::size_t b = p.n_soil; b < n; ++b) {
      bodies[p.body[b]].fx += f.bfx[b];
      bodies[p.body[b]].fy += f.bfy[b];
    }
  });
}

}  // namespace caldera::sph::ops
