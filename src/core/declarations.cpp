// The declaration of every parameter a study may set. Add a parameter here, once; parsing,
// `caldera params` and error messages follow from it.

#include <limits>

#include "core/params.hpp"

namespace caldera {
namespace {

ParamSpec real(std::string key, std::string unit, std::optional<Bound> lo, std::optional<Bound> hi,
               std::optional<double> fallback, std::string description, bool physics = true) {
  ParamSpec s;
  s.key = std::move(key);
  s.type = ParamType::Real;
  s.unit = std::move(unit);
  s.min = lo;
  s.max = hi;
  if (fallback) s.fallback = ParamValue{*fallback};
  s.description = std::move(description);
  s.physics = physics;
  return s;
}

ParamSpec integer(std::string key, std::int64_t lo, std::int64_t hi, std::int64_t fallback,
                  std::string description, bool physics = true) {
  ParamSpec s;
  s.key = std::move(key);
  s.type = ParamType::Integer;
  s.min = Bound{static_cast<double>(lo)};
  s.max = Bound{static_cast<double>(hi)};
  s.fallback = ParamValue{fallback};
  s.description = std::move(description);
  s.physics = physics;
  return s;
}

ParamSpec choice(std::string key, std::vector<std::string> choices, std::string fallback,
                 std::string description, bool physics = true) {
  ParamSpec s;
  s.key = std::move(key);
  s.type = ParamType::Choice;
  s.choices = std::move(choices);
  s.fallback = ParamValue{std::move(fallback)};
  s.description = std::move(description);
  s.physics = physics;
  return s;
}

ParamSpec text(std::string key, std::string fallback, std::string derived, std::string description) {
  ParamSpec s;
  s.key = std::move(key);
  s.type = ParamType::Text;
  if (derived.empty()) s.fallback = ParamValue{std::move(fallback)};
  s.derived_default = std::move(derived);
  s.description = std::move(description);
  s.physics = false;
  return s;
}

ParamSpec boolean(std::string key, bool fallback, std::string description) {
  ParamSpec s;
  s.key = std::move(key);
  s.type = ParamType::Boolean;
  s.fallback = ParamValue{fallback};
  s.description = std::move(description);
  return s;
}

constexpr Bound closed(double v) { return Bound{v, false}; }
constexpr Bound open(double v) { return Bound{v, true}; }

std::vector<ParamSpec> make_declarations() {
  std::vector<ParamSpec> d;
  // --- the study itself (not physics) ---
  d.push_back(text("study.name", "", "the study file's name without .toml",
                   "name of the study, used in reports and the catalogue"));
  d.push_back(text("study.description", "", "", "free text describing the study"));

  // --- scene: the 2-D plane-strain trapdoor box ---
  d.push_back(choice("scene.type", {"trapdoor"}, "trapdoor",
                     "scene builder: a box of soil with a trapdoor centred in its base"));
  d.push_back(real("scene.L", "m", open(0), closed(1e5), 0.6, "inner width of the box"));
  d.push_back(real("scene.H", "m", open(0), closed(1e5), 0.2, "height of the soil layer"));
  d.push_back(real("scene.B", "m", open(0), closed(1e5), 0.2, "width of the trapdoor, centred in the base"));
  d.push_back(real("scene.dx", "m", open(0), closed(1e3), 0.004,
                   "initial particle spacing (square lattice); L, H and B must be multiples of it"));
  d.push_back(choice("scene.wall", {"no-slip", "free-slip"}, "no-slip",
                     "condition of the side walls, the base and the trapdoor on the soil's tangential "
                     "motion"));
  d.push_back(choice("scene.symmetry", {"full", "half"}, "full",
                     "half: only the left half of the box, with a free-slip mirror wall on the "
                     "trapdoor's centre line (half the particles; valid while the solution is "
                     "symmetric, which a full run's asymmetry metrics show)"));
  d.back().identity_when_set = true;
  d.push_back(real("scene.wall_above", "m", closed(0), closed(1e5), 0.0,
                   "how far the side walls rise above the soil's surface (0: they end at it, and at "
                   "H >= 0.3 m the free surface's corner particle can climb over a wall's top)"));
  d.back().identity_when_set = true;
  d.push_back(real("scene.jitter", "dx", closed(0), open(0.5), 0.0,
                   "how far each soil particle starts off its square-lattice site, at most, as a "
                   "fraction of dx (a fixed, mirror-symmetric pattern; 0: on the lattice)"));
  d.back().identity_when_set = true;
  d.push_back(integer("scene.jitter_seed", 0, 1000000000, 1,
                      "which fixed pattern scene.jitter draws (runs that differ only in it measure how "
                      "much an answer owes to where the particles started)"));
  d.back().identity_when_set = true;
  d.push_back(choice("scene.contact", {"bonded", "separating"}, "bonded",
                     "how the soil meets the walls, the base and the trapdoor: 'bonded', the paper's "
                     "dummy particles, which carry whatever tension a cohesive soil has; 'separating', "
                     "a dummy particle whose force on the soil would pull the soil towards its body "
                     "drops out of the step, so the contact opens there and closes again where it "
                     "pushes (a half box's mirror stays bonded)"));
  d.back().identity_when_set = true;
  d.push_back(choice("scene.slot_wall", {"free-slip", "no-slip"}, "free-slip",
                     "condition of the two slot walls that continue the base down beside a lowered "
                     "trapdoor (not in the paper; they stand for the smooth guide of the apparatus)"));
  d.push_back(real("scene.g", "m/s^2", open(0), closed(100), 9.81, "gravitational acceleration (downward)"));

  // --- material ---
  d.push_back(choice("material.model", {"elastic", "drucker-prager"}, "elastic",
                     "constitutive model: linear isotropic elasticity, or non-associative "
                     "Drucker-Prager plasticity (Eqs. 29-32)"));
  d.push_back(real("material.rho", "kg/m^3", closed(1), closed(1e5), 1800.0, "initial mass density"));
  d.push_back(real("material.E", "Pa", open(0), closed(1e13), 1.0e7, "Young's modulus"));
  d.push_back(real("material.nu", "", closed(0), open(0.5), 0.3, "Poisson's ratio"));
  d.push_back(real("material.c", "Pa", closed(0), closed(1e10), 0.0, "cohesion (Drucker-Prager, Eq. 30)"));
  d.push_back(real("material.phi0", "degrees", closed(0), closed(89), 30.0,
                   "initial (peak) friction angle (Eqs. 30, 33)"));
  {
    ParamSpec s = real("material.phir", "degrees", closed(0), closed(89), std::nullopt,
                       "residual friction angle, reached after softening (Eq. 33); at most phi0");
    s.derived_default = "phi0 (no softening of the friction)";
    d.push_back(std::move(s));
  }
  d.push_back(real("material.psi0", "degrees", closed(0), closed(89), 0.0,
                   "initial dilatancy angle (Eqs. 32, 34); at most phi0"));
  d.push_back(boolean("material.softening", false,
                      "soften phi and psi with the accumulated plastic strain (Eqs. 33-34); "
                      "otherwise they stay phi0 and psi0"));
  d.push_back(real("material.eta_c", "", open(0), closed(1e9), 0.1,
                   "characteristic plastic strain of the softening (Eqs. 33-34)"));
  {
    ParamSpec s = real("material.ell", "m", open(0), closed(1e5), std::nullopt,
                       "intrinsic length: when given, eta_c = ell/h (Eq. 35); not with eta_c");
    s.derived_default = "none (eta_c is used)";
    d.push_back(std::move(s));
  }
  {
    ParamSpec s = real("material.dilatancy_cutoff", "", open(0), closed(1e3), std::nullopt,
                       "dilatancy cut-off: once a particle's plastic volumetric strain (dilation "
                       "positive) reaches this, its psi is 0 and it dilates no further (not in the paper)");
    s.derived_default = "none (no cut-off)";
    d.push_back(std::move(s));
  }

  // --- numerics ---
  d.push_back(real("numerics.h_over_dx", "", closed(1.0), closed(2.5), 1.5,
                   "smoothing length h over the particle spacing; the kernel support is 2h"));
  d.push_back(real("numerics.cfl", "", open(0), closed(5), 0.1,
                   "time step coefficient a in dt = a h / sqrt(E/rho) (Eq. A.7)"));
  d.push_back(real("numerics.alpha_visc", "", closed(0), closed(10), 0.4,
                   "linear artificial viscosity coefficient (Eq. A.9)"));
  d.push_back(real("numerics.beta_visc", "", closed(0), closed(10), 0.0,
                   "quadratic artificial viscosity coefficient (Eq. A.9)"));
  d.push_back(
      boolean("numerics.kernel_correction", true,
              "correct the kernel gradient in the velocity gradient and continuity (Eqs. A.11-A.12)"));
  d.push_back(boolean("numerics.boundary_tension", true,
                      "let a dummy particle's extrapolated stress (Eq. A.13) go into tension, as the paper's "
                      "does; false caps its normal stresses at zero, so that dummies above the soil's free "
                      "surface (a wall's top, a half box's mirror), which the weight term makes tensile, do "
                      "not pull on it"));
  d.back().identity_when_set = true;
  d.push_back(real("numerics.wall_repulsion", "", closed(0), closed(100), 0.0,
                   "strength of a short-range repulsion that each boundary particle exerts on the soil "
                   "particles closer than 0.75 dx (Monaghan 1994), as a multiple of g H; it acts only on "
                   "a particle that has gone into a wall's dummy layers (a soil particle at rest is dx from "
                   "the first layer), such as the one at a lowered trapdoor's edge; 0 turns it off"));
  d.back().identity_when_set = true;
  d.push_back(choice("numerics.integrator", {"paper", "symplectic"}, "paper",
                     "time step: 'paper' advances velocity and stress together from the step's start "
                     "(Eqs. A.3-A.6), which lets undamped elastic waves grow unless the artificial "
                     "viscosity holds them back; 'symplectic' updates the stress first and the velocity "
                     "from the new stress, which keeps them bounded and is stable at larger numerics.cfl"));
  d.back().identity_when_set = true;
  d.push_back(integer("numerics.sort_every", 1, 1000000, 20,
                      "re-sort the particles by cell every this many steps (changes round-off only)"));
  d.push_back(real("numerics.skin", "h", closed(0), closed(2), 0.1,
                   "Verlet skin in units of h: neighbours are listed to 2h + skin and the list is rebuilt once a "
                   "particle has moved skin/2 (0 rebuilds every step; changes round-off only)"));
  d.push_back(
      choice("numerics.factors", {"rows", "pairs"}, "rows",
             "where each pair's kernel factor and artificial viscosity are computed: 'rows' in each "
             "particle's sweep over its neighbours (twice per pair), 'pairs' once per pair in a pass of "
             "its own, stored for both rows (12 bytes more per neighbour); the same results to "
             "the bit, at another cost (README, \"Speed\")",
             /*physics=*/false));
  d.push_back(
      integer("numerics.threads", 0, 4096, 0,
              "OpenMP threads; 0 uses every available core, and more than four a core are cut to four a "
              "core (results do not depend on it)",
              /*physics=*/false));

  // --- stage: geostatic initialisation ---
  d.push_back(choice("stages.geostatic.init", {"k0", "gravity"}, "k0",
                     "k0: start from sigma_yy = -rho g depth, sigma_xx = sigma_zz = K0 sigma_yy and relax; "
                     "gravity: start unstressed and load by gravity with damping"));
  {
    ParamSpec s = real("stages.geostatic.K0", "", closed(0), closed(10), std::nullopt,
                       "lateral earth pressure coefficient of the k0 start");
    s.derived_default = "nu/(1-nu), the elastic value";
    d.push_back(std::move(s));
  }
  d.push_back(real("stages.geostatic.damping", "", closed(0), closed(10), 1.0,
                   "velocity damping as a fraction of critical for the column's fundamental mode"));
  d.push_back(
      real("stages.geostatic.kinetic_tol", "", open(0), open(1), 1e-6,
           "stop when kinetic over elastic strain energy stays below this for one fundamental period"));
  d.push_back(integer("stages.geostatic.max_steps", 1, 1000000000, 200000,
                      "give up (the run fails) if not converged within this many steps"));

  // --- stage: trapdoor lowering ---
  d.push_back(real("stages.lowering.speed", "m/s", open(0), closed(1e4), 0.01,
                   "final downward speed of the trapdoor"));
  d.push_back(real("stages.lowering.delta_max", "m", open(0), closed(1e5), 0.04,
                   "trapdoor displacement at which the lowering stops"));
  d.push_back(boolean("stages.lowering.enabled", true,
                      "lower the trapdoor and analyse the result; false stops after the geostatic stage"));
  {
    ParamSpec s = real("stages.lowering.ramp", "m", closed(0), closed(1e5), std::nullopt,
                       "displacement over which the speed rises from rest, as (1 - cos)/2 in time");
    s.derived_default = "the larger of delta_max/100 and pi speed^2/(0.4 g) (peak acceleration g/10)";
    d.push_back(std::move(s));
  }
  {
    ParamSpec s = real("stages.lowering.record_every", "m", open(0), closed(1e5), std::nullopt,
                       "displacement between samples of the load curve F_y(delta) (each the mean over its "
                       "interval)");
    s.derived_default = "delta_max/400";
    d.push_back(std::move(s));
  }

  // --- analysis: the shear-band angle ---
  d.push_back(
      integer("analysis.theta_count", 2, 100000, 20,
              "particles of largest accumulated shear strain per side that the theta line is fit through"));
  d.push_back(
      real("analysis.extent_fraction", "", open(0), open(1), 0.25,
           "share of a side's largest shear strain above which a particle is in the shearing region"));

  // --- output (not physics) ---
  {
    ParamSpec s =
        real("output.snapshots", "m", closed(0), closed(1e5), std::nullopt,
             "trapdoor displacements at which field snapshots are written (the final state always is; "
             "one at or past stages.lowering.delta_max is left out)",
             false);
    s.type = ParamType::RealList;
    s.fallback = ParamValue{RealList{}};
    d.push_back(std::move(s));
  }
  d.push_back(integer("output.guard_every", 1, 1000000, 10,
                      "steps between checks for NaN, runaway speed, escaped particles and density", false));
  d.push_back(real("output.checkpoint_every", "s", closed(0), closed(1e7), 300.0,
                   "wall-clock seconds between checkpoints (0: none on the clock; stages still end with one)",
                   false));
  d.push_back(integer("output.checkpoint_steps", 0, std::numeric_limits<std::int32_t>::max(), 0,
                      "steps between checkpoints (0: none by step count)", false));
  d.push_back(integer("output.checkpoints_kept", 1, 1000, 2, "how many of the newest checkpoints a run keeps",
                      false));
  return d;
}

}  // namespace

const std::vector<ParamSpec>& declared_parameters() {
  static const std::vector<ParamSpec> declarations = make_declarations();
  return declarations;
}

}  // namespace caldera
