#include "sph/operators.hpp"

// The soil's sweeps over the neighbour list eight pairs at a time: the particles' records, the
// pair factors and the rows' sums of the velocity gradient, the density rate and the momentum.
// operators.cpp holds the plain loops they are checked against and the walls' forces.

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

// Eight neighbours at a time, in GCC's generic vectors. The compiler maps them onto whatever the
// target offers (one AVX-512 register, two AVX2 or four SSE2 ones); every operation is IEEE
// arithmetic lane by lane, so the results depend on the fixed lane count, never on the
// instruction set or the thread count. Eight lanes rather than four: where the registers hold
// eight doubles the sweep does twice the pairs per instruction, which outweighs the spare
// lanes at a row's end (a row of 26 pairs fills 32 lanes rather than 28).
constexpr std::size_t kLanes = 8;
using V = double __attribute__((vector_size(8 * kLanes)));
using Mask = std::int64_t __attribute__((vector_size(8 * kLanes)));
using V4 = double __attribute__((vector_size(32)));

// The AVX-512 intrinsics are called in their masked forms with every lane selected: the plain
// ones pass an undefined vector as the masked-off source, which GCC 12 warns about
// (-Wmaybe-uninitialized) at every use.
inline V root(V v) {
#if defined(__AVX512F__)
  return _mm512_mask_sqrt_pd(v, 0xFF, v);
#elif defined(__AVX__)
  V4 lo, hi;
  std::memcpy(&lo, &v, sizeof lo);
  std::memcpy(&hi, reinterpret_cast<const char*>(&v) + sizeof lo, sizeof hi);
  lo = _mm256_sqrt_pd(lo);
  hi = _mm256_sqrt_pd(hi);
  std::memcpy(&v, &lo, sizeof lo);
  std::memcpy(reinterpret_cast<char*>(&v) + sizeof lo, &hi, sizeof hi);
  return v;
#else
  for (std::size_t l = 0; l < kLanes; ++l) v[l] = std::sqrt(v[l]);
  return v;
#endif
}

/// The lane sums of eight vectors, lane k of the result for vector k, each always added in the
/// order ((0 + 1) + (2 + 3)) + ((4 + 5) + (6 + 7)): pairs of lanes, then pairs of pairs, then
/// halves, on all eight vectors at a time.
inline V totals(V a0, V a1, V a2, V a3, V a4, V a5, V a6, V a7) {
  const Mask even{0, 8, 2, 10, 4, 12, 6, 14}, odd{1, 9, 3, 11, 5, 13, 7, 15};
  const V s01 = __builtin_shuffle(a0, a1, even) + __builtin_shuffle(a0, a1, odd);
  const V s23 = __builtin_shuffle(a2, a3, even) + __builtin_shuffle(a2, a3, odd);
  const V s45 = __builtin_shuffle(a4, a5, even) + __builtin_shuffle(a4, a5, odd);
  const V s67 = __builtin_shuffle(a6, a7, even) + __builtin_shuffle(a6, a7, odd);
  const Mask low{0, 1, 8, 9, 4, 5, 12, 13}, high{2, 3, 10, 11, 6, 7, 14, 15};
  const V u = __builtin_shuffle(s01, s23, low) + __builtin_shuffle(s01, s23, high);
  const V w = __builtin_shuffle(s45, s67, low) + __builtin_shuffle(s45, s67, high);
  return __builtin_shuffle(u, w, Mask{0, 1, 2, 3, 8, 9, 10, 11}) +
         __builtin_shuffle(u, w, Mask{4, 5, 6, 7, 12, 13, 14, 15});
}

/// Four fields of record p in lanes 0-3 and four of record q in lanes 4-7.
inline V halves(const double* p, const double* q) {
#if defined(__AVX512F__)
  const __m512d low = _mm512_castpd256_pd512(_mm256_load_pd(p));
  return _mm512_mask_insertf64x4(low, 0xFF, low, _mm256_load_pd(q), 1);
#else
  V v;
  std::memcpy(&v, p, 32);
  std::memcpy(reinterpret_cast<char*>(&v) + 32, q, 32);
  return v;
#endif
}

