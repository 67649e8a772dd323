#pragma once
// The words of a TOML syntax error, for every file `caldera` reads as TOML (studies, table
// specs). toml++ names only the last part of a key it refuses ('E'); the message adds the table
// the line is in, as the keys are named everywhere else (material.E). Plain text in, text out:
// the callers own the TOML parser.

#include <cstddef>
#include <string>
#include <string_view>

namespace caldera {

/// A TOML table header's dotted name, "material" for `[material]` and "sweep.zip" for
/// `[[sweep.zip]]`, or "" for a line that is not one (a key, or a line of a multi-line array
/// such as `  [1, 2],`).
std::string toml_header_name(const std::string& line);

/// The table that line `line` (1-based) of a TOML text lies in, by the last header above it,
/// or "" where the line is above every header or is a header itself. A header inside a
/// multi-line string would mislead it; no file of the project's writes one.
std::string toml_table_above(const std::string& text, std::size_t line);

/// "path:line:column: invalid TOML: description (in [table])", the table left out where
/// toml_table_above finds none.
std::string toml_syntax_error(const std::string& path, const std::string& text, std::size_t line,
                              std::size_t column, std::string_view description);

}  // namespace caldera
