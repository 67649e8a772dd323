#include "sph/operators.hpp"

#include <cmath>

#include "sph/kernel.hpp"

namespace caldera::sph::ops {
namespace {

/// What the momentum term reads of one particle; a sweep loads its own particle's once.
struct Side {
  double x, y, vx, vy, sxx, syy, sxy, inv_rho, sound, rho;
};

inline Side side(const Particles& p, const StepFields& f, std::size_t i) {
  return {p.x[i], p.y[i], p.vx[i], p.vy[i], p.sxx[i], p.syy[i], p.sxy[i], f.inv_rho[i], f.sound[i], p.rho[i]};
}

/// [(sigma_i + sigma_j)/(rho_i rho_j) - Pi_ij 1] . grad_i W_ij for soil particle i and neighbour j.
inline void pair_term(const Side& i, const Side& j, const Numerics& num, double factor, double& tx, double& ty) {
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
    const double h = num.h;
    const double mu = h * vr / (rx * rx + ry * ry + 0.01 * h * h);
    const double c = 0.5 * (i.sound + j.sound);
    const double rho = 0.5 * (i.rho + j.rho);
    const double pi = (-num.alpha_visc * c * mu + num.beta_visc * mu * mu) / rho;
    tx -= pi * gx;
    ty -= pi * gy;
  }
}

}  // namespace

void particle_quantities(const Particles& p, const Numerics& num, StepFields& f) {
  const std::size_t n = p.size();
  f.resize(n);
#pragma omp parallel for num_threads(num.threads) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    f.volume[i] = p.mass[i] / p.rho[i];
    f.inv_rho[i] = 1.0 / p.rho[i];
    f.sound[i] = std::sqrt(num.young / p.rho[i]);
  }
}

Mat2 correction_inverse(const Mat2& m, bool enabled) {
  const double det = m.det();
  if (!enabled || !(det > kMinCorrectionDet)) return {1.0, 0.0, 0.0, 1.0};
  const double inv = 1.0 / det;
  return {m.d * inv, -m.b * inv, -m.c * inv, m.a * inv};
}

namespace {

/// One sweep over the soil particles' neighbours computing the velocity gradient and
/// continuity (kGradient) and/or the momentum sum (kMomentum). Fused, each pair's neighbour
/// data is loaded once; every sum keeps its own order and arithmetic, so the fused sweep gives
/// the same bits as the two separate ones.
template <bool kGradient, bool kMomentum, bool kFactors>
void soil_sweep(const Particles& p, const NeighbourList& nl, double* factors, const Numerics& num, StepFields& f) {
  const std::size_t n = p.n_soil;
  const WendlandC2 kernel(num.h);
#pragma omp parallel for num_threads(num.threads) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    Mat2 m, g, dm;  // correction matrix, velocity gradient sum, mass-weighted sum for continuity
    double ax = 0.0, ay = 0.0;
    // Particle i's values in registers: `factors` may point into any double array as far as the
    // compiler knows, and would make it reload them after every store.
    const Side si = side(p, f, i);
    for (std::size_t k = nl.offset[i]; k < nl.offset[i + 1]; ++k) {
      const std::size_t j = nl.index[k];
      const Side sj = side(p, f, j);
      double fk;
      if constexpr (kFactors) {  // as NeighbourSearch::update_factors computes it
        const double rx = si.x - sj.x, ry = si.y - sj.y;
        fk = kernel.gradient_factor(std::sqrt(rx * rx + ry * ry));
        factors[k] = fk;
      } else {
        fk = nl.factor[k];
      }
      // A pair in the Verlet skin, beyond the support: every term it would add is an exact
      // zero, which changes no sum (each starts at +0), so skipping it changes no bit.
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
  soil_sweep<true, false, false>(p, nl, nullptr, num, f);
}

void momentum(const Particles& p, const NeighbourList& nl, const Numerics& num, StepFields& f) {
  soil_sweep<false, true, false>(p, nl, nullptr, num, f);
}

void soil_rates(const Particles& p, NeighbourList& nl, const Numerics& num, StepFields& f) {
  soil_sweep<true, true, true>(p, nl, nl.factor.data(), num, f);
}

void boundary_forces(const Particles& p, const NeighbourList& nl, std::vector<Body>& bodies,
                     const Numerics& num, StepFields& f) {
  const std::size_t n = p.size();
#pragma omp parallel for num_threads(num.threads) schedule(static)
  for (std::size_t b = p.n_soil; b < n; ++b) {
    double fx = 0.0, fy = 0.0;
    for (std::size_t k = nl.offset[b]; k < nl.offset[b + 1]; ++k) {
      const std::size_t i = nl.index[k];  // a soil particle
      double tx, ty;
      pair_term(side(p, f, i), side(p, f, b), num, nl.factor[k], tx, ty);
      const double mm = p.mass[i] * p.mass[b];
      fx -= mm * tx;
      fy -= mm * ty;
    }
    f.bfx[b] = fx;
    f.bfy[b] = fy;
  }
  for (Body& body : bodies) body.fx = body.fy = 0.0;
  for (std::size_t b = p.n_soil; b < n; ++b) {
    bodies[p.body[b]].fx += f.bfx[b];
    bodies[p.body[b]].fy += f.bfy[b];
  }
}

}  // namespace caldera::sph::ops
