#include "material/factory.hpp"

#include <functional>
#include <map>
#include <stdexcept>
#include <string>

#include "material/elastic.hpp"

namespace caldera::material {
namespace {

std::unique_ptr<Material> elastic(const ParamSet& p) {
  return std::make_unique<Elastic>(p.real("material.E"), p.real("material.nu"));
}

// One line per constitutive model; `material.model` names one of them.
const std::map<std::string, std::function<std::unique_ptr<Material>(const ParamSet&)>>& models() {
  static const std::map<std::string, std::function<std::unique_ptr<Material>(const ParamSet&)>> table = {
      {"elastic", elastic},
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
