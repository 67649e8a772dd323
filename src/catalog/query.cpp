#include "catalog/query.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>
#include <variant>

#include "catalog/catalog.hpp"
#include "core/error.hpp"

namespace caldera::catalog {
namespace {

constexpr const char* kRunColumns[] = {"id", "study", "status"};

struct Token {
  enum class Kind { name, number, string, op, lparen, rparen, comma, end } kind = Kind::end;
  std::string text;
  double number = 0.0;
  std::size_t at = 0;   // 0-based column
  bool decimal = true;  // a number written in decimal that did not overflow
};

bool word_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
}

[[noreturn]] void syntax_error(const std::string& expr, std::size_t at, const std::string& what) {
  throw InputError("query: " + what + " at column " + std::to_string(at + 1) + "\n  " + expr + "\n  " +
                   std::string(at, ' ') + "^");
}

std::vector<Token> tokenize(const std::string& e) {
  std::vector<Token> out;
  std::size_t i = 0;
  while (i < e.size()) {
    const char c = e[i];
    if (std::isspace(static_cast<unsigned char>(c))) {
      ++i;
      continue;
    }
    Token t;
    t.at = i;
    if (c == '(' || c == ')' || c == ',') {
      t.kind = c == '(' ? Token::Kind::lparen : c == ')' ? Token::Kind::rparen : Token::Kind::comma;
      t.text = std::string(1, c);
      ++i;
    } else if (c == '=' || c == '<' || c == '>' || c == '!') {
      t.kind = Token::Kind::op;
      t.text = std::string(1, c);
      if (i + 1 < e.size() && e[i + 1] == '=') t.text += '=';
      if (t.text == "!") syntax_error(e, i, "expected '!=' ");
      i += t.text.size();
    } else if (c == '"' || c == '\'') {
      const std::size_t close = e.find(c, i + 1);
      if (close == std::string::npos) syntax_error(e, i, "unterminated string");
      t.kind = Token::Kind::string;
      t.text = e.substr(i + 1, close - i - 1);
      i = close + 1;
    } else if (std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.') {
      const char* begin = e.c_str() + i;
      char* end = nullptr;
      errno = 0;
      t.number = std::strtod(begin, &end);
      if (end == begin) syntax_error(e, i, "expected a number");
      const bool overflow = errno == ERANGE && std::abs(t.number) > 1.0;
      t.kind = Token::Kind::number;
      t.text = std::string(begin, static_cast<std::size_t>(end - begin));
      i += static_cast<std::size_t>(end - begin);
      // Digits that go on as a word are one (a run id such as 1bdb8309dd4b437e or 5e67...).
      if (std::isdigit(static_cast<unsigned char>(c)) && i < e.size() && word_char(e[i])) {
        while (i < e.size() && word_char(e[i])) ++i;
        t.kind = Token::Kind::name;
        t.text = e.substr(t.at, i - t.at);
      } else {
        // strtod reads hexadecimal, inf and nan too; a query's numbers are decimal and finite
        // (literal() says so where a number is wanted: an id or a study takes the text).
        t.decimal =
            t.text.find_first_of("xXiInN") == std::string::npos && std::isfinite(t.number) && !overflow;
      }
    } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t j = i;
      while (j < e.size() && word_char(e[j])) ++j;
      t.kind = Token::Kind::name;
      t.text = e.substr(i, j - i);
      i = j;
    } else {
      syntax_error(e, i, std::string("unexpected character '") + c + "'");
    }
    out.push_back(std::move(t));
  }
  Token end;
  end.at = e.size();
  out.push_back(end);
  return out;
}

