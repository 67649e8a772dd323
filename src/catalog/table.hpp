#pragma once
// Comparison tables regenerated from the catalogue (`caldera table SPEC`). A spec is TOML:
//
//   [table]
//   title = "Shear-band angle against dilatancy (Fig. 5)"
//   runs = "study = paper_constant_box"     # a query; only done runs unless include_failed
//   rows = ["material.phi0", "material.psi0"]   # parameters that label and order the rows
//   columns = ["theta", "theta_extent"]          # metrics
//   [[table.reference]]
//   name = "theta = psi"                     # a column computed from the row's parameters
//   formula = "psi0"
//   compare = "theta"                        # adds the column theta - reference
//
// Formulas use + - * / ^, parentheses, numbers, parameter names (full or last part) and the
// functions exp, ln, sqrt, sin, cos, tan, atan (angles in degrees, as parameters give them).

#include <string>
#include <vector>

#include "catalog/select.hpp"

namespace caldera::catalog {

struct Reference {
  std::string name, formula, compare;
};

struct TableSpec {
  std::string path, title, runs;
  std::vector<std::string> rows, columns;
  std::vector<Reference> references;
  bool include_failed = false;
};

/// Reads a spec; throws InputError naming the file, the key and what was expected.
TableSpec load_table_spec(const std::string& path);

/// Evaluates `formula` with names looked up by `value_of` (which throws for unknown names).
double evaluate_formula(const std::string& formula,
                        const std::function<double(const std::string&)>& value_of);

/// Renders the spec's table from the catalogue as "markdown", "csv" or "latex". The same
/// catalogue gives the same bytes.
std::string render_table(Database& db, const TableSpec& spec, const std::string& format,
                         const Declared& declared);

}  // namespace caldera::catalog
