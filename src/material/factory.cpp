#include "material/factory.hpp"

#include <functional>
#include <map>
#include <stdexcept>
#include <string>

#include "material/drucker_prager.hpp"
#include "material/elastic.hpp"

namespace caldera::material {
namespace {

std::unique_ptr<Material> elastic(const ParamSet& p) {
  return std::make_unique<Elastic>(p.real("material.E"), p.real("material.nu"));
}

std::unique_ptr<Material> drucker_prager(const ParamSet& p) {
  DruckerPragerParams d;
  d.E = p.real("material.E");
  d.nu = p.real("material.nu");
  d.c = p.real("material.c");
  d.phi0 = p.real("material.phi0");
  d.phir = p.has("material.phir") ? p.real("material.phir") : d.phi0;
  d.psi0 = p.real("material.psi0");
  d.softening = p.boolean("material.softening");
  const double h = p.real("numerics.h_over_dx") * p.real("scene.dx");
  d.eta_c = p.has("material.ell") ? p.real("material.ell") / h : p.real("material.eta_c");
  if (p.has("material.dilatancy_cutoff")) d.dilatancy_cutoff = p.real("material.dilatancy_cutoff");
  return std::make_unique<DruckerPrager>(d);
}

// One line per constitutive model; `material.model` names one of them.
const std::map<std::string, std::function<std::unique_ptr<Material>(const ParamSet&)>>& models() {
  static const std::map<std::string, std::function<std::unique_ptr<Material>(const ParamSet&)>> table = {
      {"elastic", elastic},
      {"drucker-prager", drucker_prager},
  };
  return table;
}

}  // namespace

std::unique_ptr<Material> make_material(const ParamSet& params) {
  const std::string& model = params.text("material.model");
  const auto it = models().find(model);
  if (it == models().end()) throw std::logic_error("make_material: no model '" + model + "'");
  return it->second(params);
}

}  // namespace caldera::material
