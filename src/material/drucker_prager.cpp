#include "material/drucker_prager.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>

namespace caldera::material {
namespace {

double radians(double degrees) { return degrees * std::numbers::pi / 180.0; }

/// alpha_phi and k_c of one angle from one tangent and one square root (the plane-strain fits
/// of Eqs. 30-32).
struct Cone {
  double alpha, kc;
  double t, root;  ///< tan(phi) and sqrt(9 + 12 tan^2 phi), for the derivatives
};
Cone cone(double cohesion, double phi_degrees) {
  const double t = std::tan(radians(phi_degrees));
  const double root = std::sqrt(9.0 + 12.0 * t * t);
  const double inv_root = 1.0 / root;
  return {std::sqrt(2.0) * t * inv_root, 3.0 * std::sqrt(2.0) * cohesion * inv_root, t, root};
}

}  // namespace

double dp_alpha(double angle_degrees) { return cone(0.0, angle_degrees).alpha; }

double dp_kc(double cohesion, double phi_degrees) { return cone(cohesion, phi_degrees).kc; }

DruckerPrager::DruckerPrager(const DruckerPragerParams& params)
    : p_(params), moduli_(ElasticModuli::from_young_poisson(params.E, params.nu)) {
  if (!(p_.E > 0.0) || !(p_.nu >= 0.0 && p_.nu < 0.5) || !(p_.c >= 0.0)) {
    throw std::invalid_argument("DruckerPrager: need E > 0, 0 <= nu < 0.5, c >= 0");
  }
  if (!(p_.phi0 >= 0.0 && p_.phi0 < 90.0) || !(p_.phir >= 0.0) || !(p_.psi0 >= 0.0)) {
    throw std::invalid_argument("DruckerPrager: angles must lie in [0, 90) degrees");
  }
  if (p_.psi0 > p_.phi0) {
    throw std::invalid_argument("DruckerPrager: psi0 > phi0 makes the plastic work negative");
  }
  if (p_.phir > p_.phi0) throw std::invalid_argument("DruckerPrager: phir > phi0 is hardening");
  if (p_.softening && !(p_.eta_c > 0.0)) throw std::invalid_argument("DruckerPrager: eta_c must be > 0");
  if (!(p_.dilatancy_cutoff >= 0.0)) throw std::invalid_argument("DruckerPrager: dilatancy_cutoff must be >= 0");
  const Cone k = cone(p_.c, p_.phi0);
  alpha0_ = k.alpha;
  kc0_ = k.kc;
}

std::vector<std::string> DruckerPrager::state_variables() const {
  return {"ep_xx", "ep_yy", "ep_zz", "ep_xy", "ep_acc", "phi", "psi", "alpha_phi", "k_c", "alpha_psi"};
}

std::vector<std::string> DruckerPrager::state_units() const {
  return {"", "", "", "", "", "degrees", "degrees", "", "Pa", ""};
}

std::vector<double> DruckerPrager::initial_state() const {
  // friction(0) rather than phi0: phir + (phi0 - phir) need not round to phi0, and the state
  // must hold exactly what friction() gives for the state's own eps_acc.
  const double phi = friction(0.0), psi = dilatancy(0.0);
  const Cone k = cone(p_.c, phi);
  return {0.0, 0.0, 0.0, 0.0, 0.0, phi, psi, k.alpha, k.kc, dp_alpha(psi)};
}

double DruckerPrager::friction(double eps_acc) const {
  if (!p_.softening) return p_.phi0;
  // exp(-0) is exactly 1: the shortcut for particles that never yielded changes no bit.
  const double decay = eps_acc == 0.0 ? 1.0 : std::exp(-eps_acc / p_.eta_c);
  return p_.phir + (p_.phi0 - p_.phir) * decay;
}

double DruckerPrager::dilatancy(double eps_acc) const {
  if (!p_.softening) return p_.psi0;
  return p_.psi0 * std::exp(-eps_acc / p_.eta_c);
}

double DruckerPrager::yield(const Sym3& s, double phi_degrees) const {
  // The cone at phi0 is computed once (the same operations, so the same bits).
  const Cone k = phi_degrees == p_.phi0 ? Cone{alpha0_, kc0_, 0.0, 0.0} : cone(p_.c, phi_degrees);
  return s.deviator().norm() + k.alpha * s.trace() - k.kc;
}

namespace {

/// The elastic trial of one point and whether it stays inside the cone of its current friction
/// angle (kept in its state: most particles stay elastic in a step and need no tangent and no
/// exponential at all). F = q - R with R = k_c - alpha_phi I1 is <= 0 when q^2 <= R^2 and
/// R >= 0, which needs no square root.
struct Trial {
  Sym3 stress, deviator;
  double i1, q2, reach;
  bool elastic;
};
inline Trial elastic_trial(const ElasticModuli& moduli, const Sym3& stress, const Sym3& de, double alpha_n,
                           double kc_n) {
  Trial t;
  t.stress = stress + moduli.stress_increment(de);
  t.deviator = t.stress.deviator();
  t.i1 = t.stress.trace();
  t.q2 = t.deviator.dot(t.deviator);
  t.reach = kc_n - alpha_n * t.i1;
  t.elastic = t.reach >= 0.0 && t.q2 <= t.reach * t.reach;
  return t;
}

}  // namespace

Sym3 DruckerPrager::update(const Sym3& stress, const Sym3& de, std::span<double> state) const {
  const double alpha_n = state[kAlphaPhi], kc_n = state[kKc];
  const Trial t = elastic_trial(moduli_, stress, de, alpha_n, kc_n);
  const Sym3& trial = t.stress;
  const Sym3& s_trial = t.deviator;
  const double i1_trial = t.i1, q2 = t.q2, reach = t.reach;
  if (t.elastic) return trial;
  const double q_trial = std::sqrt(q2);  // sqrt(2 J2)
  const double f_trial = q_trial - reach;  // yield(trial, phi_n)
  if (f_trial <= 0.0) return trial;

  const double G = moduli_.G, K = moduli_.K;
  const double alpha_psi = state[kAlphaPsi];  // dp_alpha(psi): dilatancy(eps_acc), or 0 past the cut-off
  // Unit deviatoric flow direction (zero when the trial deviator vanishes: pure volumetric).
  const Sym3 n = q_trial > 0.0 ? (1.0 / q_trial) * s_trial : Sym3{};
  const Sym3 ep_n{state[kEpXX], state[kEpYY], state[kEpZZ], state[kEpXY]};
  const Sym3 m = n + alpha_psi * Sym3::identity();  // dQ/dsigma

  // Yield function at the end of the step for a plastic multiplier dl, with phi softened by the
  // plastic strain that dl implies; `at` receives that strain, phi and its cone.
  struct Softened {
    Sym3 ep;
    double eps, decay, phi;
    Cone k;
  };
  const auto g = [&](double dl, Softened& at) {
    at.ep = ep_n + dl * m;
    at.eps = at.ep.norm();
    at.decay = at.eps == 0.0 ? 1.0 : std::exp(-at.eps / p_.eta_c);  // as friction() takes it
    at.phi = p_.phir + (p_.phi0 - p_.phir) * at.decay;
    at.k = cone(p_.c, at.phi);
    return (q_trial - 2.0 * G * dl) + at.k.alpha * (i1_trial - 9.0 * K * alpha_psi * dl) - at.k.kc;
  };
  // -dg/ddl at the point `at` of dl: the elastic fall 2G + 9 K alpha_phi alpha_psi, less the
  // cone's shrinking through dphi/ddl = dphi/deps deps/ddl, with dphi/deps = -(phi - phi_r)/eta_c.
  const auto fall = [&](double dl, const Softened& at) {
    const double r3 = at.k.root * at.k.root * at.k.root;
    const double dt_dphi_r3 = (1.0 + at.k.t * at.k.t) * (std::numbers::pi / 180.0) / r3;
    const double dalpha = 9.0 * std::sqrt(2.0) * dt_dphi_r3;
    const double dkc = -36.0 * std::sqrt(2.0) * p_.c * at.k.t * dt_dphi_r3;
    const double dphi = -(at.phi - p_.phir) / p_.eta_c;
    const double deps = at.eps > 0.0 ? at.ep.dot(m) / at.eps : m.norm();
    return 2.0 * G + 9.0 * K * alpha_psi * at.k.alpha -
           (dalpha * (i1_trial - 9.0 * K * alpha_psi * dl) - dkc) * dphi * deps;
  };
  const double dl_apex = q_trial / (2.0 * G);  // the deviator vanishes here
  Sym3 result;
  Sym3 dep;
  // Without softening g is linear in dl: the closed-form return.
  const double dl_linear = f_trial / (2.0 * G + 9.0 * K * alpha_n * alpha_psi);
  Softened at_hi{};
  double dl = dl_linear;
  bool cone_return = q_trial > 0.0 && dl_linear <= dl_apex;
  if (q_trial > 0.0 && p_.softening) {
    // The return stops at a dl with g(dl) in [-tol, 0]: on or just inside the softened
    // surface, never outside it, within 1e-12 of the stress scale.
    const double tol = 1e-12 * (q_trial + std::abs(alpha_n * i1_trial) + kc_n);
    // g(0) = f_trial > 0. One step softens phi very little, so g is nearly linear: Newton
    // steps from the linear return, aimed at -tol/2 (the middle of the window), usually end in
    // two evaluations.
    double lo = 0.0, g_lo = f_trial, hi = dl_apex, g_hi = 0.0;
    bool bracketed = false;
    double x = dl_linear;
    for (int it = 0; it < 8 && x > lo && x < dl_apex; ++it) {
      Softened at_x;
      const double gx = g(x, at_x);
      if (gx <= 0.0) {
        hi = x;
        g_hi = gx;
        at_hi = at_x;
        bracketed = true;
        break;
      }
      lo = x;
      g_lo = gx;
      x = lo + (g_lo + 0.5 * tol) / fall(x, at_x);  // leaves the loop where g does not fall
    }
    // Otherwise the bracket's upper end is the apex's dl; the return goes to the apex when even
    // there g > 0. The rule is the first root: where g is not monotone (very strong softening)
    // a root the Newton steps find below the apex wins over the apex, and a bracket [lo, apex]
    // with g > 0 at both ends goes to the apex.
    if (!bracketed) g_hi = g(dl_apex, at_hi);
    cone_return = g_hi <= 0.0;
    // Regula falsi with the Illinois modification on [lo, hi], keeping the end where g <= 0,
    // until that end is within tol of the surface.
    int side = 0;
    for (int it = 0; cone_return && it < 200 && hi - lo > 1e-15 * hi && g_hi < -tol; ++it) {
      double xr = hi - g_hi * (hi - lo) / (g_hi - g_lo);
      if (!(xr > lo && xr < hi)) xr = 0.5 * (lo + hi);
      Softened at_x;
      const double gx = g(xr, at_x);
      if (gx > 0.0) {
        lo = xr;
        g_lo = gx;
        if (side == 1) g_hi *= 0.5;
        side = 1;
      } else {
        hi = xr;
        g_hi = gx;
        at_hi = at_x;
        if (side == -1) g_lo *= 0.5;
        side = -1;
      }
    }
    dl = hi;
  }
  if (cone_return) {
    result = trial - dl * (2.0 * G * n + 3.0 * K * alpha_psi * Sym3::identity());
    dep = dl * m;
  } else {
    // Return to the apex: zero deviator, I1 = k_c/alpha_phi (c cot(phi)); with no friction and
    // no cohesion the material carries no deviator and keeps its mean stress.
    const double p_apex = alpha_n > 0.0 ? kc_n / (3.0 * alpha_n) : i1_trial / 3.0;
    result = p_apex * Sym3::identity();
    const double p_trial = i1_trial / 3.0;
    dep = (1.0 / (2.0 * G)) * s_trial + ((p_trial - p_apex) / (3.0 * K)) * Sym3::identity();
  }
  const Sym3 ep = ep_n + dep;
  state[kEpXX] = ep.xx;
  state[kEpYY] = ep.yy;
  state[kEpZZ] = ep.zz;
  state[kEpXY] = ep.xy;
  // After a softened return to the cone, ep = ep_n + hi m is the very strain g(hi) was
  // evaluated at (the same operations), so its norm, phi and cone are known already.
  const bool known = cone_return && p_.softening;
  const double eps = known ? at_hi.eps : ep.norm();
  state[kEpAcc] = eps;
  const double phi = known ? at_hi.phi : friction(eps);
  state[kPhi] = phi;
  // psi0 exp(-eps/eta_c) with the exponential friction() took, where it took one.
  double psi = !p_.softening ? p_.psi0 : p_.psi0 * (known ? at_hi.decay : std::exp(-eps / p_.eta_c));
  if (p_.dilatancy_cutoff > 0.0 && ep.trace() >= p_.dilatancy_cutoff) psi = 0.0;
  state[kPsi] = psi;
  const Cone k = known ? at_hi.k : cone(p_.c, phi);
  state[kAlphaPhi] = k.alpha;
  state[kKc] = k.kc;
  state[kAlphaPsi] = dp_alpha(psi);
  return result;
}

void DruckerPrager::update_points(const PointArrays& a, std::size_t first, std::size_t last) const {
  // In chunks: first the elastic trial of every point, keeping those that stay elastic, then the
  // plastic return of the others, one after another. The returns then follow each other without
  // the elastic points' branches between them, so the processor overlaps one return's long
  // chain of dependent operations with the next one's. Each point's result is update()'s.
  constexpr std::size_t kChunk = 256;
  std::uint32_t plastic[kChunk];
  for (std::size_t begin = first; begin < last; begin += kChunk) {
    const std::size_t end = std::min(begin + kChunk, last);
    std::size_t count = 0;
    for (std::size_t i = begin; i < end; ++i) {
      const Sym3 de{a.dxx[i] * a.dt, a.dyy[i] * a.dt, 0.0, a.dxy[i] * a.dt};
      const double* state = a.state + i * a.n_state;
      const Trial t = elastic_trial(moduli_, {a.sxx[i], a.syy[i], a.szz[i], a.sxy[i]}, de, state[kAlphaPhi], state[kKc]);
      if (t.elastic) {
        a.sxx[i] = t.stress.xx;
        a.syy[i] = t.stress.yy;
        a.szz[i] = t.stress.zz;
        a.sxy[i] = t.stress.xy;
      } else {
        plastic[count++] = static_cast<std::uint32_t>(i - begin);
      }
    }
    for (std::size_t k = 0; k < count; ++k) {
      const std::size_t i = begin + plastic[k];
      update_each(*this, a, i, i + 1);
    }
  }
}

}  // namespace caldera::material