/// SQLite's order of two values without affinity: NULL, then numbers by value, then text by its
/// bytes. -1, 0 or 1; NULL against anything is left to the caller (it matches nothing).
int sql_order(const Value& a, const Value& b) {
  const auto rank = [](const Value& v) { return std::holds_alternative<std::string>(v) ? 2 : 1; };
  if (rank(a) != rank(b)) return rank(a) < rank(b) ? -1 : 1;
  if (rank(a) == 2) {
    const int c = std::get<std::string>(a).compare(std::get<std::string>(b));
    return (c > 0) - (c < 0);
  }
  const auto number = [](const Value& v) {
    return std::holds_alternative<double>(v) ? std::get<double>(v)
                                             : static_cast<double>(std::get<std::int64_t>(v));
  };
  const double x = number(a), y = number(b);
  return (x > y) - (x < y);
}

/// Whether `value` meets the comparison `op` (an SQL operator, or IN) with `values`, as SQLite
/// would find it; a NULL (empty) value meets none.
bool satisfies(const Value& value, const std::string& op, const std::vector<Value>& values) {
  if (std::holds_alternative<std::monostate>(value)) return false;
  if (op == "IN") {
    return std::any_of(values.begin(), values.end(),
                       [&](const Value& v) { return sql_order(value, v) == 0; });
  }
  const int c = sql_order(value, values.front());
  if (op == "=" || op == "==") return c == 0;
  if (op == "<>") return c != 0;
  if (op == "<") return c < 0;
  if (op == "<=") return c <= 0;
  if (op == ">") return c > 0;
  return c >= 0;  // ">="
}

bool is_keyword(const Token& t, const char* word) {
  if (t.kind != Token::Kind::name) return false;
  std::string lower = t.text;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char ch) { return std::tolower(ch); });
  return lower == word;
}

class Parser {
 public:
  Parser(const std::string& expr, const Vocabulary& v)
      : expr_(expr), tokens_(tokenize(expr)), vocabulary_(v) {}

  CompiledQuery parse() {
    CompiledQuery q;
    q.where = disjunction(q);
    if (peek().kind != Token::Kind::end) {
      syntax_error(expr_, peek().at, "expected 'and', 'or' or the end, got '" + peek().text + "'");
    }
    return q;
  }

 private:
  const Token& peek() const { return tokens_[pos_]; }
  const Token& next() { return tokens_[pos_++]; }

  // A chain of terms joined by one operator is one flat list in the SQL, "(a OR b OR c)", so
  // that its length does not nest SQLite's parser; only parentheses and `not` nest, and those
  // are bounded (kMaxDepth), as is the number of comparisons (kMaxComparisons), with a message
  // instead of SQLite's "parser stack overflow" or a stack overflow here.
  static constexpr int kMaxDepth = 20;
  static constexpr int kMaxComparisons = 250;

