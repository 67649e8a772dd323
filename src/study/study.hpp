#pragma once
// A study file (TOML) → a validated set of parameters for one run.

#include <string>
#include <vector>

#include "core/params.hpp"

namespace caldera {

struct Study {
  std::string path;  ///< the study file, as given
  std::string name;  ///< `study.name`, or the file's name without ".toml"
  ParamSet params;   ///< every explicit value, validated; defaults fill the rest on lookup
};

/// Reads `path`, applies the `--set key=value` overrides in order, and validates the result:
/// every key declared, every value of its declared type and in range, and the cross-checks
/// (psi0 <= phi0, phir <= phi0, L, H and B multiples of dx, (L - B)/2 a multiple of dx,
/// B < L). Throws InputError with a message naming the file (and line), the key and what was
/// expected. Reads nothing but the file and writes nothing.
Study load_study(const std::string& path, const std::vector<std::string>& overrides = {});

/// Applies one "key=value" override to `params` (validating key and value); used by load_study.
void apply_override(ParamSet& params, const std::string& assignment);

}  // namespace caldera
