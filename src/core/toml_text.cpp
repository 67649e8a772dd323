#include "core/toml_text.hpp"

#include <algorithm>
#include <cctype>
#include <sstream>

namespace caldera {

std::string toml_header_name(const std::string& line) {
  const std::size_t first = line.find_first_not_of(" \t");
  if (first == std::string::npos || line[first] != '[') return "";
  const bool array = line.compare(first, 2, "[[") == 0;
  const std::size_t open = first + (array ? 2 : 1);
  const std::size_t close = line.find(array ? "]]" : "]", open);
  if (close == std::string::npos) return "";
  std::string name = line.substr(open, close - open);
  const auto key_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == ' ' ||
           c == '\t' || c == '"' || c == '\'';
  };
  if (!std::all_of(name.begin(), name.end(), key_char)) return "";
  const std::size_t rest = line.find_first_not_of(" \t", close + (array ? 2 : 1));
  if (rest != std::string::npos && line[rest] != '#') return "";
  name.erase(0, name.find_first_not_of(" \t"));
  name.erase(name.find_last_not_of(" \t") + 1);
  return name;
}

std::string toml_table_above(const std::string& text, std::size_t line) {
  std::string table;
  std::istringstream in(text);
  std::string l;
  for (std::size_t n = 1; n <= line && std::getline(in, l); ++n) {
    const std::string name = toml_header_name(l);
    if (n == line) return name.empty() ? table : "";
    if (!name.empty()) table = name;
  }
  return table;
}

std::string toml_syntax_error(const std::string& path, const std::string& text, std::size_t line,
                              std::size_t column, std::string_view description) {
  const std::string table = toml_table_above(text, line);
  return path + ":" + std::to_string(line) + ":" + std::to_string(column) +
         ": invalid TOML: " + std::string(description) + (table.empty() ? "" : " (in [" + table + "])");
}

}  // namespace caldera
