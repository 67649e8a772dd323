#include "catalog/select.hpp"

#include <charconv>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>
#include <vector>

#include "catalog/catalog.hpp"

namespace caldera::catalog {

Table select_runs(Database& db, const std::string& query, const std::vector<std::string>& columns,
                  const Declared& declared) {
  const Vocabulary v = vocabulary_of(db, declared);
  CompiledQuery q;
  if (!query.empty()) q = compile_query(query, v);
  std::vector<Column> shown;
  if (columns.empty()) {
    for (const Column& c : q.names) {
      if (c.kind != Column::Kind::run) shown.push_back(c);
    }
  } else {
    for (const std::string& name : columns) shown.push_back(resolve_name(name, v, "--columns"));
  }
  // The column subqueries come first in the SQL, so their placeholders are numbered after the
  // condition's: renumber by building the select list with the condition's values already in.
  std::vector<Value> values = q.values;
  std::string sql = "SELECT r.id, r.study, r.status";
  Table t;
  t.header = {"id", "study", "status"};
  t.kinds = {"", "", ""};
  Statement kind = db.prepare("SELECT kind FROM parameters WHERE key = ?1 LIMIT 1");
  for (const Column& c : shown) {
    sql += ", " + column_sql(c, values);
    t.header.push_back(c.name);
    std::string k;
    if (c.kind == Column::Kind::parameter) {
      kind.bind(1, c.name);
      if (kind.step()) k = kind.text(0);
      kind.reset();
    } else if (c.kind == Column::Kind::metric && is_count_metric(c.name)) {
      k = "count";
    }
    t.kinds.push_back(k);
  }
  sql += " FROM runs r";
  if (!q.where.empty()) sql += " WHERE " + q.where;
  sql += " ORDER BY r.study, r.created_at, r.id";
  Statement s = db.prepare(sql);
  for (std::size_t k = 0; k < values.size(); ++k) s.bind(static_cast<int>(k + 1), values[k]);
  while (s.step()) {
    std::vector<Value> row;
    for (int c = 0; c < s.columns(); ++c) {
      Value value = s.value(c);
      // A count, kept as a REAL, comes back an integer (catalog::is_count_metric).
      const double* d = std::get_if<double>(&value);
      if (t.kinds[static_cast<std::size_t>(c)] == "count" && d != nullptr) {
        if (const auto count = count_value(t.header[static_cast<std::size_t>(c)], *d)) value = *count;
      }
      row.push_back(std::move(value));
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string markdown_cell(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n' || c == '\r') {
      out += ' ';  // a table row is one line
    } else {
      out += c;
    }
  }
  return out;
}

std::string format_table(const Table& t, const std::string& format) {
  std::string out;
  if (format == "json") {
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (const auto& row : t.rows) {
      nlohmann::ordered_json o;
      for (std::size_t c = 0; c < t.header.size(); ++c) {
        const Value& v = row[c];
        const std::string& kind = c < t.kinds.size() ? t.kinds[c] : std::string();
        if (kind == "boolean" && std::holds_alternative<std::int64_t>(v)) {
          o[t.header[c]] = std::get<std::int64_t>(v) != 0;
          continue;
        }
        if (kind == "list" && std::holds_alternative<std::string>(v)) {
          const nlohmann::json list = nlohmann::json::parse(std::get<std::string>(v), nullptr, false);
          if (!list.is_discarded()) {
            o[t.header[c]] = list;
            continue;
          }
        }
        if (const auto* i = std::get_if<std::int64_t>(&v))
          o[t.header[c]] = *i;
        else if (const auto* d = std::get_if<double>(&v))
          o[t.header[c]] = *d;
        else if (const auto* s = std::get_if<std::string>(&v))
          o[t.header[c]] = *s;
        else
          o[t.header[c]] = nullptr;
      }
      rows.push_back(o);
    }
    return rows.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  }
  if (format == "csv") {
    for (std::size_t c = 0; c < t.header.size(); ++c) out += (c ? "," : "") + csv_field(t.header[c]);
    out += "\n";
    for (const auto& row : t.rows) {
      for (std::size_t c = 0; c < row.size(); ++c) out += (c ? "," : "") + csv_field(display(row[c]));
      out += "\n";
    }
    return out;
  }
  // A markdown cell's text escaped; the aligned table's as it is.
  const auto text = [&](const std::string& s) { return format == "markdown" ? markdown_cell(s) : s; };
  std::vector<std::size_t> width(t.header.size());
  for (std::size_t c = 0; c < t.header.size(); ++c) width[c] = text(t.header[c]).size();
  for (const auto& row : t.rows) {
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], text(display(row[c])).size());
  }
  const auto line = [&](const std::vector<std::string>& cells) {
    std::string s = format == "markdown" ? "|" : "";
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string pad(width[c] - cells[c].size(), ' ');
      s += format == "markdown" ? " " + cells[c] + pad + " |" : (c ? "  " : "") + cells[c] + pad;
    }
    while (format != "markdown" && !s.empty() && s.back() == ' ') s.pop_back();
    return s + "\n";
  };
  std::vector<std::string> head;
  for (const std::string& h : t.header) head.push_back(text(h));
  out += line(head);
  if (format == "markdown") {
    std::vector<std::string> rule;
    for (const std::size_t w : width) rule.push_back(std::string(w, '-'));
    out += line(rule);
  }
  for (const auto& row : t.rows) {
    std::vector<std::string> cells;
    for (const Value& v : row) cells.push_back(text(display(v)));
    out += line(cells);
  }
  return out;
}

}  // namespace caldera::catalog