  std::string disjunction(CompiledQuery& q) {
    std::string s = conjunction(q);
    bool chained = false;
    while (is_keyword(peek(), "or")) {
      next();
      s += " OR " + conjunction(q);
      chained = true;
    }
    return chained ? "(" + s + ")" : s;
  }
  std::string conjunction(CompiledQuery& q) {
    std::string s = negation(q);
    bool chained = false;
    while (is_keyword(peek(), "and")) {
      next();
      s += " AND " + negation(q);
      chained = true;
    }
    return chained ? "(" + s + ")" : s;
  }
  std::string negation(CompiledQuery& q) {
    if (is_keyword(peek(), "not")) {
      const Token& t = next();
      deeper(t);
      std::string s = "(NOT " + negation(q) + ")";
      --depth_;
      return s;
    }
    return primary(q);
  }
  std::string primary(CompiledQuery& q) {
    if (peek().kind == Token::Kind::lparen) {
      const Token& t = next();
      deeper(t);
      std::string s = disjunction(q);
      if (peek().kind != Token::Kind::rparen) syntax_error(expr_, peek().at, "expected ')'");
      next();
      --depth_;
      return s;
    }
    if (++comparisons_ > kMaxComparisons) {
      syntax_error(
          expr_, peek().at,
          "more than " + std::to_string(kMaxComparisons) + " comparisons; use 'in (...)' for a list");
    }
    return comparison(q);
  }
  // A status is one of the catalogue's five (db/001_initial.sql): a misspelt one would match no
  // run without a word.
  void check_status(const Token& name, const std::string& op, const std::vector<Value>& values) {
    static const std::vector<std::string> kStatuses = {"pending", "running", "interrupted", "failed", "done"};
    if (op != "=" && op != "<>" && op != "IN") {
      syntax_error(expr_, name.at, "status compares with =, != or 'in', not '" + op + "'");
    }
    for (const Value& v : values) {
      const auto* text = std::get_if<std::string>(&v);
      if (text == nullptr || std::find(kStatuses.begin(), kStatuses.end(), *text) == kStatuses.end()) {
        syntax_error(expr_, name.at,
                     "status is pending, running, interrupted, failed or done, not '" + display(v) + "'");
      }
    }
  }
  // A parameter whose declared default is a number holds numbers, and one whose default is a
  // name holds names; a metric is always a number: a value of the other kind would match no run
  // without a word.
  // A boolean is stored as 0 or 1, so true or false also matches no run of a real parameter or
  // a metric but by accident (psi0 = true would find psi0 = 1): `booleans` marks the values
  // written as true or false.
  void check_kind(const Token& name, const Column& column, const std::vector<Value>& values,
                  const std::vector<bool>& booleans) {
    const bool number = column.kind == Column::Kind::metric ||
                        std::holds_alternative<double>(column.fallback) ||
                        std::holds_alternative<std::int64_t>(column.fallback);
    const bool real = column.kind == Column::Kind::metric || std::holds_alternative<double>(column.fallback);
    const bool text = std::holds_alternative<std::string>(column.fallback);
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (real && booleans[k]) {
        syntax_error(expr_, name.at,
                     column.name + " is a number, not the boolean " +
                         (std::get<std::int64_t>(values[k]) ? "true" : "false"));
      }
    }
    for (const Value& v : values) {
      if (number && std::holds_alternative<std::string>(v)) {
        syntax_error(expr_, name.at, column.name + " is a number, not '" + display(v) + "'");
      }
      if (text && !std::holds_alternative<std::string>(v)) {
        syntax_error(expr_, name.at,
                     column.name + " is a name, such as " + display(column.fallback) + ", not " + display(v));
      }
    }
  }
  void deeper(const Token& at) {
    if (++depth_ > kMaxDepth) {
      syntax_error(expr_, at.at,
                   "parentheses and 'not' nested more than " + std::to_string(kMaxDepth) + " deep");
    }
  }

  /// The value after `after`; `text` (the run's id, study and status) takes a number as it
  /// is written: an id may be all digits.
  Value literal(const std::string& after, bool text) {
    last_boolean_ = false;
    const Token& t = peek();
    if (t.kind == Token::Kind::number) {
      if (text) {
        next();
        return t.text;
      }
      if (!t.decimal) syntax_error(expr_, t.at, "expected a finite decimal number");
      next();
      return t.number;
    }
    if (t.kind == Token::Kind::string) {
      next();
      return t.text;
    }
    if (t.kind == Token::Kind::name && !is_keyword(t, "and") && !is_keyword(t, "or") &&
        !is_keyword(t, "not")) {
      next();
      last_boolean_ = is_keyword(t, "true") || is_keyword(t, "false");
      if (is_keyword(t, "true")) return std::int64_t{1};
      if (is_keyword(t, "false")) return std::int64_t{0};
      return t.text;
    }
    syntax_error(expr_, t.at, "expected a value after '" + after + "'");
  }

  /// `id = P`, `id != P` and `id in (P, ...)` take each P as an id or its prefix, as `caldera
  /// show` does: an id is 16 hex digits, so a shorter value can equal none, and a prefix is
  /// what a user copies from a table.
  std::string id_prefixes(const Token& name, const std::string& op, const std::vector<Value>& values,
                          CompiledQuery& q) {
    std::string any;
    for (const Value& v : values) {
      const auto* text = std::get_if<std::string>(&v);
      if (text == nullptr || text->empty()) {
        syntax_error(expr_, name.at, "an id or its prefix is a run's hex digits, not '" + display(v) + "'");
      }
      q.values.push_back(v);
      const std::string key = "?" + std::to_string(q.values.size());
      any += (any.empty() ? "" : " OR ") + ("substr(r.id, 1, length(" + key + ")) = " + key);
    }
    return op == "<>" ? "(NOT (" + any + "))" : "(" + any + ")";
  }

  std::string comparison(CompiledQuery& q) {
    const Token& name = peek();
    if (name.kind != Token::Kind::name) {
      syntax_error(expr_, name.at, "expected a parameter, metric, status or study");
    }
    next();
    const Column column =
        resolve_name(name.text, vocabulary_, "query: at column " + std::to_string(name.at + 1));
    if (std::none_of(q.names.begin(), q.names.end(),
                     [&](const Column& c) { return c.name == column.name; })) {
      q.names.push_back(column);
    }
    std::vector<Value> values;
    std::vector<bool> booleans;  // each value written as true or false
    std::string op;
    const bool text = column.kind == Column::Kind::run;
    if (is_keyword(peek(), "in")) {
      next();
      if (peek().kind != Token::Kind::lparen) syntax_error(expr_, peek().at, "expected '(' after 'in'");
      next();
      values.push_back(literal("(", text));
      booleans.push_back(last_boolean_);
      while (peek().kind == Token::Kind::comma) {
        next();
        values.push_back(literal(",", text));
        booleans.push_back(last_boolean_);
      }
      if (peek().kind != Token::Kind::rparen) syntax_error(expr_, peek().at, "expected ',' or ')'");
      next();
      op = "IN";
    } else {
      if (peek().kind != Token::Kind::op) {
        syntax_error(expr_, peek().at, "expected = != < <= > >= or 'in' after '" + name.text + "'");
      }
      op = next().text;
      if (op == "!=") op = "<>";
      values.push_back(literal(op == "<>" ? "!=" : op, text));
      booleans.push_back(last_boolean_);
    }
    if (column.kind == Column::Kind::run && column.name == "status") check_status(name, op, values);
    if (column.kind != Column::Kind::run) check_kind(name, column, values, booleans);
    if (column.kind == Column::Kind::run && column.name == "id" && op != "<" && op != "<=" && op != ">" &&
        op != ">=") {
      return id_prefixes(name, op, values, q);
    }
    // The comparison, every value bound.
    std::string rhs;
    if (op == "IN") {
      rhs = "IN (";
      for (std::size_t k = 0; k < values.size(); ++k) {
        q.values.push_back(values[k]);
        rhs += (k > 0 ? ", ?" : "?") + std::to_string(q.values.size());
      }
      rhs += ")";
    } else {
      q.values.push_back(values[0]);
      rhs = op + " ?" + std::to_string(q.values.size());
    }
    if (column.kind == Column::Kind::run && column.name == "study") {
      // A run belongs to every study that planned it (study_runs): `study = X` asks whether X is
      // one of them, and `study != X` whether X is none of them, as `not (study = X)` does.
      if (op == "<>") {
        return "(NOT EXISTS (SELECT 1 FROM study_runs WHERE run_id = r.id AND study = ?" +
               std::to_string(q.values.size()) + "))";
      }
      return "(EXISTS (SELECT 1 FROM study_runs WHERE run_id = r.id AND study " + rhs + "))";
    }
    if (column.kind == Column::Kind::run) return "(r." + column.name + " " + rhs + ")";
    q.values.push_back(column.name);
    const std::string key = "?" + std::to_string(q.values.size());
    if (column.kind == Column::Kind::parameter) {
      const std::string stored =
          "(r.id IN (SELECT run_id FROM parameters WHERE key = " + key + " AND value " + rhs + "))";
      // A run without the row compares as the default (the header's note): where the default
      // meets the comparison, such a run matches too. Otherwise the stored rows alone decide,
      // and the condition keeps to the index.
      if (!satisfies(column.fallback, op, values)) return stored;
      return "(" + stored + " OR NOT EXISTS (SELECT 1 FROM parameters WHERE run_id = r.id AND key = " + key +
             "))";
    }
    return "(r.id IN (SELECT run_id FROM metrics WHERE name = " + key + " AND value " + rhs + "))";
  }

  std::string expr_;
  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
  int depth_ = 0, comparisons_ = 0;
  bool last_boolean_ = false;  // whether the last literal was written as true or false
  const Vocabulary& vocabulary_;
};

}  // namespace

