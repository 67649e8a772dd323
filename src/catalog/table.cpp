#include "catalog/table.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <sstream>

#include "core/error.hpp"
#include "core/text_file.hpp"
#include "core/toml_text.hpp"

namespace caldera::catalog {
namespace {

std::vector<std::string> string_list(const toml::table& t, const char* key, const std::string& where) {
  std::vector<std::string> out;
  const toml::node* n = t.get(key);
  if (n == nullptr) return out;
  const toml::array* a = n->as_array();
  if (a == nullptr) throw InputError(where + ": table." + key + ": expected an array of names");
  for (const toml::node& item : *a) {
    if (!item.is_string()) throw InputError(where + ": table." + key + ": expected an array of names");
    out.push_back(item.as_string()->get());
  }
  return out;
}

/// Refuses a key of `t` (at `where`, such as "table") that is not one of `known`, naming them.
void only_known_keys(const toml::table& t, const std::vector<std::string>& known, const std::string& path,
                     const std::string& where) {
  for (const auto& [key, node] : t) {
    if (std::find(known.begin(), known.end(), std::string(key.str())) != known.end()) continue;
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    throw InputError(path + ": " + where + std::string(key.str()) + ": unknown key; expected " + list);
  }
}

/// The string at `key`, "" where it is absent; any other type is refused.
std::string optional_string(const toml::table& t, const char* key, const std::string& path,
                            const std::string& where, const char* what) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return "";
  if (!n->is_string()) throw InputError(path + ": " + where + key + ": expected " + what + " in quotes");
  return n->as_string()->get();
}

/// A recursive-descent evaluator: sum := product (('+'|'-') product)*, product := unary
/// (('*'|'/') unary)*, unary := '-' unary | power, power := atom ('^' unary)?; so -2^2 = -4 and
/// 2^3^2 = 2^9, as in mathematics.
class Formula {
 public:
  Formula(const std::string& text, const std::function<double(const std::string&)>& value_of)
      : s_(text), value_of_(value_of) {}
  double evaluate() {
    const double v = sum();
    skip();
    if (i_ != s_.size()) fail("unexpected '" + s_.substr(i_, 1) + "'");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) {
    throw InputError("formula '" + s_ + "': " + what + " at column " + std::to_string(i_ + 1));
  }
  void skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool eat(char c) {
    skip();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  double sum() {
    double v = product();
    while (true) {
      if (eat('+')) {
        v += product();
      } else if (eat('-')) {
        v -= product();
      } else {
        return v;
      }
    }
  }
  double product() {
    double v = unary();
    while (true) {
      if (eat('*')) {
        v *= unary();
      } else if (eat('/')) {
        v /= unary();
      } else {
        return v;
      }
    }
  }
  // Every nesting (a parenthesis, a function's argument, a sign, an exponent) passes through
  // here, so this bounds the recursion: a formula nested deeper is refused, not a stack overflow.
  double unary() {
    static constexpr int kMaxDepth = 64;  // levels below the formula's own
    if (++depth_ > kMaxDepth + 1) fail("nested more than " + std::to_string(kMaxDepth) + " deep");
    const double v = eat('-') ? -unary() : power();
    --depth_;
    return v;
  }
  double power() {
    const double base = atom();
    if (eat('^')) return std::pow(base, unary());
    return base;
  }
  double atom() {
    skip();
    if (eat('(')) {
      const double v = sum();
      if (!eat(')')) fail("expected ')'");
      return v;
    }
    if (i_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[i_])) || s_[i_] == '.')) {
      double v = 0.0;
      const auto res = std::from_chars(s_.data() + i_, s_.data() + s_.size(), v);
      if (res.ec != std::errc()) fail("expected a number");
      i_ = static_cast<std::size_t>(res.ptr - s_.data());
      return v;
    }
    std::size_t j = i_;
    while (j < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[j])) || s_[j] == '_' || s_[j] == '.'))
      ++j;
    if (j == i_) fail("expected a number, a name or '('");
    const std::string name = s_.substr(i_, j - i_);
    i_ = j;
    static const std::vector<std::pair<std::string, double (*)(double)>> functions = {
        {"exp", [](double x) { return std::exp(x); }},
        {"ln", [](double x) { return std::log(x); }},
        {"sqrt", [](double x) { return std::sqrt(x); }},
        {"sin", [](double x) { return std::sin(x * std::numbers::pi / 180.0); }},
        {"cos", [](double x) { return std::cos(x * std::numbers::pi / 180.0); }},
        {"tan", [](double x) { return std::tan(x * std::numbers::pi / 180.0); }},
        {"atan", [](double x) { return std::atan(x) * 180.0 / std::numbers::pi; }},
    };
    for (const auto& [fname, f] : functions) {
      if (name == fname) {
        if (!eat('(')) fail("expected '(' after " + name);
        const double arg = sum();
        if (!eat(')')) fail("expected ')'");
        return f(arg);
      }
    }
    return value_of_(name);
  }

  std::string s_;
  std::size_t i_ = 0;
  int depth_ = 0;
  const std::function<double(const std::string&)>& value_of_;
};

