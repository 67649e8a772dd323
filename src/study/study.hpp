#pragma once
// A study file (TOML) → a validated set of parameters for one run.

#include <string>
#include <utility>
#include <vector>

#include "core/params.hpp"

namespace caldera {

struct Study {
  std::string path;  ///< the study file, as given
  std::string name;  ///< `study.name`, or the file's name without ".toml"
  ParamSet params;   ///< every explicit value, validated; defaults fill the rest on lookup
  /// The values the study's [sweep] gave this run, in the sweep's order (empty without a sweep).
  std::vector<std::pair<std::string, ParamValue>> swept;
};

/// Reads `path` and expands its [sweep] into runs: every key of the sweep table is an axis
/// (`material.psi0 = [0, 10, 20]`), every [[sweep.zip]] table one axis whose equally long
/// lists move together (`phi0 = [10, 30]` with `psi0 = [10, 30]`); the runs are the Cartesian
/// product of the axes, the last varying fastest, each validated as load_study validates one
/// run. A study without a sweep is one run. `--set` may not name a swept key.
std::vector<Study> expand_study(const std::string& path, const std::vector<std::string>& overrides = {});

/// Refuses a run whose study name cannot name a Slurm submission's folder and jobs (spaces,
/// quotes, '/', '\', '%', which sbatch's --output expands, or a leading '.'); `caldera run`
/// takes such names.
void check_name_for_slurm(const Study& run);

/// Reads `path`, applies the `--set key=value` overrides in order, and validates the result:
/// every key declared, every value of its declared type and in range, and the cross-checks
/// (psi0 <= phi0, phir <= phi0, L, H and B multiples of dx, (L - B)/2 a multiple of dx,
/// B < L). Throws InputError with a message naming the file (and line), the key and what was
/// expected. Reads nothing but the file and writes nothing. A study that sweeps several runs is
/// refused here (expand_study reads it).
Study load_study(const std::string& path, const std::vector<std::string>& overrides = {});

/// Applies one "key=value" override to `params` (validating key and value); used by load_study.
void apply_override(ParamSet& params, const std::string& assignment);

}  // namespace caldera
