#pragma once
// The rows `caldera query` and `caldera table` show: the runs a query selects, with the columns
// asked for, and their text, csv, json and markdown forms.

#include <string>
#include <vector>

#include "catalog/query.hpp"
#include "catalog/sqlite.hpp"

namespace caldera::catalog {

/// A result table: column names and rows of values.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<Value>> rows;
  /// A parameter column's kind as the catalogue stores it ("boolean", "list", ...), "count" for
  /// a count metric's column (is_count_metric; its whole values come back as integers), "" for
  /// the others: JSON gives a boolean as true or false and a list as an array.
  std::vector<std::string> kinds;
};

/// The runs matching `query` (all runs when it is empty) with id, study, status, then the
/// columns named in `columns` (full or last-part names), or by default the names the query
/// mentions. Ordered by study, creation and id.
Table select_runs(Database& db, const std::string& query, const std::vector<std::string>& columns,
                  const Declared& declared);

/// A csv field: as it is, or in double quotes (quotes doubled) where it holds a comma, a quote
/// or a line break (RFC 4180).
std::string csv_field(const std::string& s);

/// A markdown table cell's text: '|' escaped, line breaks as spaces.
std::string markdown_cell(const std::string& s);

/// Writes `table` as "table" (aligned columns), "csv", "json" (an array of objects) or
/// "markdown".
std::string format_table(const Table& table, const std::string& format);

}  // namespace caldera::catalog