std::string number(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string latex_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '_' || c == '%' || c == '&' || c == '#' || c == '$') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

double evaluate_formula(const std::string& formula,
                        const std::function<double(const std::string&)>& value_of) {
  return Formula(formula, value_of).evaluate();
}

TableSpec load_table_spec(const std::string& path) {
  TableSpec spec;
  spec.path = path;
  if (std::filesystem::is_directory(path))
    throw InputError(path + ": is a folder; expected a table spec (TOML)");
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such table spec");
  // A spec is a few lines of TOML.
  const std::string text =
      read_text_file(path, "the table spec", "a table spec (TOML)", std::size_t{1} << 20);
  toml::table doc;
  try {
    doc = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    const auto& begin = e.source().begin;
    throw InputError(toml_syntax_error(path, text, begin.line, begin.column, e.description()));
  }
  only_known_keys(doc, {"table"}, path, "");
  const toml::table* t = doc["table"].as_table();
  if (t == nullptr) throw InputError(path + ": expected a [table] with its rows and columns");
  only_known_keys(*t, {"title", "runs", "rows", "columns", "include_failed", "reference"}, path, "table.");
  spec.title = optional_string(*t, "title", path, "table.", "a title");
  // Without `runs` the table takes every done run of the catalogue.
  spec.runs = optional_string(*t, "runs", path, "table.", "a query");
  spec.rows = string_list(*t, "rows", path);
  spec.columns = string_list(*t, "columns", path);
  if (spec.rows.empty()) throw InputError(path + ": table.rows: expected at least one parameter");
  if (const toml::node* b = t->get("include_failed")) {
    if (!b->is_boolean()) throw InputError(path + ": table.include_failed: expected true or false");
    spec.include_failed = b->as_boolean()->get();
  }
  if (const toml::node* refs = t->get("reference")) {
    const toml::array* a = refs->as_array();
    if (a == nullptr || !a->is_array_of_tables()) {
      throw InputError(path + ": table.reference: expected [[table.reference]] tables");
    }
    for (const toml::node& r : *a) {
      const toml::table& rt = *r.as_table();
      only_known_keys(rt, {"name", "formula", "compare"}, path, "table.reference.");
      Reference ref;
      ref.name = optional_string(rt, "name", path, "table.reference.", "a column name");
      ref.formula = optional_string(rt, "formula", path, "table.reference.", "a formula");
      if (ref.name.empty() || ref.formula.empty()) {
        throw InputError(path + ": table.reference: expected a name and a formula");
      }
      ref.compare = optional_string(rt, "compare", path, "table.reference.", "one of table.columns");
      spec.references.push_back(ref);
    }
  }
  return spec;
}

