#include "sph/simulation.hpp"

#include <algorithm>
#include <span>
#include <stdexcept>

#include "sph/boundary.hpp"
#include "sph/operators.hpp"
#include "sph/parallel.hpp"

namespace caldera::sph {

void StepFields::resize(std::size_t n) {
  for (std::vector<double>* a :
       {&volume, &inv_rho, &sound, &ax, &ay, &drho, &dxx, &dyy, &dxy, &wxy, &bfx, &bfy}) {
    a->resize(n);
  }
  records.resize(n);
}

Simulation::Simulation(Particles particles, std::vector<Body> bodies, const material::Material& material,
                       Numerics numerics)
    : particles_(std::move(particles)),
      bodies_(std::move(bodies)),
      material_(material),
      numerics_(numerics),
      kernel_(numerics.h) {
  if (!(numerics_.h > 0.0) || !(numerics_.dt > 0.0)) {
    throw std::invalid_argument("Simulation: h and dt must be positive");
  }
  if (numerics_.threads < 1) throw std::invalid_argument("Simulation: threads must be >= 1");
  if (numerics_.sort_every < 1) throw std::invalid_argument("Simulation: sort_every must be >= 1");
  for (std::size_t i = particles_.n_soil; i < particles_.size(); ++i) {
    if (particles_.body[i] == kSoil || particles_.body[i] >= bodies_.size()) {
      throw std::invalid_argument("Simulation: boundary particle without a valid body");
    }
  }
  for (const Body& b : bodies_) {
    if (b.free_slip && b.nx * b.nx + b.ny * b.ny == 0.0) {
      throw std::invalid_argument("Simulation: free-slip body '" + b.name + "' has no normal");
    }
  }
  fields_.resize(particles_.size());
}

void Simulation::restore(Particles particles, long steps, double time, NeighbourState neighbour_state) {
  const Particles& now = particles_;
  if (particles.size() != now.size() || particles.n_soil != now.n_soil ||
      particles.state_names != now.state_names) {
    throw std::invalid_argument("Simulation::restore: the saved particles (" + std::to_string(particles.size()) +
                                ", " + std::to_string(particles.n_soil) +
                                " soil) do not match this simulation's (" + std::to_string(now.size()) + ", " +
                                std::to_string(now.n_soil) + " soil) or its state variables");
  }
  if (neighbour_state.built && (neighbour_state.ref_x.size() != now.size() || neighbour_state.ref_y.size() != now.size()))
    throw std::invalid_argument("Simulation::restore: the saved neighbour state has the wrong size");
  particles_ = std::move(particles);
  steps_ = steps;
  time_ = time;
  list_ = std::move(neighbour_state);
  if (list_.built) {  // the list exactly as it was: built from the same positions, same order
    search_.build_pairs(list_.ref_x, list_.ref_y, particles_.n_soil, kernel_.support() + numerics_.skin,
                        numerics_.threads, neighbours_);
  }
}

void Simulation::sort_particles() { particles_.permute(search_.cell_order(particles_, kernel_.support())); }

void Simulation::update_neighbours() {
  const Particles& p = particles_;
  const std::size_t n = p.size();
  bool stale = !list_.built || numerics_.skin <= 0.0;
  if (!stale) {
    // max is exact in any order: the decision does not depend on the thread count.
    double d2 = 0.0;
#pragma omp parallel for num_threads(numerics_.threads) schedule(static) reduction(max : d2)
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = p.x[i] - list_.ref_x[i], dy = p.y[i] - list_.ref_y[i];
      d2 = std::max(d2, dx * dx + dy * dy);
    }
    stale = 4.0 * d2 >= numerics_.skin * numerics_.skin;
  }
  if (stale) {
    if (!list_.built || steps_ - list_.last_sort >= numerics_.sort_every) {
      sort_particles();
      list_.last_sort = steps_;
    }
    search_.build_pairs(particles_.x, particles_.y, particles_.n_soil, kernel_.support() + numerics_.skin,
                        numerics_.threads, neighbours_);
    list_.ref_x = particles_.x;
    list_.ref_y = particles_.y;
    list_.built = true;
    ++list_.builds;
  }
  if (numerics_.pair_factors) {
    if (!neighbours_.paired) NeighbourSearch::pair_up(p.n_soil, numerics_.threads, neighbours_);
    // Room for each entry's Pi_ij where pair_terms stores it (the paper's step), here rather than
    // in the step's parallel region.
    const std::size_t visc = numerics_.integrator == Integrator::kPaper ? neighbours_.pairs() : 0;
    if (neighbours_.visc.size() != visc) neighbours_.visc.resize(visc);
  }
}