Column resolve_name(const std::string& name, const Vocabulary& v, const std::string& where) {
  for (const char* c : kRunColumns) {
    if (name == c) return {Column::Kind::run, name, {}};
  }
  std::vector<Column> exact, suffix;
  const auto scan = [&](const std::vector<std::string>& names, Column::Kind kind) {
    for (const std::string& n : names) {
      if (n == name) exact.push_back({kind, n, {}});
      if (n.size() > name.size() && n.compare(n.size() - name.size(), name.size(), name) == 0 &&
          n[n.size() - name.size() - 1] == '.') {
        suffix.push_back({kind, n, {}});
      }
    }
  };
  scan(v.parameters, Column::Kind::parameter);
  scan(v.metrics, Column::Kind::metric);
  std::vector<Column>& pick = exact.empty() ? suffix : exact;
  if (pick.size() == 1) {
    Column& c = pick.front();
    if (c.kind == Column::Kind::parameter) {
      if (const auto d = v.defaults.find(c.name); d != v.defaults.end()) c.fallback = d->second;
    }
    return c;
  }
  if (pick.empty())
    throw InputError(where + ": unknown name '" + name + "' (not a parameter, metric, status, study or id)");
  std::string list;
  for (const Column& c : pick) list += (list.empty() ? "" : ", ") + c.name;
  throw InputError(where + ": ambiguous name '" + name + "': it could be " + list);
}

