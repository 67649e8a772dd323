#include "material/drucker_prager.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace caldera::material {
namespace {

double radians(double degrees) { return degrees * std::numbers::pi / 180.0; }

/// alpha_phi and k_c of one angle from one tangent and one square root (the plane-strain fits
/// of Eqs. 30-32).
struct Cone {
  double alpha, kc;
};
Cone cone(double cohesion, double phi_degrees) {
  const double t = std::tan(radians(phi_degrees));
  const double root = std::sqrt(9.0 + 12.0 * t * t);
  return {std::sqrt(2.0) * t / root, 3.0 * std::sqrt(2.0) * cohesion / root};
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
  const Cone k = cone(p_.c, p_.phi0);
  alpha0_ = k.alpha;
  kc0_ = k.kc;
}

std::vector<std::string> DruckerPrager::state_variables() const {
  return {"ep_xx", "ep_yy", "ep_zz", "ep_xy", "ep_acc", "phi", "psi"};
}

std::vector<double> DruckerPrager::initial_state() const {
  return {0.0, 0.0, 0.0, 0.0, 0.0, p_.phi0, p_.psi0};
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
  const Cone k = phi_degrees == p_.phi0 ? Cone{alpha0_, kc0_} : cone(p_.c, phi_degrees);
  return s.deviator().norm() + k.alpha * s.trace() - k.kc;
}

Sym3 DruckerPrager::update(const Sym3& stress, const Sym3& de, std::span<double> state) const {
  const Sym3 trial = stress + moduli_.stress_increment(de);
  const double eps_acc = state[kEpAcc];
  const double phi_n = friction(eps_acc);
  const double f_trial = yield(trial, phi_n);
  if (f_trial <= 0.0) return trial;

  const double G = moduli_.G, K = moduli_.K;
  const Sym3 s_trial = trial.deviator();
  const double q_trial = s_trial.norm();  // sqrt(2 J2)
  const double i1_trial = trial.trace();
  const double alpha_psi = dp_alpha(dilatancy(eps_acc));
  // Unit deviatoric flow direction (zero when the trial deviator vanishes: pure volumetric).
  const Sym3 n = q_trial > 0.0 ? (1.0 / q_trial) * s_trial : Sym3{};
  const Sym3 ep_n{state[kEpXX], state[kEpYY], state[kEpZZ], state[kEpXY]};
  const Sym3 m = n + alpha_psi * Sym3::identity();  // dQ/dsigma

  // Yield function at the end of the step for a plastic multiplier dl, with phi softened by the
  // plastic strain that dl implies.
  const auto g = [&](double dl) {
    const Cone k = cone(p_.c, friction((ep_n + dl * m).norm()));
    return (q_trial - 2.0 * G * dl) + k.alpha * (i1_trial - 9.0 * K * alpha_psi * dl) - k.kc;
  };
  const double dl_apex = q_trial / (2.0 * G);  // the deviator vanishes here
  Sym3 result;
  Sym3 dep;
  // Without softening g is linear in dl: the closed-form return.
  const double dl_linear = f_trial / (2.0 * G + 9.0 * K * dp_alpha(phi_n) * alpha_psi);
  const bool cone = q_trial > 0.0 && (p_.softening ? g(dl_apex) <= 0.0 : dl_linear <= dl_apex);
  if (cone) {
    double dl = dl_linear;
    if (p_.softening) {
      // g(0) > 0 >= g(dl_apex): regula falsi with the Illinois modification on the bracket,
      // keeping the end where g <= 0 (never outside the surface). It stops once that end is
      // within 1e-12 of the stress scale of the surface, typically after 3 to 6 evaluations.
      const double tol = 1e-12 * (q_trial + std::abs(dp_alpha(phi_n) * i1_trial) + dp_kc(p_.c, phi_n));
      double lo = 0.0, hi = dl_apex, g_lo = f_trial, g_hi = g(dl_apex);
      int side = 0;
      for (int it = 0; it < 200 && hi - lo > 1e-15 * hi && g_hi < -tol; ++it) {
        double x = hi - g_hi * (hi - lo) / (g_hi - g_lo);
        if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
        const double gx = g(x);
        if (gx > 0.0) {
          lo = x;
          g_lo = gx;
          if (side == 1) g_hi *= 0.5;
          side = 1;
        } else {
          hi = x;
          g_hi = gx;
          if (side == -1) g_lo *= 0.5;
          side = -1;
        }
      }
      dl = hi;
    }
    result = trial - dl * (2.0 * G * n + 3.0 * K * alpha_psi * Sym3::identity());
    dep = dl * m;
  } else {
    // Return to the apex: zero deviator, I1 = k_c/alpha_phi (c cot(phi)); with no friction and
    // no cohesion the material carries no deviator and keeps its mean stress.
    const double a = dp_alpha(phi_n);
    const double p_apex = a > 0.0 ? dp_kc(p_.c, phi_n) / (3.0 * a) : i1_trial / 3.0;
    result = p_apex * Sym3::identity();
    const double p_trial = i1_trial / 3.0;
    dep = (1.0 / (2.0 * G)) * s_trial + ((p_trial - p_apex) / (3.0 * K)) * Sym3::identity();
  }
  const Sym3 ep = ep_n + dep;
  state[kEpXX] = ep.xx;
  state[kEpYY] = ep.yy;
  state[kEpZZ] = ep.zz;
  state[kEpXY] = ep.xy;
  state[kEpAcc] = ep.norm();
  state[kPhi] = friction(state[kEpAcc]);
  state[kPsi] = dilatancy(state[kEpAcc]);
  return result;
}

}  // namespace caldera::material