void Simulation::step() {
  apply_body_velocities(particles_, bodies_);
  update_neighbours();
  const std::size_t ns = particles_.n_soil, n = particles_.size();
  if (fields_.records.size() != n) fields_.resize(n);  // the phases below write by index
  // One parallel region for the rest of the step: each phase below is a worksharing loop of it
  // (sph/parallel.hpp) ending in a barrier. Nothing in it throws.
#pragma omp parallel num_threads(numerics_.threads)
  {
    // The boundary rows' factors (the soil rows' come with the soil sweep, or with
    // pair_factors from pair_terms below), and the per-particle quantities: the soil's by the
    // threads that own them, the boundary's in equal shares.
    const bool paired = numerics_.pair_factors, paper = numerics_.integrator == Integrator::kPaper;
    const bool separating =
        std::any_of(bodies_.begin(), bodies_.end(), [](const Body& b) { return b.separates; });
    if (!paired) NeighbourSearch::update_factors(particles_, kernel_, numerics_.threads, neighbours_, ns);
    soil_blocks_.run_ranges_untimed(ns, [&](std::size_t first, std::size_t last) {
      ops::particle_quantities(particles_, numerics_, fields_, first, last);
    });
    parallel_for(ns, n, numerics_.threads, [&](std::size_t b) {
      ops::particle_quantities(particles_, numerics_, fields_, b, b + 1);
    });
    extrapolate_boundary(particles_, neighbours_, bodies_, kernel_, numerics_, fields_);
    // Each pair's factor, and for the paper's step its viscosity, once for both rows: after the
    // extrapolation, whose velocities (free-slip walls) enter Pi_ij, and ending in a barrier
    // (parallel_rows), since the boundary forces and the sweep read entries of every row.
    if (paired) ops::pair_terms(particles_, numerics_, neighbours_, fields_, /*viscosity=*/paper);
    if (paper) {
      // The boundary forces need nothing from the soil sweep, so they come before it, and the
      // sweep and the integration then follow each other without a barrier.
      ops::boundary_forces(particles_, neighbours_, bodies_, numerics_, fields_, /*stored_viscosity=*/paired);
      // Each thread sweeps its block of soil rows and then integrates the same particles: the
      // integration of particle i needs only the rates of its own row, so no barrier comes
      // between, and the blocks follow the time the two took together. The plastic particles,
      // whose update costs several times an elastic one's, gather in the shear bands.
      soil_blocks_.run_ranges(ns, [&](std::size_t first, std::size_t last) {
        ops::soil_rows(particles_, neighbours_, numerics_, fields_, first, last);
        integrate(first, last);
      });
    } else {
      // A separating contact that pulls opens before the kinematics, so that the particle is out
      // of both of the step's sweeps (boundary_forces opens those that pull only on the new
      // stress, for the momentum alone).
      if (separating) ops::open_contacts(particles_, neighbours_, bodies_, numerics_, fields_);
      // The kinematics and the new stress, density and strain of each block's particles ...
      soil_blocks_.run_ranges(
          ns,
          [&](std::size_t first, std::size_t last) {
            ops::soil_rows(particles_, neighbours_, numerics_, fields_, first, last, ops::SweepPart::kKinematics);
            update_stress(first, last);
          },
          /*rebalance_after=*/false);
      // ... go into the soil's records (the boundary particles' own quantities have not
      // changed), the boundary's stress is extrapolated from the new stress, and the momentum
      // follows from it at the same positions. The blocks follow both sweeps' time together.
      soil_blocks_.run_ranges_untimed(ns, [&](std::size_t first, std::size_t last) {
        ops::particle_quantities(particles_, numerics_, fields_, first, last);
      });
      extrapolate_boundary(particles_, neighbours_, bodies_, kernel_, numerics_, fields_);
      ops::boundary_forces(particles_, neighbours_, bodies_, numerics_, fields_);
      soil_blocks_.run_ranges(ns, [&](std::size_t first, std::size_t last) {
        ops::soil_rows(particles_, neighbours_, numerics_, fields_, first, last, ops::SweepPart::kMomentum);
        kick_drift(first, last);
      });
    }
    move_bodies();
  }
  ++steps_;
  time_ += numerics_.dt;
}