CompiledQuery compile_query(const std::string& expr, const Vocabulary& vocabulary) {
  return Parser(expr, vocabulary).parse();
}

std::string column_sql(const Column& column, std::vector<Value>& values) {
  if (column.kind == Column::Kind::run) return "r." + column.name;
  values.push_back(column.name);
  const std::string key = "?" + std::to_string(values.size());
  if (column.kind == Column::Kind::parameter) {
    const std::string stored = "(SELECT value FROM parameters WHERE run_id = r.id AND key = " + key + ")";
    if (std::holds_alternative<std::monostate>(column.fallback)) return stored;
    // The default where the row is missing, not where it holds NULL, as the conditions take it.
    values.push_back(column.fallback);
    return "(CASE WHEN EXISTS (SELECT 1 FROM parameters WHERE run_id = r.id AND key = " + key + ") THEN " +
           stored + " ELSE ?" + std::to_string(values.size()) + " END)";
  }
  return "(SELECT value FROM metrics WHERE run_id = r.id AND name = " + key + ")";
}

Vocabulary vocabulary_of(Database& db, const Declared& declared) {
  std::set<std::string> params(declared.keys.begin(), declared.keys.end());
  Statement p = db.prepare("SELECT name FROM names WHERE what = 'parameter'");
  while (p.step()) params.insert(p.text(0));
  Vocabulary v;
  v.parameters.assign(params.begin(), params.end());
  Statement m = db.prepare("SELECT name FROM names WHERE what = 'metric' ORDER BY name");
  while (m.step()) v.metrics.push_back(m.text(0));
  v.defaults = declared.defaults;
  return v;
}

std::string display(const Value& v) {
  if (const auto* i = std::get_if<std::int64_t>(&v)) return std::to_string(*i);
  if (const auto* d = std::get_if<double>(&v)) {
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, *d);
    std::string text(buf, res.ptr);
    // A real keeps a '.' (30.0), as in study files, so it does not read as an integer.
    if (text.find_first_of(".einf") == std::string::npos) text += ".0";
    return text;
  }
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  return "";
}

}  // namespace caldera::catalog
