#pragma once
// One SPH simulation: particles, rigid boundary bodies, a material and the numerics, advanced
// by an explicit step (Eqs. A.3-A.6 of Mullet, Segall & Favero Neto 2023, or its symplectic
// variant: Integrator). Everything a step reads is passed in; nothing here knows about files,
// studies or terminals.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "material/material.hpp"
#include "sph/kernel.hpp"
#include "sph/neighbours.hpp"
#include "sph/parallel.hpp"
#include "sph/particles.hpp"

namespace caldera::sph {

/// A rigid boundary body made of dummy particles (a wall, the trapdoor). Its particles move
/// with its velocity; their stress is extrapolated from the soil each step.
struct Body {
  std::string name;
  double vx = 0.0, vy = 0.0;  ///< velocity of the body (m/s)
  double nx = 0.0, ny = 0.0;  ///< unit normal into the soil; zero where none applies (the soil entry)
  bool free_slip = false;     ///< no tangential friction on the soil (needs a normal)
  /// The contact opens in tension (needs a normal): a particle of the body whose pairs' force
  /// on the soil pulls the soil towards the body (along the normal) drops out of the step's
  /// sweeps (ops::open_contacts, ops::boundary_forces), and takes part again in the first step
  /// in which it pushes.
  bool separates = false;
  double fx = 0.0, fy = 0.0;  ///< force the soil exerts on the body in the last step (N/m)
};

/// How a step advances velocity and stress (Appendix A of Mullet, Segall & Favero Neto 2023).
enum class Integrator {
  /// Eqs. A.3-A.6 as the paper writes them: every rate from the state at the step's start, in one
  /// sweep over the neighbours. Position follows the new velocity (symplectic Euler in x and v),
  /// but velocity and stress advance together from the old state, forward Euler between them: an
  /// undamped elastic wave grows by (omega dt)^2 / 2 a step, which only the artificial viscosity
  /// holds back, and not at every resolution (README, "The time integration").
  kPaper,
  /// The stress, density and strain first, from the velocity gradient at the step's start; then
  /// the momentum from the new stress, and the new velocity moves the particle. Symplectic Euler
  /// in velocity and stress too: an elastic wave neither grows nor decays for omega dt < 2. Two
  /// sweeps over the same positions, the second reusing the first's kernel factors.
  kSymplectic,
};

struct Numerics {
  double h = 0.0;           ///< smoothing length (m)
  double dt = 0.0;          ///< time step (s)
  double young = 0.0;       ///< E, for the numerical sound speed c_s = sqrt(E/rho) (Eq. A.7)
  double alpha_visc = 0.4;  ///< Eq. A.9
  double beta_visc = 0.0;   ///< Eq. A.9
  bool kernel_correction = true;
  /// Let a dummy particle's extrapolated stress (Eq. A.13) go into tension, as the paper's does;
  /// false caps its normal stresses at zero, so that dummies above the soil's free surface (a
  /// wall's top, a half box's mirror), whose weight term makes them tensile, do not pull on it.
  bool boundary_tension = true;
  int threads = 1;
  int sort_every = 20;      ///< steps between spatial sorts, at the first list rebuild once due
  double skin = 0.0;        ///< Verlet skin (m): pairs are listed to 2h + skin; 0 rebuilds every step
  double gx = 0.0, gy = 0.0;  ///< gravity (m/s^2)
  double damping = 0.0;       ///< velocity damping coefficient c in a -= c v (1/s); 0 = none
  /// Repulsion of the soil by the boundary particles (Monaghan 1994): a soil particle closer
  /// than r0 to a boundary particle gets the acceleration D [(r0/r)^12 - (r0/r)^4] (x_i - x_b)/r^2,
  /// and the boundary body the reaction. D (m^2/s^2) = 0 turns it off.
  double repulsion = 0.0;
  double repulsion_r0 = 0.0;  ///< its range (m)
  Integrator integrator = Integrator::kPaper;
  /// Compute each pair's kernel factor F(r) and viscosity Pi_ij once, in a pass over the pairs
  /// before the sweep (ops::pair_terms), and store them in both particles' rows, rather than in
  /// each row's sweep. Both are the same numbers either way round, so the results are the same
  /// bits; only the cost differs (README, "Speed").
  bool pair_factors = false;
};

/// What the neighbour list was built from: it is rebuilt (and the particles re-sorted, when a
/// sort is due) only once some particle has moved more than skin/2 since. Saved with a
/// checkpoint, so that a resumed run rebuilds the very same list.
struct NeighbourState {
  bool built = false;
  long last_sort = 0;             ///< the step of the last spatial sort
  long builds = 0;                ///< list builds so far (a statistic)
  std::vector<double> ref_x, ref_y;  ///< positions at the last build
};

/// What the soil sweep reads of one neighbour, packed so that a neighbour costs three aligned
/// 32-byte loads rather than twelve scattered ones; filled once per step after the boundary
/// particles' stress and velocity are extrapolated (and the soil's and the boundary's stress
/// filled again before the symplectic step's momentum sweep).
struct alignas(32) SweepRecord {
  double x, y, vx, vy;
  double sxx, syy, sxy, inv_rho;
  double sound, rho, volume, mass;
};

/// Per-particle quantities of one step that are not state (recomputed every step).
struct StepFields {
  std::vector<SweepRecord> records;
  std::vector<double> volume, inv_rho, sound;  // m/rho, 1/rho, sqrt(E/rho)
  std::vector<double> ax, ay, drho;            // accelerations, density rate
  std::vector<double> dxx, dyy, dxy, wxy;      // strain rate d and spin omega_xy
  std::vector<double> bfx, bfy;                // force on each boundary particle from the soil
  void resize(std::size_t n);
};

class Simulation {
 public:
  Simulation(Particles particles, std::vector<Body> bodies, const material::Material& material,
             Numerics numerics);

