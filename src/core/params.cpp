// Lookup, formatting and storage of declared parameters. The declarations themselves live in
// declarations.cpp; everything here is generic over them.

#include "core/params.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <system_error>

#include "core/error.hpp"

namespace caldera {
namespace {

std::string shortest(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string format_int(std::int64_t v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

// Bounds read better as "100000" than as to_chars' shorter "1e+05"; beyond a million the
// exponent form is the readable one again.
std::string format_bound(double v, ParamType type) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::nearbyint(v) == v && (type == ParamType::Integer || std::fabs(v) < 1e7)) {
    return format_int(static_cast<std::int64_t>(v));
  }
  return shortest(v);
}

std::string format_interval(const ParamSpec& spec) {
  std::string s;
  s += spec.min && !spec.min->open ? "[" : "(";
  s += spec.min ? format_bound(spec.min->value, spec.type) : "-inf";
  s += ", ";
  s += spec.max ? format_bound(spec.max->value, spec.type) : "inf";
  s += spec.max && !spec.max->open ? "]" : ")";
  return s;
}

std::string quote(const std::string& text) {
  std::string s = "\"";
  for (const char c : text) {
    switch (c) {
      case '"':
        s += "\\\"";
        break;
      case '\\':
        s += "\\\\";
        break;
      case '\n':
        s += "\\n";
        break;
      case '\t':
        s += "\\t";
        break;
      case '\r':
        s += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          s += buf;
        } else {
          s += c;
        }
    }
  }
  return s + "\"";
}

std::string choice_list(const ParamSpec& spec) {
  std::string s;
  for (std::size_t i = 0; i < spec.choices.size(); ++i) {
    if (i > 0) s += ", ";
    s += quote(spec.choices[i]);
  }
  return s;
}

const char* type_word(ParamType type) {
  switch (type) {
    case ParamType::Real:
      return "real";
    case ParamType::Integer:
      return "integer";
    case ParamType::Text:
      return "string";
    case ParamType::Choice:
      return "choice";
    case ParamType::Boolean:
      return "boolean";
    case ParamType::RealList:
      return "list of reals";
  }
  return "?";
}

bool holds_declared_type(const ParamSpec& spec, const ParamValue& value) {
  switch (spec.type) {
    case ParamType::Real:
      return std::holds_alternative<double>(value) || std::holds_alternative<std::int64_t>(value);
    case ParamType::Integer:
      return std::holds_alternative<std::int64_t>(value);
    case ParamType::Text:
    case ParamType::Choice:
      return std::holds_alternative<std::string>(value);
    case ParamType::Boolean:
      return std::holds_alternative<bool>(value);
    case ParamType::RealList:
      return std::holds_alternative<RealList>(value);
  }
  return false;
}

// Typos in code that names a parameter are programming errors, not bad input.
const ParamSpec& declared(std::string_view key) {
  const ParamSpec* spec = find_parameter(key);
  if (spec == nullptr) throw std::logic_error("undeclared parameter '" + std::string(key) + "'");
  return *spec;
}

void require_type(const ParamSpec& spec, bool ok, const char* wanted) {
  if (!ok) {
    throw std::logic_error("parameter '" + spec.key + "' is " + type_word(spec.type) + ", not " + wanted);
  }
}

// A derived default (e.g. K0 from nu) has no value here; the caller computes it after has().
const ParamValue& require_value(const ParamValue* value, std::string_view key) {
  if (value == nullptr) throw InputError(std::string(key) + ": no value and no default");
  return *value;
}

}  // namespace

const ParamSpec* find_parameter(std::string_view key) {
  const auto& all = declared_parameters();
  const auto it = std::find_if(all.begin(), all.end(), [&](const ParamSpec& s) { return s.key == key; });
  return it == all.end() ? nullptr : &*it;
}

std::string describe_expected(const ParamSpec& spec) {
  switch (spec.type) {
    case ParamType::Real: {
      std::string s = "a number in " + format_interval(spec);
      if (!spec.unit.empty()) s += " (" + spec.unit + ")";
      return s;
    }
    case ParamType::Integer:
      return "an integer in " + format_interval(spec);
    case ParamType::Choice:
      return "one of " + choice_list(spec);
    case ParamType::Boolean:
      return "true or false";
    case ParamType::Text:
      return "a string";
    case ParamType::RealList: {
      std::string s = "an array of numbers in " + format_interval(spec);
      if (!spec.unit.empty()) s += " (" + spec.unit + ")";
      return s;
    }
  }
  return "?";
}

