// Study files and `--set` overrides → a validated ParamSet. Every refusal names where the bad
// value came from (file:line or the override as typed), the key and what was expected.

#include "study/study.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <sstream>

#include "core/error.hpp"
#include "core/text_file.hpp"
#include "core/toml_text.hpp"
#include "study/cross_check.hpp"
#include "study/identity.hpp"

namespace caldera {
namespace {

constexpr const char* kSeeParams = "; see 'caldera params' for the declared keys";

// --- keys -------------------------------------------------------------------------------------

/// True when `key` names a group of declared parameters ("scene", "stages.geostatic").
bool is_table_prefix(std::string_view key) {
  const auto& all = declared_parameters();
  return std::any_of(all.begin(), all.end(), [&](const ParamSpec& s) {
    return s.key.size() > key.size() && s.key.compare(0, key.size(), key) == 0 && s.key[key.size()] == '.';
  });
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string_view last_segment(std::string_view key) {
  const auto dot = key.rfind('.');
  return dot == std::string_view::npos ? key : key.substr(dot + 1);
}

/// " (did you mean 'scene.dx'?)" or "". A one-letter slip beats a key in the wrong table
/// ("scene.nu" → "material.nu"), which beats a two-letter slip.
std::string suggestion(std::string_view key) {
  // A group name ("scene") is close to its own short keys ("scene.g"); suggesting them misleads.
  if (is_table_prefix(key)) return "";
  const ParamSpec* closest = nullptr;
  std::size_t closest_distance = 3;
  const ParamSpec* same_last = nullptr;
  for (const ParamSpec& spec : declared_parameters()) {
    const std::size_t d = edit_distance(key, spec.key);
    if (d < closest_distance) {
      closest = &spec;
      closest_distance = d;
    }
    if (same_last == nullptr && last_segment(spec.key) == last_segment(key)) same_last = &spec;
  }
  const ParamSpec* pick = closest != nullptr && closest_distance <= 1 ? closest
                          : same_last != nullptr                      ? same_last
                                                                      : closest;
  return pick == nullptr ? "" : " (did you mean '" + pick->key + "'?)";
}

[[noreturn]] void throw_unknown_key(const std::string& where, const std::string& key) {
  throw InputError(where + ": unknown key '" + key + "'" + kSeeParams + suggestion(key));
}

// --- values -----------------------------------------------------------------------------------

/// A TOML value as an error message names it: "the string \"tall\"", "the float 30.0".
std::string describe_node(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string:
      return "the string " + format_value(ParamValue{node.as_string()->get()});
    case toml::node_type::integer:
      return "the integer " + format_value(ParamValue{node.as_integer()->get()});
    case toml::node_type::floating_point:
      return "the float " + format_value(ParamValue{node.as_floating_point()->get()});
    case toml::node_type::boolean:
      return "the boolean " + format_value(ParamValue{node.as_boolean()->get()});
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    case toml::node_type::none:
      break;
  }
  return "nothing";
}

[[noreturn]] void throw_expected(const std::string& where, const ParamSpec& spec, const std::string& got) {
  throw InputError(where + ": " + spec.key + ": expected " + describe_expected(spec) + ", got " + got);
}

bool in_range(const ParamSpec& spec, double v) {
  // NaN fails every comparison below; inf would pass a one-sided range, so refuse it outright.
  if ((spec.min || spec.max) && !std::isfinite(v)) return false;
  if (spec.min && !(spec.min->open ? v > spec.min->value : v >= spec.min->value)) return false;
  if (spec.max && !(spec.max->open ? v < spec.max->value : v <= spec.max->value)) return false;
  return true;
}

/// Refuses a value of the declared type that its range or choices exclude; `written` is the
/// value as the user wrote it.
void check_allowed(const ParamSpec& spec, const ParamValue& value, const std::string& written,
                   const std::string& where) {
  bool ok = true;
  if (const auto* d = std::get_if<double>(&value)) ok = in_range(spec, *d);
  if (const auto* i = std::get_if<std::int64_t>(&value)) {
    ok = in_range(spec, static_cast<double>(*i));
  }
  if (const auto* list = std::get_if<RealList>(&value)) {
    ok = std::all_of(list->begin(), list->end(), [&](double v) { return in_range(spec, v); });
  }
  if (spec.type == ParamType::Choice) {
    const auto& name = std::get<std::string>(value);
    ok = std::find(spec.choices.begin(), spec.choices.end(), name) != spec.choices.end();
  }
  if (!ok) throw_expected(where, spec, written);
}

/// The value of `node` for `spec`, type- and range-checked.
ParamValue convert(const ParamSpec& spec, const toml::node& node, const std::string& where) {
  std::optional<ParamValue> value;
  std::string written;
  switch (spec.type) {
    case ParamType::Real:
      if (const auto* f = node.as_floating_point()) {
        value = f->get();
        written = format_value(*value);
      } else if (const auto* i = node.as_integer()) {
        value = static_cast<double>(i->get());
        written = format_value(ParamValue{i->get()});  // "30", as written, not "30.0"
      }
      break;
    case ParamType::Integer:
      if (const auto* i = node.as_integer()) value = i->get();
      break;
    case ParamType::Text:
    case ParamType::Choice:
      if (const auto* s = node.as_string()) value = s->get();
      break;
    case ParamType::Boolean:
      if (const auto* b = node.as_boolean()) value = b->get();
      break;
    case ParamType::RealList:
      if (const auto* arr = node.as_array()) {
        RealList list;
        for (const toml::node& item : *arr) {
          if (const auto* f = item.as_floating_point()) {
            list.push_back(f->get());
          } else if (const auto* i = item.as_integer()) {
            list.push_back(static_cast<double>(i->get()));
          } else {
            throw_expected(where, spec, "an array holding " + describe_node(item));
          }
        }
        value = std::move(list);
      }
      break;
  }
  if (!value) throw_expected(where, spec, describe_node(node));
  if (written.empty()) written = format_value(*value);
  check_allowed(spec, *value, written, where);
  return *value;
}

// --- the study file ---------------------------------------------------------------------------

std::string read_text(const std::string& path) {
  // A study is a few kilobytes of TOML.
  return read_text_file(path, "the study file", "a study file (TOML)", std::size_t{4} << 20);
}

struct Leaf {
  std::string key;
  const toml::node* node;
  toml::source_position position;
};

/// Flattens the document into dotted keys. Tables are entered unless they sit at a declared
/// key, so an unknown key is reported whole ("scen.dx", which suggests "scene.dx").
void collect(const toml::table& table, const std::string& prefix, std::vector<Leaf>& out) {
  for (auto&& [name, node] : table) {
    const std::string key = prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    const toml::table* sub = node.as_table();
    if (sub != nullptr && find_parameter(key) == nullptr && (!sub->empty() || is_table_prefix(key))) {
      collect(*sub, key, out);
    } else {
      out.push_back({key, &node, node.source().begin});
    }
  }
}

void apply_file(ParamSet& params, const toml::table& doc, const std::string& path) {
  std::vector<Leaf> leaves;
  collect(doc, "", leaves);
  // Tables iterate in key order; report the first problem as it appears in the file.
  std::stable_sort(leaves.begin(), leaves.end(), [](const Leaf& a, const Leaf& b) {
    return a.position.line != b.position.line ? a.position.line < b.position.line
                                              : a.position.column < b.position.column;
  });
  for (const Leaf& leaf : leaves) {
    const ParamOrigin origin{path, static_cast<int>(leaf.position.line)};
    const std::string where = origin.where();
    const ParamSpec* spec = find_parameter(leaf.key);
    if (spec == nullptr) {
      if (is_table_prefix(leaf.key)) {
        const auto& first =
            *std::find_if(declared_parameters().begin(), declared_parameters().end(),
                          [&](const ParamSpec& s) { return s.key.rfind(leaf.key + ".", 0) == 0; });
        throw InputError(where + ": " + leaf.key + ": expected a table of parameters such as '" + first.key +
                         "', got " + describe_node(*leaf.node));
      }
      throw_unknown_key(where, leaf.key);
    }
    // One parameter written twice, as a quoted "table.key" and under its table: TOML sees two
    // keys, the study one.
    if (params.is_set(leaf.key)) {
      throw InputError(where + ": " + leaf.key + ": expected each parameter once, got it again (first at " +
                       params.origin(leaf.key).where() + ")");
    }
    params.set(leaf.key, convert(*spec, *leaf.node, where), origin);
  }
}

// --- overrides --------------------------------------------------------------------------------

std::string trim(std::string_view s) {
  const auto begin = s.find_first_not_of(" \t");
  if (begin == std::string_view::npos) return "";
  const auto end = s.find_last_not_of(" \t");
  return std::string(s.substr(begin, end - begin + 1));
}

struct Assignment {
  std::string key;
  std::string value;
};

Assignment split_assignment(const std::string& text) {
  const auto eq = text.find('=');
  Assignment a;
  if (eq != std::string::npos) {
    a = {trim(std::string_view(text).substr(0, eq)), trim(std::string_view(text).substr(eq + 1))};
  }
  if (a.key.empty()) throw InputError("--set " + text + ": expected key=value");
  return a;
}

}  // namespace

void apply_override(ParamSet& params, const std::string& assignment) {
  const std::string where = "--set " + assignment;
  const Assignment a = split_assignment(assignment);
  const ParamSpec* spec = find_parameter(a.key);
  if (spec == nullptr) throw_unknown_key(where, a.key);

  // The value is read as TOML ("x = <value>") so 0.004, 30, true and "quoted" mean what they
  // would in a study file.
  std::optional<toml::table> doc;
  try {
    doc = toml::parse("x = " + a.value);
  } catch (const toml::parse_error&) {
  }
  const toml::node* node = doc && doc->size() == 1 ? doc->get("x") : nullptr;
  if (node != nullptr) {
    params.set(a.key, convert(*spec, *node, where), ParamOrigin{"--set", 0});
    return;
  }
  // Unquoted names are the natural way to type a string on a command line.
  if (spec->type == ParamType::Text || spec->type == ParamType::Choice) {
    if (!is_utf8(a.value))
      throw InputError(where + ": " + a.key + ": expected text in UTF-8; the value holds bytes that are not");
    const ParamValue value{a.value};
    check_allowed(*spec, value, format_value(value), where);
    params.set(a.key, value, ParamOrigin{"--set", 0});
    return;
  }
  throw_expected(where, *spec, "'" + a.value + "'");
}

// --- sweeps -----------------------------------------------------------------------------------

namespace {

/// The most runs one study may sweep.
constexpr double kMaxSweepRuns = 100000;

/// One axis of the sweep: a single key, or a zipped group whose keys move together.
struct Axis {
  std::vector<std::string> keys;
  std::vector<int> lines;                       // where each key's list is, per key
  std::vector<std::vector<ParamValue>> values;  // values[k][i]: key k at point i
  std::size_t size() const { return values.empty() ? 0 : values.front().size(); }
};

/// Reads the values of `key` (an array) into `axis`.
void add_sweep_key(Axis& axis, const std::string& key, const toml::node& node, const std::string& path) {
  const std::string where = path + ":" + std::to_string(node.source().begin.line);
  const ParamSpec* spec = find_parameter(key);
  if (spec == nullptr) throw_unknown_key(where, key);
  const toml::array* list = node.as_array();
  if (list == nullptr || list->empty()) {
    throw InputError(where + ": sweep." + key + ": expected a non-empty array of values for " + key +
                     ", got " + (list == nullptr ? describe_node(node) : std::string("an empty array")));
  }
  std::vector<ParamValue> values;
  for (const toml::node& item : *list) values.push_back(convert(*spec, item, where));
  axis.keys.push_back(key);
  axis.lines.push_back(static_cast<int>(node.source().begin.line));
  axis.values.push_back(std::move(values));
}

std::vector<Axis> read_sweep(const toml::table& sweep, const std::string& path) {
  std::vector<Axis> axes;
  std::vector<Leaf> leaves;
  const toml::node* zip = sweep.get("zip");
  // A [sweep.zip] table (one bracket) is the likely slip: said as such, before its keys are
  // read as keys of their own ("zip.material.psi0").
  if (zip != nullptr && !(zip->is_array() && zip->as_array()->is_array_of_tables())) {
    throw InputError(path + ":" + std::to_string(zip->source().begin.line) +
                     ": sweep.zip: expected [[sweep.zip]] tables of equally long arrays, got " +
                     describe_node(*zip));
  }
  collect(sweep, "", leaves);  // the original table: a copy would lose the source lines
  std::erase_if(leaves, [](const Leaf& leaf) { return leaf.key == "zip"; });
  std::stable_sort(leaves.begin(), leaves.end(),
                   [](const Leaf& a, const Leaf& b) { return a.position.line < b.position.line; });
  for (const Leaf& leaf : leaves) {
    Axis axis;
    add_sweep_key(axis, leaf.key, *leaf.node, path);
    axes.push_back(std::move(axis));
  }
  if (zip != nullptr) {
    const toml::array* groups = zip->as_array();
    const std::string where = path + ":" + std::to_string(zip->source().begin.line);
    if (groups == nullptr || !groups->is_array_of_tables()) {
      throw InputError(where + ": sweep.zip: expected [[sweep.zip]] tables of equally long arrays, got " +
                       describe_node(*zip));
    }
    for (const toml::node& group : *groups) {
      std::vector<Leaf> members;
      collect(*group.as_table(), "", members);
      std::stable_sort(members.begin(), members.end(),
                       [](const Leaf& a, const Leaf& b) { return a.position.line < b.position.line; });
      Axis axis;
      for (const Leaf& m : members) add_sweep_key(axis, m.key, *m.node, path);
      for (std::size_t k = 1; k < axis.keys.size(); ++k) {
        if (axis.values[k].size() != axis.values[0].size()) {
          throw InputError(path + ":" + std::to_string(axis.lines[k]) + ": sweep.zip: " + axis.keys[k] +
                           ": expected " + std::to_string(axis.values[0].size()) + " values, as many as " +
                           axis.keys[0] + " in the same group, got " + std::to_string(axis.values[k].size()));
        }
      }
      if (axis.keys.empty()) {
        // An empty group sweeps nothing: most likely its keys went under another table.
        throw InputError(
            path + ":" + std::to_string(group.source().begin.line) +
            ": sweep.zip: expected a [[sweep.zip]] table of equally long arrays, got an empty table");
      }
      axes.push_back(std::move(axis));
    }
  }
  // A key swept twice would make the product ambiguous.
  std::map<std::string, int> seen;
  for (const Axis& a : axes) {
    for (std::size_t k = 0; k < a.keys.size(); ++k) {
      if (!seen.emplace(a.keys[k], a.lines[k]).second) {
        throw InputError(path + ":" + std::to_string(a.lines[k]) + ": sweep: " + a.keys[k] +
                         ": swept twice (first at line " + std::to_string(seen[a.keys[k]]) + ")");
      }
    }
  }
  return axes;
}

/// Validates one run's parameters (the cross-checks) and names it.
void finish_run(Study& study, const std::string& path,
                const std::map<std::string, std::string, std::less<>>& texts) {
  bool blamed_swept = false;  // the key a failed check names is swept: its line is the sweep's
  try {
    cross_check(study.params, [&](const char* key) {
      blamed_swept =
          std::any_of(study.swept.begin(), study.swept.end(), [&](const auto& s) { return s.first == key; });
      if (const auto it = texts.find(key); it != texts.end()) return it->second;
      return study.params.is_set(key) ? study.params.origin(key).where() : path;
    });
  } catch (const InputError& e) {
    // A check across keys may fail for one point of a sweep only: name the point, whose values
    // the line of a key that is not swept does not show.
    if (study.swept.empty() || blamed_swept) throw;
    std::string point;
    for (const auto& [key, value] : study.swept)
      point += (point.empty() ? "" : ", ") + key + " = " + format_value(value);
    throw InputError(std::string(e.what()) + " (in the sweep's point " + point + ")");
  }
  const bool named = study.params.is_set("study.name") && !study.params.text("study.name").empty();
  study.name = named ? study.params.text("study.name") : std::filesystem::path(path).stem().string();
  // The name is a line of the reports and a cell of the catalogue's tables: one line. (A Slurm
  // submit asks more of it: check_name_for_slurm.)
  if (std::any_of(study.name.begin(), study.name.end(), [](char c) {
        const auto u = static_cast<unsigned char>(c);
        return u < 0x20 || u == 0x7f;
      })) {
    const std::string where = named ? (texts.count("study.name") ? texts.at("study.name")
                                                                 : study.params.origin("study.name").where())
                                    : path;
    throw InputError(where + ": study.name: expected a name without control characters (it is a line of " +
                     "the reports), got " + format_value(ParamValue{study.name}));
  }
}

toml::table parse_file(const std::string& path) {
  const std::string text = read_text(path);
  try {
    return toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    const auto& begin = e.source().begin;
    throw InputError(toml_syntax_error(path, text, begin.line, begin.column, e.description()));
  }
}

}  // namespace

std::vector<Study> expand_study(const std::string& path, const std::vector<std::string>& overrides) {
  // The path is recorded in the catalogue and its JSON, and names the study when study.name
  // does not.
  if (!is_utf8(path))
    throw InputError(path + ": expected a study file whose path is UTF-8 (it is recorded in the catalogue)");
  toml::table doc = parse_file(path);
  std::vector<Axis> axes;
  if (const toml::node* sweep = doc.get("sweep")) {
    if (!sweep->is_table()) {
      throw InputError(path + ":" + std::to_string(sweep->source().begin.line) +
                       ": sweep: expected a table of parameter lists, got " + describe_node(*sweep));
    }
    axes = read_sweep(*sweep->as_table(), path);
    doc.erase("sweep");
  }
  Study base;
  base.path = path;
  apply_file(base.params, doc, path);
  std::map<std::string, std::string, std::less<>> texts;
  for (const std::string& assignment : overrides) {
    const std::string key = split_assignment(assignment).key;
    for (const Axis& a : axes) {
      for (std::size_t k = 0; k < a.keys.size(); ++k) {
        if (a.keys[k] == key) {
          throw InputError("--set " + assignment + ": " + key +
                           ": expected a key the study does not sweep (" + path + ":" +
                           std::to_string(a.lines[k]) + " sweeps it)");
        }
      }
    }
    apply_override(base.params, assignment);
    texts[key] = "--set " + assignment;
  }

  // A sweep's runs are expanded in memory (a few kB each) and catalogued before any runs: bound
  // their number before the product is taken.
  {
    double count = 1.0;
    std::string sizes;
    for (const Axis& a : axes) {
      count *= static_cast<double>(a.size());
      sizes += (sizes.empty() ? "" : " x ") + std::to_string(a.size());
    }
    if (count > kMaxSweepRuns) {
      std::ostringstream total;  // a whole number, however large
      total.precision(0);
      total << std::fixed << count;
      throw InputError(path + ":" + std::to_string(axes.front().lines.front()) +
                       ": sweep: expected at most " + std::to_string(static_cast<long>(kMaxSweepRuns)) +
                       " runs, got " + sizes + " = " + total.str() +
                       "; split the study, or sweep fewer values");
    }
  }
  // The Cartesian product of the axes, the last axis varying fastest.
  std::vector<Study> runs;
  std::map<std::string, std::size_t> ids;  // run id -> its point
  std::vector<std::vector<std::size_t>> points;  // each run's index on each axis
  std::vector<std::size_t> index(axes.size(), 0);
  while (true) {
    Study run = base;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      for (std::size_t k = 0; k < axes[a].keys.size(); ++k) {
        run.params.set(axes[a].keys[k], axes[a].values[k][index[a]], ParamOrigin{path, axes[a].lines[k]});
        run.swept.emplace_back(axes[a].keys[k], axes[a].values[k][index[a]]);
      }
    }
    finish_run(run, path, texts);
    // Two points of the sweep with the same physics are one run: the second would be a silent
    // cache hit of the first (a sweep over a key that is not physics, such as study.name or
    // numerics.threads, or the same values twice).
    const std::string id = run_id(run.params);
    if (const auto seen = ids.find(id); seen != ids.end()) {
      std::string a, b;
      for (const auto& [key, value] : runs[seen->second].swept)
        a += (a.empty() ? "" : ", ") + key + " = " + format_value(value);
      for (const auto& [key, value] : run.swept)
        b += (b.empty() ? "" : ", ") + key + " = " + format_value(value);
      // The line of the first axis on which the two points lie apart.
      std::size_t axis = 0;
      while (axis + 1 < axes.size() && points[seen->second][axis] == index[axis]) ++axis;
      const std::string line = axes.empty() ? "" : ":" + std::to_string(axes[axis].lines.front());
      throw InputError(path + line + ": sweep: the points (" + a + ") and (" + b + ") are the same run " +
                       id +
                       " (they differ in no physics parameter); expected each point to be a run of its own");
    }
    ids.emplace(id, runs.size());
    points.push_back(index);
    runs.push_back(std::move(run));
    std::size_t a = axes.size();
    while (a > 0) {
      --a;
      if (++index[a] < axes[a].size()) break;
      index[a] = 0;
      if (a == 0) return runs;
    }
    if (axes.empty()) return runs;
  }
}

void check_name_for_slurm(const Study& run) {
  const std::string& name = run.name;
  const bool bad = name.empty() || name.front() == '.' || std::any_of(name.begin(), name.end(), [](char c) {
                     return c == ' ' || c == '\t' || c == '/' || c == '\\' || c == '%' || c == '#' ||
                            c == '\'' || c == '"';
                   });
  if (!bad) return;
  const bool named = run.params.is_set("study.name") && !run.params.text("study.name").empty();
  std::string where = named ? run.params.origin("study.name").where() : run.path;
  if (where == "--set") where += " study.name=" + name;
  throw InputError(
      where +
      ": study.name: expected a name without spaces, quotes, '/', '\\', '%' or '#' that does not begin "
      "with '.', since `caldera submit` names the submission's folder and its Slurm jobs by it, got " +
      format_value(ParamValue{name}) + (named ? "" : " from the file's name; set study.name"));
}

Study load_study(const std::string& path, const std::vector<std::string>& overrides) {
  std::vector<Study> runs = expand_study(path, overrides);
  if (runs.size() != 1) {
    throw InputError(path + ": the study sweeps " + std::to_string(runs.size()) +
                     " runs; expected a single run here");
  }
  return std::move(runs.front());
}

}  // namespace caldera