std::string render_table(Database& db, const TableSpec& spec, const std::string& format,
                         const Declared& declared) {
  const Vocabulary v = vocabulary_of(db, declared);
  // The spec's names checked first, so that an error names the file and the key.
  for (const std::string& name : spec.rows) resolve_name(name, v, spec.path + ": table.rows");
  std::vector<std::string> column_names;  // each of table.columns in full
  for (const std::string& name : spec.columns) {
    column_names.push_back(resolve_name(name, v, spec.path + ": table.columns").name);
  }
  // Each header once: a column twice, or a reference named as a row or column is, gives a table
  // whose csv and json cannot tell its columns apart.
  {
    std::map<std::string, std::string> owner;  // a header -> the key that named it first
    const auto claim = [&](const std::string& name, const std::string& key) {
      const auto [it, fresh] = owner.emplace(name, key);
      if (!fresh) {
        throw InputError(spec.path + ": " + key + ": expected a name of its own, got '" + name + "', which " +
                         it->second + " names already");
      }
    };
    claim("run", "the table's last column");
    for (const std::string& name : spec.rows)
      claim(resolve_name(name, v, spec.path + ": table.rows").name, "table.rows");
    for (const std::string& name : column_names) claim(name, "table.columns");
    for (const Reference& r : spec.references) claim(r.name, "table.reference.name");
  }
  // The runs' query as it will run: without include_failed the table adds `and status = done`,
  // one level of nesting more than the spec's own.
  std::string query = spec.runs;
  if (!spec.include_failed) query = query.empty() ? "status = done" : "(" + query + ") and status = done";
  try {
    if (!spec.runs.empty()) compile_query(spec.runs, v);
    compile_query(query, v);
  } catch (const InputError& e) {
    throw InputError(spec.path + ": table.runs: " + e.what());
  }
  // A reference formula is parsed and its names resolved here, once, without a run, and the
  // column it is compared with found once.
  std::map<std::string, Column> formula_columns;                 // a formula's name -> its parameter
  std::vector<std::size_t> compared(spec.references.size(), 0);  // 0: none
  for (std::size_t k = 0; k < spec.references.size(); ++k) {
    const Reference& r = spec.references[k];
    try {
      evaluate_formula(r.formula, [&](const std::string& name) {
        if (formula_columns.count(name) == 0) {
          Column c = resolve_name(name, v, "formula");
          if (c.kind != Column::Kind::parameter)
            throw InputError("formula: '" + name + "' is not a parameter");
          formula_columns.emplace(name, std::move(c));
        }
        return 1.0;
      });
    } catch (const InputError& e) {
      throw InputError(spec.path + ": table.reference.formula: " + e.what());
    }
    if (r.compare.empty()) continue;
    const std::string wanted = resolve_name(r.compare, v, spec.path + ": table.reference.compare").name;
    for (std::size_t c = 0; c < column_names.size(); ++c) {
      if (column_names[c] == wanted) compared[k] = c + 1;
    }
    if (compared[k] == 0)
      throw InputError(spec.path + ": table.reference.compare: '" + r.compare +
                       "' is not one of table.columns");
  }
  std::vector<std::string> wanted = spec.rows;
  wanted.insert(wanted.end(), spec.columns.begin(), spec.columns.end());
  Table runs = select_runs(db, query, wanted, declared);

  // Every parameter of each run, for the reference formulas; a run without the row takes the
  // declared default, as in a query.
  Statement q = db.prepare("SELECT value FROM parameters WHERE run_id = ?1 AND key = ?2");
  const auto parameter = [&](const std::string& id, const std::string& name) -> double {
    const Column& c = formula_columns.at(name);
    q.reset();
    q.bind(1, id).bind(2, c.name);
    const Value value = q.step() ? q.value(0) : c.fallback;
    if (const auto* d = std::get_if<double>(&value)) return *d;
    if (const auto* i = std::get_if<std::int64_t>(&value)) return static_cast<double>(*i);
    if (const auto* text = std::get_if<std::string>(&value)) {
      throw InputError(spec.path + ": table.reference: formula name '" + name + "' is " + c.name +
                       ", a text parameter (\"" + *text + "\" in run " + id + "); expected a numeric one");
    }
    return std::nan("");
  };

  // Rows ordered by their row parameters (numerically), then by id: the same bytes every time.
  const std::size_t first = 3, n_rows = spec.rows.size();
  std::vector<std::size_t> order(runs.rows.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  const auto key = [&](const Value& x) {
    return std::holds_alternative<double>(x)         ? std::get<double>(x)
           : std::holds_alternative<std::int64_t>(x) ? static_cast<double>(std::get<std::int64_t>(x))
                                                     : NAN;
  };
  // Numbers by value, before text (and before a run that lacks the parameter), text by text.
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    for (std::size_t c = 0; c < n_rows; ++c) {
      const Value& va = runs.rows[a][first + c];
      const Value& vb = runs.rows[b][first + c];
      const bool missing_a = std::holds_alternative<std::monostate>(va);
      const bool missing_b = std::holds_alternative<std::monostate>(vb);
      if (missing_a != missing_b) return missing_b;
      const double x = key(va), y = key(vb);
      if (std::isnan(x) != std::isnan(y)) return !std::isnan(x);
      if (!std::isnan(x)) {
        if (x != y) return x < y;
        continue;
      }
      const std::string sa = display(va), sb = display(vb);
      if (sa != sb) return sa < sb;
    }
    return display(runs.rows[a][0]) < display(runs.rows[b][0]);
  });

  std::vector<std::string> header;
  for (std::size_t c = first; c < runs.header.size(); ++c) header.push_back(runs.header[c]);
  for (const Reference& r : spec.references) {
    header.push_back(r.name);
    if (!r.compare.empty()) header.push_back(r.compare + " - (" + r.name + ")");
  }
  header.push_back("run");
  std::vector<std::vector<std::string>> cells;
  for (const std::size_t k : order) {
    const auto& row = runs.rows[k];
    const std::string id = display(row[0]);
    std::vector<std::string> line;
    for (std::size_t c = first; c < row.size(); ++c) {
      // Integers (the counts, select_runs gives them so) whole; reals to four figures.
      const bool whole = std::holds_alternative<std::int64_t>(row[c]);
      line.push_back(c < first + n_rows || whole ? display(row[c]) : number(key(row[c])));
    }
    for (std::size_t r = 0; r < spec.references.size(); ++r) {
      const double ref = evaluate_formula(spec.references[r].formula,
                                          [&](const std::string& name) { return parameter(id, name); });
      line.push_back(number(ref));
      if (compared[r] != 0) line.push_back(number(key(row[first + n_rows + compared[r] - 1]) - ref));
    }
    line.push_back(id);
    cells.push_back(std::move(line));
  }

  std::string out;
  if (format == "csv") {
    for (std::size_t c = 0; c < header.size(); ++c) out += (c ? "," : "") + csv_field(header[c]);
    out += "\n";
    for (const auto& line : cells) {
      for (std::size_t c = 0; c < line.size(); ++c) out += (c ? "," : "") + csv_field(line[c]);
      out += "\n";
    }
    return out;
  }
  if (format == "latex") {
    out += "% " + spec.title + " (caldera table " + spec.path + ")\n";
    out += "\\begin{tabular}{" + std::string(header.size(), 'r') + "}\n\\hline\n";
    for (std::size_t c = 0; c < header.size(); ++c) out += (c ? " & " : "") + latex_escape(header[c]);
    out += " \\\\\n\\hline\n";
    for (const auto& line : cells) {
      for (std::size_t c = 0; c < line.size(); ++c) out += (c ? " & " : "") + latex_escape(line[c]);
      out += " \\\\\n";
    }
    return out + "\\hline\n\\end{tabular}\n";
  }
  if (!spec.title.empty()) out += "**" + spec.title + "**\n\n";
  out += "|";
  for (const auto& h : header) out += " " + markdown_cell(h) + " |";
  out += "\n|";
  for (std::size_t c = 0; c < header.size(); ++c) out += " ---: |";
  out += "\n";
  for (const auto& line : cells) {
    out += "|";
    for (const auto& x : line) out += " " + markdown_cell(x) + " |";
    out += "\n";
  }
  return out;
}

}  // namespace caldera::catalog
