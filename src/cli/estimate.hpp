#pragma once
// `caldera estimate`, and the estimates `caldera show` prints for a run (study/estimate.hpp).

#include <string>

#include "catalog/catalog.hpp"

namespace caldera::cli {

/// `caldera estimate [EXPR]`: each selected done run's error estimate towards the limit of
/// `along` (scene.dx or stages.lowering.speed), for the F/F0 curve and the metrics named in
/// `metrics` (`named`: given by the user, so checked against the catalogue's metrics); with
/// `against`, what a shortcut cost each run instead. Prints a table in `format`.
int estimate_command(const std::string& catalog, const std::string& expr, const std::string& metrics,
                     bool named, const std::string& format, const std::string& against = "",
                     const std::string& along = "scene.dx");

/// What `caldera show` prints of the done run `full`'s estimates: its error towards each limit
/// the catalogue holds a series towards, and what each shortcut it takes against a reference the
/// catalogue holds cost it.
void print_run_estimates(catalog::Catalog& c, const std::string& full);

}  // namespace caldera::cli