std::string format_value(const ParamValue& value) {
  if (const auto* b = std::get_if<bool>(&value)) return *b ? "true" : "false";
  if (const auto* i = std::get_if<std::int64_t>(&value)) return format_int(*i);
  if (const auto* s = std::get_if<std::string>(&value)) return quote(*s);
  if (const auto* list = std::get_if<RealList>(&value)) {
    std::string s = "[";
    for (std::size_t i = 0; i < list->size(); ++i) {
      if (i > 0) s += ", ";
      s += format_value(ParamValue{(*list)[i]});
    }
    return s + "]";
  }
  // A double prints with a '.' so that 30.0 is not mistaken for the integer 30.
  std::string s = shortest(std::get<double>(value));
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

std::string format_parameter_listing() {
  std::string out;
  for (const ParamSpec& spec : declared_parameters()) {
    out += spec.key + "  ";
    if (spec.type == ParamType::Choice) {
      out += "choice of " + choice_list(spec);
    } else {
      out += type_word(spec.type);
    }
    if (!spec.unit.empty()) out += ", " + spec.unit;
    if ((spec.type == ParamType::Real || spec.type == ParamType::Integer ||
         spec.type == ParamType::RealList) &&
        (spec.min || spec.max)) {
      out += ", in " + format_interval(spec);
    }
    if (spec.fallback) {
      out += ", default " + format_value(*spec.fallback);
    } else if (!spec.derived_default.empty()) {
      out += ", default: " + spec.derived_default;
    }
    if (!spec.physics) out += " (not physics)";
    out += "\n    " + spec.description + "\n";
  }
  return out;
}

std::string ParamOrigin::where() const { return line > 0 ? source + ":" + std::to_string(line) : source; }

void ParamSet::set(const std::string& key, ParamValue value, ParamOrigin origin) {
  const ParamSpec& spec = declared(key);
  require_type(spec, holds_declared_type(spec, value), "of the type given");
  if (spec.type == ParamType::Real) {
    if (const auto* i = std::get_if<std::int64_t>(&value)) value = static_cast<double>(*i);
  }
  for (auto& entry : values_) {
    if (entry.first == key) {
      entry.second = {std::move(value), std::move(origin)};
      return;
    }
  }
  values_.push_back({key, {std::move(value), std::move(origin)}});
}

bool ParamSet::has(std::string_view key) const { return lookup(key) != nullptr; }

bool ParamSet::is_set(std::string_view key) const {
  declared(key);
  return std::any_of(values_.begin(), values_.end(), [&](const auto& e) { return e.first == key; });
}

const ParamValue* ParamSet::lookup(std::string_view key) const {
  const ParamSpec& spec = declared(key);
  for (const auto& entry : values_) {
    if (entry.first == key) return &entry.second.first;
  }
  return spec.fallback ? &*spec.fallback : nullptr;
}

double ParamSet::real(std::string_view key) const {
  const ParamSpec& spec = declared(key);
  require_type(spec, spec.type == ParamType::Real, "real");
  const ParamValue& value = require_value(lookup(key), key);
  if (const auto* i = std::get_if<std::int64_t>(&value)) return static_cast<double>(*i);
  return std::get<double>(value);
}

std::int64_t ParamSet::integer(std::string_view key) const {
  const ParamSpec& spec = declared(key);
  require_type(spec, spec.type == ParamType::Integer, "integer");
  return std::get<std::int64_t>(require_value(lookup(key), key));
}

const std::string& ParamSet::text(std::string_view key) const {
  const ParamSpec& spec = declared(key);
  require_type(spec, spec.type == ParamType::Text || spec.type == ParamType::Choice, "string");
  return std::get<std::string>(require_value(lookup(key), key));
}

bool ParamSet::boolean(std::string_view key) const {
  const ParamSpec& spec = declared(key);
  require_type(spec, spec.type == ParamType::Boolean, "boolean");
  return std::get<bool>(require_value(lookup(key), key));
}

const RealList& ParamSet::real_list(std::string_view key) const {
  const ParamSpec& spec = declared(key);
  require_type(spec, spec.type == ParamType::RealList, "list of reals");
  return std::get<RealList>(require_value(lookup(key), key));
}

ParamOrigin ParamSet::origin(std::string_view key) const {
  declared(key);
  for (const auto& entry : values_) {
    if (entry.first == key) return entry.second.second;
  }
  return ParamOrigin{"default", 0};
}

std::vector<std::pair<std::string, ParamValue>> ParamSet::resolved() const {
  std::vector<std::pair<std::string, ParamValue>> out;
  for (const ParamSpec& spec : declared_parameters()) {
    if (const ParamValue* value = lookup(spec.key)) out.emplace_back(spec.key, *value);
  }
  return out;
}

}  // namespace caldera