/// Fields `offset` to `offset` + 3 (offset a multiple of 4, so each load is aligned) of the
/// eight records j, as four vectors of eight lanes: lane l holds record j[l]'s. Each vector is
/// built from two records, k in lanes 0-3 and k + 4 in lanes 4-7, and the 4 x 4 blocks in each
/// half are transposed.
inline void gather(const SweepRecord* rec, const std::uint32_t* j, std::size_t offset, V& a, V& b, V& c,
                   V& d) {
  const auto at = [&](std::size_t l) { return reinterpret_cast<const double*>(rec + j[l]) + offset; };
  const V a0 = halves(at(0), at(4)), a1 = halves(at(1), at(5)), a2 = halves(at(2), at(6)),
          a3 = halves(at(3), at(7));
  const V t0 = __builtin_shuffle(a0, a1, Mask{0, 8, 2, 10, 4, 12, 6, 14});
  const V t1 = __builtin_shuffle(a0, a1, Mask{1, 9, 3, 11, 5, 13, 7, 15});
  const V t2 = __builtin_shuffle(a2, a3, Mask{0, 8, 2, 10, 4, 12, 6, 14});
  const V t3 = __builtin_shuffle(a2, a3, Mask{1, 9, 3, 11, 5, 13, 7, 15});
  a = __builtin_shuffle(t0, t2, Mask{0, 1, 8, 9, 4, 5, 12, 13});
  b = __builtin_shuffle(t1, t3, Mask{0, 1, 8, 9, 4, 5, 12, 13});
  c = __builtin_shuffle(t0, t2, Mask{2, 3, 10, 11, 6, 7, 14, 15});
  d = __builtin_shuffle(t1, t3, Mask{2, 3, 10, 11, 6, 7, 14, 15});
}

}  // namespace

void particle_quantities(const Particles& p, const Numerics& num, StepFields& f) {
  const std::size_t n = p.size();
  serially([&] {
    f.resize(n);
    f.records.resize(n);
  });
  parallel_for(0, (n + kLanes - 1) / kLanes, num.threads, [&](std::size_t block) {
    particle_quantities(p, num, f, block * kLanes, std::min(block * kLanes + kLanes, n));
  });
}

void particle_quantities(const Particles& p, const Numerics& num, StepFields& f, std::size_t first,
                         std::size_t last) {
  // Eight particles at a time (a division and a square root are correctly rounded, so lanes
  // and the scalar tail give the same bits).
  std::size_t i = first;
  for (; i + kLanes <= last; i += kLanes) {
    V rho, mass;
    std::memcpy(&rho, p.rho.data() + i, sizeof rho);
    std::memcpy(&mass, p.mass.data() + i, sizeof mass);
    const V volume = mass / rho, inv_rho = 1.0 / rho, sound = root(num.young / rho);
    std::memcpy(f.volume.data() + i, &volume, sizeof volume);
    std::memcpy(f.inv_rho.data() + i, &inv_rho, sizeof inv_rho);
    std::memcpy(f.sound.data() + i, &sound, sizeof sound);
  }
  for (; i < last; ++i) {
    f.volume[i] = p.mass[i] / p.rho[i];
    f.inv_rho[i] = 1.0 / p.rho[i];
    f.sound[i] = std::sqrt(num.young / p.rho[i]);
  }
  for (i = first; i < last; ++i) {
    f.records[i] = {p.x[i],   p.y[i],       p.vx[i],    p.vy[i],  p.sxx[i],    p.syy[i],
                    p.sxy[i], f.inv_rho[i], f.sound[i], p.rho[i], f.volume[i], p.mass[i]};
  }
}