void Simulation::integrate(std::size_t first, std::size_t last) {
  // Eqs. A.3-A.6 in this order; each particle's updates read only its own values, so the two
  // loops give the bits of one.
  kick_drift(first, last);
  update_stress(first, last);
}

void Simulation::kick_drift(std::size_t first, std::size_t last) {
  Particles& p = particles_;
  const StepFields& f = fields_;
  const double dt = numerics_.dt;
  for (std::size_t i = first; i < last; ++i) {
    // Eqs. A.3-A.4, in this order: the new velocity moves the particle.
    p.vx[i] += f.ax[i] * dt;
    p.vy[i] += f.ay[i] * dt;
    p.x[i] += p.vx[i] * dt;
    p.y[i] += p.vy[i] * dt;
  }
}

void Simulation::update_stress(std::size_t first, std::size_t last) {
  Particles& p = particles_;
  const StepFields& f = fields_;
  const double dt = numerics_.dt;
  for (std::size_t i = first; i < last; ++i) {
    p.rho[i] += f.drho[i] * dt;  // Eq. A.5
    // Jaumann rotation of sigma_n (Eq. A.1, R = dt omega), in place.
    const double r = dt * f.wxy[i];
    const double sxx = p.sxx[i], syy = p.syy[i], sxy = p.sxy[i];
    p.sxx[i] = sxx + 2.0 * r * sxy;
    p.syy[i] = syy - 2.0 * r * sxy;
    p.sxy[i] = sxy + r * (syy - sxx);
    p.exx[i] += f.dxx[i] * dt;  // Eq. A.6
    p.eyy[i] += f.dyy[i] * dt;
    p.exy[i] += f.dxy[i] * dt;
  }
  // Then the constitutive response of the block's particles, in one call.
  const material::PointArrays points{p.sxx.data(), p.syy.data(), p.szz.data(), p.sxy.data(), f.dxx.data(),
                                     f.dyy.data(),  f.dxy.data(), dt,           p.state.data(), p.n_state};
  material_.update_points(points, first, last);
}

void Simulation::move_bodies() {
  Particles& p = particles_;
  const double dt = numerics_.dt;
  parallel_for(p.n_soil, p.size(), numerics_.threads, [&](std::size_t b) {
    p.x[b] += bodies_[p.body[b]].vx * dt;  // rigid bodies move with their own velocity
    p.y[b] += bodies_[p.body[b]].vy * dt;
  });
}

double Simulation::kinetic_energy() const {
  const Particles& p = particles_;
  double e = 0.0;
  for (std::size_t i = 0; i < p.n_soil; ++i) e += 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]);
  return e;
}

double Simulation::elastic_energy() const {
  const Particles& p = particles_;
  const material::ElasticModuli m = material_.moduli();
  double e = 0.0;
  for (std::size_t i = 0; i < p.n_soil; ++i) e += p.mass[i] / p.rho[i] * m.energy_density(p.stress(i));
  return e;
}

}  // namespace caldera::sph
