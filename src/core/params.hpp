#pragma once
// Declared parameters: every parameter a study may set is declared once, with its type, unit,
// allowed range, default and a one-line description. The declaration drives parsing of study
// files and `--set` overrides, `caldera params`, and every error message about input.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace caldera {

enum class ParamType { Real, Integer, Text, Choice, Boolean, RealList };

/// A parameter value. Integer and Real stay distinct: a Real parameter given as `30` in TOML is
/// stored as the double 30.0; an Integer parameter given as `30.0` is refused. A RealList is a
/// TOML array of numbers (output cadences such as snapshot displacements), each in the range.
using RealList = std::vector<double>;
using ParamValue = std::variant<bool, std::int64_t, double, std::string, RealList>;

/// One end of a numeric range; `open` excludes the bound itself.
struct Bound {
  double value;
  bool open = false;
};

struct ParamSpec {
  std::string key;  ///< full dotted name, e.g. "scene.dx"
  ParamType type = ParamType::Real;
  std::string unit;                    ///< "m", "Pa", "kg/m^3", "degrees", "" if dimensionless
  std::optional<Bound> min;            ///< numeric lower bound (Real, Integer)
  std::optional<Bound> max;            ///< numeric upper bound (Real, Integer)
  std::vector<std::string> choices;    ///< allowed names (Choice)
  std::optional<ParamValue> fallback;  ///< the default; nullopt when derived from others
  std::string derived_default;         ///< for derived defaults, how, e.g. "nu/(1-nu)"
  std::string description;             ///< one line
  bool physics = true;                 ///< changes the results (part of a run's identity)
  /// A physics parameter added after runs were catalogued without it: it enters a run's
  /// identity only where it differs from its default, so the runs made before it keep their
  /// ids. Its default must never change.
  bool identity_when_set = false;
};

/// All declared parameters, in the order `caldera params` lists them.
const std::vector<ParamSpec>& declared_parameters();

/// The declaration of `key`, or nullptr when no such parameter is declared.
const ParamSpec* find_parameter(std::string_view key);

/// The text `caldera params` prints: one block per parameter with its type, unit, range,
/// default and description, in declaration order.
std::string format_parameter_listing();

/// "a number in (0, 1000] (m)", "one of no-slip, free-slip", ...: what a value must be.
std::string describe_expected(const ParamSpec& spec);

/// Formats a value the way a user would write it in TOML ("0.004", "30", "\"no-slip\"", "true",
/// "[0.01, 0.02]").
std::string format_value(const ParamValue& value);

/// Where a value came from, for error messages.
struct ParamOrigin {
  std::string source;  ///< the study file's path, "--set", or "default"
  int line = 0;        ///< 1-based line in the study file; 0 when unknown
  /// "quick.toml:7", "--set", "default"
  std::string where() const;
};

/// The values of one run: explicit values with their origins; declared defaults fill the rest.
class ParamSet {
 public:
  /// Stores `value` for `key` (already validated against its declaration by the caller).
  void set(const std::string& key, ParamValue value, ParamOrigin origin);

  /// True when `key` has an explicit value or a declared default.
  bool has(std::string_view key) const;
  /// True when `key` was given explicitly (study file or --set).
  bool is_set(std::string_view key) const;

  /// Typed lookups; throw std::logic_error for undeclared keys or a type mismatch, and
  /// InputError when the parameter has neither a value nor a default.
  double real(std::string_view key) const;
  std::int64_t integer(std::string_view key) const;
  const std::string& text(std::string_view key) const;  ///< Text and Choice
  bool boolean(std::string_view key) const;
  const RealList& real_list(std::string_view key) const;

  /// The origin of an explicit value; {"default", 0} otherwise.
  ParamOrigin origin(std::string_view key) const;

  /// Every declared parameter that has a value (explicit or default), in declaration order.
  std::vector<std::pair<std::string, ParamValue>> resolved() const;

 private:
  const ParamValue* lookup(std::string_view key) const;
  std::vector<std::pair<std::string, std::pair<ParamValue, ParamOrigin>>> values_;
};

}  // namespace caldera