void pair_terms(const Particles& p, const Numerics& num, NeighbourList& nl, const StepFields& f,
                bool viscosity) {
  assert(nl.paired && (!viscosity || nl.visc.size() == nl.pairs()));  // sized outside the parallel region
  const SweepRecord* rec = f.records.data();
  const WendlandC2 kernel(num.h);
  // The soil sweep's constants and operations (SoilSweep::rows), so that each number is the
  // one the sweep would compute, in either of the pair's rows: x_j - x_i and v_j - v_i are the
  // exact negatives of x_i - x_j and v_i - v_j, their products and squares the same numbers.
  const double h = num.h, half_inv_h = kernel.half_inv_h(), scale = kernel.gradient_scale(),
               eps2 = 0.01 * h * h;
  const double alpha_visc = num.alpha_visc, two_beta_visc = 2.0 * num.beta_visc;
  const std::uint32_t* index = nl.index.data();
  const std::uint32_t* here = nl.here.data();
  const std::uint32_t* there = nl.there.data();
  double* factor = nl.factor.data();
  double* visc = nl.visc.data();
  const V zero{};
  const auto cost = [&](std::size_t i) {
    return static_cast<double>(nl.pair_offset[i]) + static_cast<double>(i);
  };
  parallel_rows(0, p.n_soil, num.threads, cost, [&](std::size_t i) {
    const SweepRecord ri = rec[i];
    const std::size_t end = nl.pair_offset[i + 1];
    for (std::size_t u = nl.pair_offset[i]; u < end; u += kLanes) {
      const std::size_t left = std::min(kLanes, end - u);
      std::uint32_t j[kLanes];
      for (std::size_t l = 0; l < kLanes; ++l)
        j[l] = l < left ? index[here[u + l]] : static_cast<std::uint32_t>(i);
      V x, y, vx, vy, sound, rho, vol, mass;
      gather(rec, j, 0, x, y, vx, vy);
      const V rx = ri.x - x, ry = ri.y - y;
      const V r2 = rx * rx + ry * ry;
      const V half_q = root(r2) * half_inv_h;
      const V t = 1.0 - half_q;
      const V fk = half_q < 1.0 ? scale * (t * t * t) : zero;
      for (std::size_t l = 0; l < left; ++l) {
        factor[here[u + l]] = fk[l];
        factor[there[u + l]] = fk[l];
      }
      if (!viscosity) continue;
      gather(rec, j, 8, sound, rho, vol, mass);
      const V dvx = vx - ri.vx, dvy = vy - ri.vy;
      const V vr = -(dvx * rx + dvy * ry);
      const V mu = h * vr / (r2 + eps2);
      const V pi = vr < 0.0
                       ? (-alpha_visc * (ri.sound + sound) * mu + two_beta_visc * mu * mu) / (ri.rho + rho)
                       : zero;
      for (std::size_t l = 0; l < left; ++l) {
        visc[here[u + l]] = pi[l];
        visc[there[u + l]] = pi[l];
      }
    }
  });
}

namespace {

/// The soil sweep's constants, and its work for one row.
class SoilSweep {
 public:
  SoilSweep(NeighbourList& nl, const Numerics& num, StepFields& f, std::size_t n_soil)
      : nl_(nl), num_(num), f_(f), n_soil_(n_soil) {}
  void rows(std::size_t first, std::size_t last, SweepPart part) const {
    const bool repel = num_.repulsion > 0.0, paired = num_.pair_factors;
    switch (part) {
      case SweepPart::kAll:
        if (paired) {
          return repel ? rows<SweepPart::kAll, true, true>(first, last)
                       : rows<SweepPart::kAll, false, true>(first, last);
        }
        return repel ? rows<SweepPart::kAll, true, false>(first, last)
                     : rows<SweepPart::kAll, false, false>(first, last);
      case SweepPart::kKinematics:
        return paired ? rows<SweepPart::kKinematics, false, true>(first, last)
                      : rows<SweepPart::kKinematics, false, false>(first, last);
      case SweepPart::kMomentum:
        return repel ? rows<SweepPart::kMomentum, true, false>(first, last)
                     : rows<SweepPart::kMomentum, false, false>(first, last);
    }
  }

