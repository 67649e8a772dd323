#include "sph/particles.hpp"

#include <stdexcept>

namespace caldera::sph {

void Particles::add(double px, double py, double m, double density, BodyId b) {
  if (b == kSoil && n_soil != size()) {
    throw std::logic_error("Particles::add: soil particles must precede boundary particles");
  }
  const std::size_t i = size();
  for_each_array([](const char*, std::vector<double>& a) { a.push_back(0.0); });
  x[i] = px;
  y[i] = py;
  mass[i] = m;
  rho[i] = density;
  body.push_back(b);
  id.push_back(static_cast<std::uint32_t>(i));
  state.resize(state.size() + n_state, 0.0);
  if (b == kSoil) ++n_soil;
}

void Particles::set_state_variables(std::vector<std::string> names, std::vector<std::string> units) {
  state_names = std::move(names);
  n_state = state_names.size();
  state_units = std::move(units);
  state_units.resize(n_state);
  state.assign(size() * n_state, 0.0);
}

namespace {
template <class T>
void permute_array(std::vector<T>& a, const std::vector<std::uint32_t>& order, std::size_t stride) {
  std::vector<T> out(a.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t from = order[k];
    for (std::size_t s = 0; s < stride; ++s) out[k * stride + s] = a[from * stride + s];
  }
  a.swap(out);
}
}  // namespace

void Particles::permute(const std::vector<std::uint32_t>& order) {
  if (order.size() != size()) throw std::logic_error("Particles::permute: wrong order size");
  for (std::size_t k = 0; k < order.size(); ++k) {
    if ((k < n_soil) != (order[k] < n_soil)) {
      throw std::logic_error("Particles::permute: soil and boundary particles must not mix");
    }
  }
  for_each_array([&](const char*, std::vector<double>& a) { permute_array(a, order, 1); });
  permute_array(body, order, 1);
  permute_array(id, order, 1);
  if (n_state > 0) permute_array(state, order, n_state);
}

}  // namespace caldera::sph
