#pragma once
// The checks across a run's parameters that no single declaration can make.

#include <functional>
#include <string>

#include "core/params.hpp"

namespace caldera {

/// Refuses, with an InputError, a run whose parameters are each valid but do not fit together
/// (ψ0 > φ0, a trapdoor edge off the lattice, a box too large, a ramp longer than the lowering).
/// `where(key)` gives the place to blame for `key`: its file and line, or the override.
void cross_check(const ParamSet& params, const std::function<std::string(const char*)>& where);

}  // namespace caldera