 private:
  /// kPart picks the sums (SweepPart); kRepel adds the boundary particles' repulsion
  /// (Numerics::repulsion) to the momentum sums; without it the sweep is the same code as
  /// before the repulsion existed. kPaired reads the factors F(r), and in the one-pass sweep the
  /// viscosity Pi_ij, that pair_terms stored, rather than computing them (the momentum pass
  /// always reads the kinematics pass's factors, and computes Pi_ij from the new density).
  template <SweepPart kPart, bool kRepel, bool kPaired>
  void rows(std::size_t first, std::size_t last) const;
  NeighbourList& nl_;
  const Numerics& num_;
  StepFields& f_;
  std::size_t n_soil_;
};

template <SweepPart kPart, bool kRepel, bool kPaired>
void SoilSweep::rows(std::size_t first, std::size_t last) const {
  constexpr bool kKinematics = kPart != SweepPart::kMomentum;
  constexpr bool kMomentum = kPart != SweepPart::kKinematics;
  constexpr bool kReadFactors = kPaired || !kKinematics;
  constexpr bool kReadViscosity = kPaired && kPart == SweepPart::kAll;
  static_assert(!kPaired || kKinematics, "the momentum pass computes Pi_ij from the new density");
  NeighbourList& nl = nl_;
  const Numerics& num = num_;
  StepFields& f = f_;
  const SweepRecord* rec = f.records.data();
  const std::uint32_t* index = nl.index.data();
  double* factor = nl.factor.data();
  const double* visc = nl.visc.data();
  const WendlandC2 kernel(num.h);
  // F(r) in WendlandC2::gradient_factor's operations.
  const double h = num.h, half_inv_h = kernel.half_inv_h(), scale = kernel.gradient_scale(),
               eps2 = 0.01 * h * h;
  // Pi_ij = (-alpha c_ij mu + beta mu^2) / rho_ij with the means c_ij, rho_ij taken as sums:
  // halving and doubling are exact, so (-alpha (c_i + c_j) mu + 2 beta mu^2) / (rho_i + rho_j)
  // gives the same bits with two multiplications fewer.
  const double alpha_visc = num.alpha_visc, two_beta_visc = 2.0 * num.beta_visc;
  const double repulsion = num.repulsion, r0_squared = num.repulsion_r0 * num.repulsion_r0;
  const auto n_soil = static_cast<std::int64_t>(n_soil_);
  const Mask lane{0, 1, 2, 3, 4, 5, 6, 7};
  const V zero{};
  for (std::size_t i = first; i < last; ++i) {
    const SweepRecord ri = rec[i];
    // Lane sums: correction matrix M (symmetric: a, b = c, d), velocity-gradient sum G,
    // mass-weighted sum Dm for continuity, momentum.
    V ma{}, mb{}, md{}, ga{}, gb{}, gc{}, gd{}, da{}, db{}, dc{}, dd{}, ax{}, ay{};
    const std::size_t end = nl.offset[i + 1];
    for (std::size_t k = nl.offset[i]; k < end; k += kLanes) {
      const std::size_t left = end - k;
      // Past the row's end a lane reads particle i itself and is switched off below.
      std::uint32_t spare[kLanes];
      const std::uint32_t* j = index + k;
      if (left < kLanes) {
        for (std::size_t l = 0; l < kLanes; ++l)
          spare[l] = l < left ? index[k + l] : static_cast<std::uint32_t>(i);
        j = spare;
      }
      V x, y, vx, vy, sxx, syy, sxy, inv_rho, sound, rho, vol, mass;
      gather(rec, j, 0, x, y, vx, vy);
      if constexpr (kMomentum) gather(rec, j, 4, sxx, syy, sxy, inv_rho);
      gather(rec, j, 8, sound, rho, vol, mass);

      const V rx = ri.x - x, ry = ri.y - y;  // x_i - x_j
      const V r2 = rx * rx + ry * ry;
      V fk;
      if constexpr (!kReadFactors) {
        const V half_q = root(r2) * half_inv_h;
        const V t = 1.0 - half_q;
        const Mask live = (half_q < 1.0) & (lane < static_cast<std::int64_t>(left));
        fk = live ? scale * (t * t * t) : zero;  // skin pairs and spare lanes: 0
        if (left >= kLanes) {
          std::memcpy(factor + k, &fk, sizeof fk);
        } else {
          for (std::size_t l = 0; l < left; ++l) factor[k + l] = fk[l];
        }
      } else {  // the factors stored from these very positions (pair_factors, or the kinematics pass)
        if (left >= kLanes) {
          std::memcpy(&fk, factor + k, sizeof fk);
        } else {
          fk = zero;
          for (std::size_t l = 0; l < left; ++l) fk[l] = factor[k + l];
        }
      }
      // V_j grad_i W_ij and m_j grad_i W_ij, with grad_i W_ij = F (x_i - x_j).
      const V mf = mass * fk;
      const V mgx = mf * rx, mgy = mf * ry;
      const V dvx = vx - ri.vx, dvy = vy - ri.vy;  // v_j - v_i

      if constexpr (kKinematics) {
        const V vf = vol * fk;
        const V vgx = vf * rx, vgy = vf * ry;
        // M = sum V_j (x_j - x_i) (x) grad_i W_ij, with x_j - x_i = -(x_i - x_j).
        ma -= rx * vgx;
        mb -= rx * vgy;
        md -= ry * vgy;
        ga += dvx * vgx;
        gb += dvx * vgy;
        gc += dvy * vgx;
        gd += dvy * vgy;
        da -= dvx * mgx;
        db -= dvx * mgy;
        dc -= dvy * mgx;
        dd -= dvy * mgy;
      }

      if constexpr (kMomentum) {
        // Momentum: [(sigma_i + sigma_j)/(rho_i rho_j) - Pi_ij 1] . grad_i W_ij, Pi_ij (Eq. A.9)
        // only where the pair approaches (v_ij . x_ij < 0), as a select rather than a branch.
        V pi;
        if constexpr (kReadViscosity) {  // pair_terms's, in these operations
          if (left >= kLanes) {
            std::memcpy(&pi, visc + k, sizeof pi);
          } else {
            pi = zero;
            for (std::size_t l = 0; l < left; ++l) pi[l] = visc[k + l];
          }
        } else {
          const V vr = -(dvx * rx + dvy * ry);  // (v_i - v_j) . (x_i - x_j)
          const V mu = h * vr / (r2 + eps2);
          pi = vr < 0.0 ? (-alpha_visc * (ri.sound + sound) * mu + two_beta_visc * mu * mu) / (ri.rho + rho)
                        : zero;
        }
        const V kk = ri.inv_rho * inv_rho;
        const V pxx = kk * (ri.sxx + sxx) - pi, pyy = kk * (ri.syy + syy) - pi, pxy = kk * (ri.sxy + sxy);
        ax += pxx * mgx + pxy * mgy;
        ay += pxy * mgx + pyy * mgy;
      }
      if constexpr (kRepel) {
        // D [(r0/r)^12 - (r0/r)^4] (x_i - x_b)/r^2 from each boundary particle b nearer than r0.
        Mask boundary;
        for (std::size_t l = 0; l < kLanes; ++l)
          boundary[l] = static_cast<std::int64_t>(j[l]) >= n_soil ? -1 : 0;
        const Mask near = boundary & (r2 < r0_squared) & (lane < static_cast<std::int64_t>(left));
        std::int64_t any = 0;
        for (std::size_t l = 0; l < kLanes; ++l) any |= near[l];
        if (any != 0) {  // rare: only a particle that has gone into a wall
          const V inv_r2 = 1.0 / r2, q2 = r0_squared * inv_r2, q4 = q2 * q2;
          const V push = near ? repulsion * (q4 * q4 * q4 - q4) * inv_r2 : zero;
          ax += push * rx;
          ay += push * ry;
        }
      }
    }
    if constexpr (kPart == SweepPart::kMomentum) {
      const V s = totals(ax, ay, zero, zero, zero, zero, zero, zero);
      f.ax[i] = s[0] + num.gx - num.damping * ri.vx;
      f.ay[i] = s[1] + num.gy - num.damping * ri.vy;
      continue;
    }
    // The thirteen lane sums, eight and five at a time.
    const V s1 = totals(ma, mb, md, ga, gb, gc, gd, da), s2 = totals(db, dc, dd, ax, ay, zero, zero, zero);
    const Mat2 l = correction_inverse({s1[0], s1[1], s1[1], s1[2]}, num.kernel_correction);
    const double g_a = s1[3], g_b = s1[4], g_c = s1[5], g_d = s1[6];
    // grad v = G L, row-major: (grad v)_ab = dv_a/dx_b.
    const double vxx = g_a * l.a + g_b * l.c;
    const double vxy = g_a * l.b + g_b * l.d;
    const double vyx = g_c * l.a + g_d * l.c;
    const double vyy = g_c * l.b + g_d * l.d;
    f.dxx[i] = vxx;
    f.dyy[i] = vyy;
    f.dxy[i] = 0.5 * (vxy + vyx);
    f.wxy[i] = 0.5 * (vxy - vyx);
    // sum_j m_j v_ij . L^T grad W = sum_ab Dm_ab L_ba
    f.drho[i] = s1[7] * l.a + s2[0] * l.c + s2[1] * l.b + s2[2] * l.d;
    if constexpr (kMomentum) {
      f.ax[i] = s2[3] + num.gx - num.damping * ri.vx;
      f.ay[i] = s2[4] + num.gy - num.damping * ri.vy;
    }
  }
}

}  // namespace

void soil_rates(const Particles& p, NeighbourList& nl, const Numerics& num, StepFields& f) {
  assert(!num.pair_factors || (nl.paired && nl.visc.size() == nl.pairs()));  // as in soil_rows
  const SoilSweep sweep(nl, num, f, p.n_soil);
  // Blocks of equal work: a row costs its pairs plus about four pairs' worth of set-up and sums.
  const auto cost = [&](std::size_t i) {
    return static_cast<double>(nl.offset[i]) + 4.0 * static_cast<double>(i);
  };
  parallel_rows(0, p.n_soil, num.threads, cost,
                [&](std::size_t i) { sweep.rows(i, i + 1, SweepPart::kAll); });
}

void soil_rows(const Particles& p, NeighbourList& nl, const Numerics& num, StepFields& f, std::size_t first,
               std::size_t last, SweepPart part) {
  // With pair_factors the sweep reads what pair_terms stored for this very list.
  assert(!num.pair_factors || (nl.paired && (part != SweepPart::kAll || nl.visc.size() == nl.pairs())));
  SoilSweep(nl, num, f, p.n_soil).rows(first, last, part);
}

}  // namespace caldera::sph::ops
