// The checks across a run's parameters that no single declaration can make: ψ0 ≤ φ0, the
// trapdoor's edges on the lattice, the box's size, the step against the ramp. Each names the key
// the user set and what was expected.

#include "study/cross_check.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "stage/stage.hpp"
#include "study/runner.hpp"

namespace caldera {
namespace {

/// The most particles, soil and dummy, a study's box may hold.
constexpr double kMaxParticles = 1e8;
/// The most samples a run's load curve may hold (400 by default).
constexpr double kMaxLoadSamples = 1e6;
/// The most steps a lowering may take (the paper's box takes 1.4e5).
constexpr double kMaxLoweringSteps = 1e10;

/// Ratio to the nearest whole number of dx, within a relative 1e-6 for round-off in the input.
bool is_multiple(double value, double dx) {
  const double ratio = value / dx;
  const double n = std::nearbyint(ratio);
  return n >= 1 && std::fabs(ratio - n) <= 1e-6 * n;
}

/// Derived quantities carry round-off (0.20199999999999999); six significant digits hide it.
std::string approx(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string fv(double v) { return format_value(ParamValue{v}); }

}  // namespace

void cross_check(const ParamSet& params, const std::function<std::string(const char*)>& where) {
  const double phi0 = params.real("material.phi0");
  const double psi0 = params.real("material.psi0");
  const double phir = params.has("material.phir") ? params.real("material.phir") : phi0;
  const std::string& angle = find_parameter("material.phi0")->unit;
  if (psi0 > phi0) {
    throw InputError(where("material.psi0") + ": material.psi0: expected psi0 <= phi0 = " + fv(phi0) + " " +
                     angle +
                     " (a dilatancy angle above the friction angle makes the plastic work "
                     "negative), got " +
                     fv(psi0));
  }
  if (phir > phi0) {
    throw InputError(where("material.phir") + ": material.phir: expected phir <= phi0 = " + fv(phi0) + " " +
                     angle + " (the residual friction angle cannot exceed the peak), got " + fv(phir));
  }
  if (params.real("material.c") == 0.0) {
    // The cone F = sqrt(2 J2) <= 0 holds no shear stress at all: a fluid without viscosity. With
    // softening the soil reaches phir wherever it shears long enough.
    const bool softens = params.boolean("material.softening");
    const char* key = phi0 == 0.0 ? "material.phi0" : softens && phir == 0.0 ? "material.phir" : nullptr;
    if (key != nullptr) {
      const std::string name = std::string(key).substr(9);
      throw InputError(where(key) + ": " + key + ": expected " + name + " > 0 " + angle +
                       " where material.c = 0 Pa (a soil with neither friction nor cohesion has no shear "
                       "strength" +
                       (name == "phir" ? " once it has softened" : "") + "), got 0.0");
    }
  }
  if (const double k = params.real("numerics.wall_repulsion"); k > 0.0) {
    // The repulsion's stiffness at its range r0 = 0.75 dx is 8 D / r0^2 (D = k g H), and grows as
    // (r0/r)^14 inside it: keep omega dt <= 0.1 at r0, so that the explicit step stays stable
    // (omega dt < 2) wherever the repulsion stops a particle (r > 0.8 r0 against any push the
    // soil gives it). k = 1 gives 0.015-0.03 in the scenes of workflows/.
    const sph::Numerics numerics = make_numerics(params);  // the step and the range the run will take
    const double dt = numerics.dt, r0 = numerics.repulsion_r0;
    const double gh = params.real("scene.g") * params.real("scene.H");
    const double k_max = (0.1 * r0 / dt) * (0.1 * r0 / dt) / (8.0 * gh);
    if (gh > 0.0 && k > k_max) {
      throw InputError(where("numerics.wall_repulsion") + ": numerics.wall_repulsion: expected at most " +
                       approx(k_max) + " with this scene's time step (" + approx(dt) +
                       " s; a stiffer repulsion would make the explicit step unstable), got " + fv(k));
    }
  }
  if (params.is_set("scene.jitter_seed") && params.integer("scene.jitter_seed") != 1 &&
      params.real("scene.jitter") == 0.0) {
    // The seed picks a pattern only for a start off the lattice; without one it would give the
    // same box a new run id.
    throw InputError(where("scene.jitter_seed") +
                     ": scene.jitter_seed: expected scene.jitter > 0 (the seed picks the off-lattice "
                     "pattern; on the lattice it changes nothing), got scene.jitter = 0");
  }
  if (params.is_set("material.ell") && params.is_set("material.eta_c")) {
    throw InputError(where("material.ell") +
                     ": material.ell: expected either material.eta_c or material.ell "
                     "(eta_c = ell/h, Eq. 35), not both");
  }

  const double L = params.real("scene.L");
  const double B = params.real("scene.B");
  const double dx = params.real("scene.dx");
  const std::string& m = find_parameter("scene.dx")->unit;
  if (B >= L) {
    throw InputError(where("scene.B") + ": scene.B: expected less than scene.L = " + fv(L) + " " + m +
                     ", got " + fv(B));
  }
  // The box in particles, soil and dummy: a bound that turns a mistyped dx into an error
  // instead of a process that asks for terabytes (772 bytes a particle, "Speed" in README.md).
  // `layers` is the boundary's, as scene/trapdoor.cpp builds it.
  const double H = params.real("scene.H");
  const double layers = std::max(3.0, std::ceil(2.0 * params.real("numerics.h_over_dx") - 1e-9));
  const double columns = (params.text("scene.symmetry") == "half" ? 0.5 : 1.0) * L / dx;
  const double particles =
      columns * (H / dx) + layers * (2.0 * ((H + params.real("scene.wall_above")) / dx + layers) + columns);
  if (!(particles <= kMaxParticles)) {
    // Four keys make the count; the message is placed at one given on the command line, where
    // one is (most likely the one just changed), else at dx, and names all four.
    const char* blame = "scene.dx";
    for (const char* key : {"scene.L", "scene.H", "scene.wall_above", "scene.dx"})
      if (params.origin(key).source == "--set") blame = key;
    throw InputError(where(blame) + ": " + std::string(blame) + ": expected a box of at most " +
                     approx(kMaxParticles) + " particles, got about " + approx(particles) +
                     " from scene.dx = " + fv(dx) + " " + m + ", scene.L = " + fv(L) + " " + m +
                     ", scene.H = " + fv(H) + " " + m +
                     " and scene.wall_above = " + fv(params.real("scene.wall_above")) + " " + m);
  }
  for (const char* key : {"scene.H", "scene.B", "scene.L"}) {
    const double v = params.real(key);
    if (!is_multiple(v, dx)) {
      throw InputError(where(key) + ": " + key + ": expected a multiple of scene.dx = " + fv(dx) + " " + m +
                       ", got " + fv(v) + " (" + approx(v / dx) + " dx)");
    }
  }
  // The θ fits take a side's `theta_count` most strained soil particles: more than a side holds
  // would fit the whole side, an angle of nothing.
  const double side = 0.5 * (L / dx) * (H / dx);
  if (static_cast<double>(params.integer("analysis.theta_count")) > side) {
    throw InputError(where("analysis.theta_count") + ": analysis.theta_count: expected at most the " +
                     approx(std::floor(side)) + " soil particles on one side of the centre line, got " +
                     std::to_string(params.integer("analysis.theta_count")));
  }
  if (params.text("scene.symmetry") == "half" && (!is_multiple(L, 2.0 * dx) || !is_multiple(B, 2.0 * dx))) {
    throw InputError(
        where("scene.symmetry") +
        ": scene.symmetry: \"half\" expects scene.L and scene.B to be even multiples of scene.dx = " +
        fv(dx) + " " + m + " (the centre line between two columns), got L = " + approx(L / dx) +
        " dx, B = " + approx(B / dx) + " dx");
  }
  if (params.text("scene.symmetry") == "half") {
    // The trapdoor's right half is carried by dummy columns beside the centre line below the
    // base: as many as the boundary has layers, so the half trapdoor must be at least that wide.
    if (B / dx / 2.0 < layers - 1e-9) {
      throw InputError(where("scene.symmetry") +
                       ": scene.symmetry: \"half\" expects scene.B to be at least " + approx(2.0 * layers) +
                       " dx (twice the boundary's " + approx(layers) + " layers), got " + approx(B / dx) +
                       " dx");
    }
  }
  const double half = (L - B) / 2;
  if (!is_multiple(half, dx)) {
    // Blame a key the file set: B, else L, else dx.
    const std::string key = params.is_set("scene.B")    ? "scene.B"
                            : params.is_set("scene.L")  ? "scene.L"
                            : params.is_set("scene.dx") ? "scene.dx"
                                                        : "scene.B";
    throw InputError(where(key.c_str()) + ": " + key +
                     ": expected (scene.L - scene.B)/2 to be a multiple of scene.dx = " + fv(dx) + " " + m +
                     " so the trapdoor's edges fall between particles, got (L - B)/2 = (" + fv(L) + " - " +
                     fv(B) + ")/2 = " + approx(half) + " " + m + " (" + approx(half / dx) + " dx)");
  }
  // The geostatic stage checks its stress on the soil farther than 2h from every wall and the
  // surface (stage/geostatic.cpp): a box with no such particle cannot pass it. The particles
  // start at (k + 1/2) dx, so this asks the same of those sites, and of a start off the lattice
  // the same with its jitter to spare. A site exactly 2h away is taken: the stage checks the
  // particles where its settling left them, a hair from where they started, so such a tie is
  // the run's to decide. A half box's soil ends at L/2.
  const double margin = 2.0 * (params.real("numerics.h_over_dx") * dx) - 1e-9 * dx;
  const double slack = params.real("scene.jitter") * dx;
  const auto has_site = [&](double length, long sites) {
    for (long k = 0; k < sites; ++k) {
      const double at = (static_cast<double>(k) + 0.5) * dx;
      if (at - slack > margin && length - at - slack > margin) return true;
    }
    return false;
  };
  // The least length (a whole number of dx) that has such a site, for the message.
  const auto least = [&](long from) {
    long n = from;
    while (!has_site(static_cast<double>(n) * dx, n)) ++n;
    return static_cast<double>(n) * dx;
  };
  const std::string why =
      " (the geostatic check needs soil farther than 2h = " +
      approx(2.0 * params.real("numerics.h_over_dx") * dx) + " " + m +
      (slack > 0.0 ? ", and the start's jitter " + approx(slack) + " " + m + " more," : "");
  const long rows = std::lround(H / dx), columns_all = std::lround(L / dx);
  if (!has_site(H, rows)) {
    throw InputError(where("scene.H") + ": scene.H: expected at least " + approx(least(rows + 1)) + " " + m +
                     why + " from the base and the surface), got " + fv(H));
  }
  const long soil_columns = params.text("scene.symmetry") == "half" ? columns_all / 2 : columns_all;
  if (!has_site(L, soil_columns)) {
    throw InputError(where("scene.L") + ": scene.L: expected at least " + approx(least(columns_all + 1)) +
                     " " + m + why + " from both side walls), got " + fv(L));
  }

  // The lowering's ramp within its displacement.
  if (params.boolean("stages.lowering.enabled")) {
    const double delta_max = params.real("stages.lowering.delta_max");
    const std::string& unit = find_parameter("stages.lowering.delta_max")->unit;
    const double ramp = stage::lowering_ramp(params);
    if (ramp > delta_max) {
      // The analysis reads the load from the ramp's end on (stage/analysis.cpp).
      if (params.has("stages.lowering.ramp")) {
        throw InputError(
            where("stages.lowering.ramp") +
            ": stages.lowering.ramp: expected at most stages.lowering.delta_max = " + fv(delta_max) + " " +
            unit + " (the analysis reads the load after the ramp), got " + fv(ramp));
      }
      throw InputError(
          where("stages.lowering.delta_max") +
          ": stages.lowering.delta_max: expected at least the ramp the speed needs, " + approx(ramp) + " " +
          unit + " (pi V^2 / (0.4 g) at stages.lowering.speed = " + fv(params.real("stages.lowering.speed")) +
          " m/s; the analysis reads the load after it), got " + fv(delta_max) +
          "; lower the speed or set stages.lowering.ramp");
    }
    // The lowering's steps: a speed, a CFL coefficient or a displacement mistyped by orders of
    // magnitude would run for ever. The ramp at half the speed on average costs as much again
    // as its length at full speed.
    {
      const double speed = params.real("stages.lowering.speed");
      const double dt = make_numerics(params).dt;
      const double steps = (delta_max + ramp) / (speed * dt);
      if (!(steps <= kMaxLoweringSteps)) {
        const char* key = params.has("stages.lowering.speed")       ? "stages.lowering.speed"
                          : params.has("stages.lowering.delta_max") ? "stages.lowering.delta_max"
                                                                    : "numerics.cfl";
        throw InputError(where(key) + ": " + key + ": expected a lowering of at most 1e10 steps, got " +
                         approx(steps) + " (stages.lowering.delta_max = " + fv(delta_max) + " " + unit +
                         " and a ramp of " + approx(ramp) + " " + unit +
                         " at stages.lowering.speed = " + fv(speed) + " m/s, a step of " + approx(dt) +
                         " s from numerics.cfl = " + fv(params.real("numerics.cfl")) +
                         "); raise the speed or the CFL coefficient, or lower " + "delta_max");
      }
    }
    // The load curve's samples, each held in memory and catalogued as a row.
    if (params.has("stages.lowering.record_every")) {
      const double every = params.real("stages.lowering.record_every");
      if (every < delta_max / kMaxLoadSamples) {
        throw InputError(where("stages.lowering.record_every") +
                         ": stages.lowering.record_every: expected at least stages.lowering.delta_max / " +
                         approx(kMaxLoadSamples) + " = " + approx(delta_max / kMaxLoadSamples) + " " + unit +
                         " (at most a million samples of the load curve), got " + fv(every));
      }
    }
    // Two snapshots at one displacement would write the same state twice.
    if (params.is_set("output.snapshots")) {
      std::vector<double> at = params.real_list("output.snapshots");
      std::sort(at.begin(), at.end());
      if (const auto twice = std::adjacent_find(at.begin(), at.end()); twice != at.end()) {
        throw InputError(where("output.snapshots") +
                         ": output.snapshots: expected each displacement once, got " + fv(*twice) +
                         " m twice");
      }
    }
    // A snapshot past delta_max is left out, not refused, so that `--set stages.lowering.delta_max`
    // can shorten a study's runs without rewriting its snapshots (output.snapshots says so).
  }
}

}  // namespace caldera