  /// Advances one time step.
  void step();

  Particles& particles() { return particles_; }
  const Particles& particles() const { return particles_; }
  std::vector<Body>& bodies() { return bodies_; }
  const std::vector<Body>& bodies() const { return bodies_; }
  Numerics& numerics() { return numerics_; }
  const Numerics& numerics() const { return numerics_; }
  const material::Material& material() const { return material_; }
  const WendlandC2& kernel() const { return kernel_; }
  const StepFields& fields() const { return fields_; }
  const NeighbourList& neighbours() const { return neighbours_; }

  /// Replaces the particles, step count and time with a saved state (a checkpoint's). The
  /// particles must match the current ones in count, soil count and state variables.
  void restore(Particles particles, long steps, double time, NeighbourState neighbour_state = {});
  const NeighbourState& neighbour_state() const { return list_; }

  long steps() const { return steps_; }
  double time() const { return time_; }

  /// Kinetic energy of the soil, sum of m v^2 / 2 (J/m).
  double kinetic_energy() const;
  /// Elastic strain energy of the soil, sum of V w(sigma) with the material's moduli (J/m).
  double elastic_energy() const;

 private:
  void sort_particles();
  void update_neighbours();
  void integrate(std::size_t first, std::size_t last);  ///< soil particles [first, last)
  void kick_drift(std::size_t first, std::size_t last);  ///< velocity and position
  void update_stress(std::size_t first, std::size_t last);  ///< density, stress, strain
  void move_bodies();

  Particles particles_;
  std::vector<Body> bodies_;
  const material::Material& material_;
  Numerics numerics_;
  WendlandC2 kernel_;
  NeighbourSearch search_;
  NeighbourList neighbours_;
  NeighbourState list_;
  /// How the soil particles are split between threads, for their quantities, their sweep over
  /// the neighbours and their time integration alike: a particle's data stays with one core.
  AdaptiveBlocks soil_blocks_;
  StepFields fields_;
  long steps_ = 0;
  double time_ = 0.0;
};

}  // namespace caldera::sph
