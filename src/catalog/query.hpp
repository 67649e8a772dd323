#pragma once
// The query language of `caldera query`: comparisons of parameters, metrics, `status`, `study`
// and `id` with = != < <= > >= and `in (...)`, joined by and / or / not and parentheses:
//
//   psi0 = 30 and H = 0.2
//   material.phi0 in (30, 49) and not status = failed
//   theta > 25 or (study = "paper_constant_box" and psi0 <= 10)
//
// A parameter or metric is named in full (material.psi0) or by an unambiguous last part
// (psi0); an exact full name wins over a last part. Values are numbers, quoted strings, bare
// words (taken as strings: status = done), true or false. The expression compiles to SQL whose
// every value is a bound parameter: user text never becomes SQL.
//
// A run catalogued before a parameter existed has no row for it. It ran as the parameter's
// default says (a new parameter's default is the behaviour from before it), so where the
// program declares a plain default, a run without the row compares and shows as that default:
// `scene.jitter = 0` finds the runs from before the jitter existed too.
//
// Two studies that plan the same physics share one run. `study = X` selects every run study X
// planned, including those another study ran first; `study != X` the runs X did not plan. The
// `study` column shows the study that catalogued the run first.

#include <map>
#include <string>
#include <vector>

#include "catalog/sqlite.hpp"

namespace caldera::catalog {

/// The parameters the program declares: every key, so that a query may name one no run has yet,
/// and the plain default of those that have one (a derived default has none here).
struct Declared {
  std::vector<std::string> keys;
  std::map<std::string, Value> defaults;
};

/// The names a query may use, by where they live.
struct Vocabulary {
  std::vector<std::string> parameters;  ///< full keys
  std::vector<std::string> metrics;
  std::map<std::string, Value> defaults;  ///< a declared parameter's plain default
};

/// A resolved column: a parameter, a metric, or a column of the runs table.
struct Column {
  enum class Kind { parameter, metric, run } kind = Kind::run;
  std::string name;  ///< full key, metric name, or runs column
  Value fallback;    ///< a parameter's declared default, for a run without its row; else empty
};

/// Resolves `name` (full or last part) against the vocabulary; throws InputError naming the
/// candidates when it is unknown or ambiguous. `where` prefixes the message.
Column resolve_name(const std::string& name, const Vocabulary& vocabulary, const std::string& where);

struct CompiledQuery {
  std::string where;          ///< SQL condition over `runs r`
  std::vector<Value> values;  ///< bound in order as ?1, ?2, ...
  std::vector<Column> names;  ///< the columns the expression mentions, in order, once each
};

/// Parses and compiles `expr`; throws InputError with the position of a syntax error:
///   query: expected a value after '=' at column 8
///     psi0 = and H = 0.2
///            ^
CompiledQuery compile_query(const std::string& expr, const Vocabulary& vocabulary);

/// The SQL expression that yields `column`'s value for run r.id (its fallback where the run has
/// no row for a parameter), with `?N` placeholders bound from `values` (appended to).
std::string column_sql(const Column& column, std::vector<Value>& values);

/// Every parameter key and metric name in the catalogue, plus the declared keys and defaults.
Vocabulary vocabulary_of(Database& db, const Declared& declared);

/// Formats a value for display: integers as integers, reals in the shortest form that reads
/// back exactly, NULL as "".
std::string display(const Value& v);

}  // namespace caldera::catalog
