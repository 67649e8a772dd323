#pragma once

#include <memory>

#include "core/params.hpp"
#include "material/material.hpp"

namespace caldera::material {

/// The constitutive model a study's `material.*` parameters describe.
std::unique_ptr<Material> make_material(const ParamSet& params);

}  // namespace caldera::material
