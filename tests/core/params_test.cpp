#include "core/params.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "core/error.hpp"

namespace caldera {
namespace {

bool within(const ParamSpec& spec, double v) {
  if (spec.min && (spec.min->open ? !(v > spec.min->value) : !(v >= spec.min->value))) return false;
  if (spec.max && (spec.max->open ? !(v < spec.max->value) : !(v <= spec.max->value))) return false;
  return true;
}

TEST(ParamsDeclarations, KeysAreUniqueDottedAndNeverAGroupOfOtherKeys) {
  std::set<std::string> keys;
  for (const ParamSpec& spec : declared_parameters()) {
    EXPECT_TRUE(keys.insert(spec.key).second) << "declared twice: " << spec.key;
    EXPECT_NE(spec.key.find('.'), std::string::npos) << spec.key;
    EXPECT_EQ(spec.key.find(' '), std::string::npos) << spec.key;
  }
  // A key that is also a table prefix of another could not be written in TOML.
  for (const std::string& key : keys) {
    for (const std::string& other : keys) {
      EXPECT_NE(other.rfind(key + ".", 0), 0u) << key << " is a prefix of " << other;
    }
  }
}

TEST(ParamsDeclarations, EachHasADescriptionAndExactlyOneKindOfDefault) {
  for (const ParamSpec& spec : declared_parameters()) {
    EXPECT_FALSE(spec.description.empty()) << spec.key;
    EXPECT_NE(spec.fallback.has_value(), !spec.derived_default.empty())
        << spec.key << ": needs a fallback or a derived default, not both";
  }
}

TEST(ParamsDeclarations, FallbacksAreOfTheirOwnTypeAndInTheirOwnRange) {
  for (const ParamSpec& spec : declared_parameters()) {
    if (spec.type == ParamType::Real || spec.type == ParamType::Integer || spec.type == ParamType::RealList) {
      EXPECT_TRUE(spec.min && spec.max) << spec.key << ": numeric parameters are bounded";
    }
    if (spec.type == ParamType::Choice) {
      EXPECT_FALSE(spec.choices.empty()) << spec.key;
    }
    if (!spec.fallback) continue;
    const ParamValue& v = *spec.fallback;
    switch (spec.type) {
      case ParamType::Real:
        ASSERT_TRUE(std::holds_alternative<double>(v)) << spec.key;
        EXPECT_TRUE(within(spec, std::get<double>(v))) << spec.key;
        break;
      case ParamType::Integer:
        ASSERT_TRUE(std::holds_alternative<std::int64_t>(v)) << spec.key;
        EXPECT_TRUE(within(spec, static_cast<double>(std::get<std::int64_t>(v)))) << spec.key;
        break;
      case ParamType::Choice: {
        ASSERT_TRUE(std::holds_alternative<std::string>(v)) << spec.key;
        const auto& c = spec.choices;
        EXPECT_NE(std::find(c.begin(), c.end(), std::get<std::string>(v)), c.end()) << spec.key;
        break;
      }
      case ParamType::Text:
        EXPECT_TRUE(std::holds_alternative<std::string>(v)) << spec.key;
        break;
      case ParamType::Boolean:
        EXPECT_TRUE(std::holds_alternative<bool>(v)) << spec.key;
        break;
      case ParamType::RealList:
        ASSERT_TRUE(std::holds_alternative<RealList>(v)) << spec.key;
        for (const double x : std::get<RealList>(v)) EXPECT_TRUE(within(spec, x)) << spec.key;
        break;
    }
  }
}

TEST(ParamsLookup, FindParameterFindsDeclaredKeysOnly) {
  ASSERT_NE(find_parameter("scene.dx"), nullptr);
  EXPECT_EQ(find_parameter("scene.dx")->key, "scene.dx");
  EXPECT_EQ(find_parameter("scene.dz"), nullptr);
  EXPECT_EQ(find_parameter("scene"), nullptr);
  EXPECT_EQ(find_parameter(""), nullptr);
}

TEST(ParamsFormat, DescribeExpectedOfDeclaredParameters) {
  auto describe = [](const char* key) { return describe_expected(*find_parameter(key)); };
  EXPECT_EQ(describe("scene.dx"), "a number in (0, 1000] (m)");
  EXPECT_EQ(describe("scene.L"), "a number in (0, 100000] (m)");
  EXPECT_EQ(describe("material.nu"), "a number in [0, 0.5)");
  EXPECT_EQ(describe("material.E"), "a number in (0, 1e+13] (Pa)");
  EXPECT_EQ(describe("numerics.h_over_dx"), "a number in [1, 2.5]");
  EXPECT_EQ(describe("numerics.sort_every"), "an integer in [1, 1000000]");
  EXPECT_EQ(describe("stages.geostatic.max_steps"), "an integer in [1, 1000000000]");
  EXPECT_EQ(describe("scene.wall"), "one of \"no-slip\", \"free-slip\"");
  EXPECT_EQ(describe("scene.type"), "one of \"trapdoor\"");
  EXPECT_EQ(describe("numerics.kernel_correction"), "true or false");
  EXPECT_EQ(describe("study.description"), "a string");
}

TEST(ParamsFormat, DescribeExpectedWithMissingBounds) {
  ParamSpec spec;
  spec.key = "x.y";
  spec.type = ParamType::Real;
  EXPECT_EQ(describe_expected(spec), "a number in (-inf, inf)");
  spec.max = Bound{1.0, false};
  spec.unit = "s";
  EXPECT_EQ(describe_expected(spec), "a number in (-inf, 1] (s)");
  spec.max.reset();
  spec.min = Bound{-0.25, true};
  EXPECT_EQ(describe_expected(spec), "a number in (-0.25, inf) (s)");
  spec.type = ParamType::Integer;
  spec.min = Bound{-3.0, false};
  EXPECT_EQ(describe_expected(spec), "an integer in [-3, inf)");
}

TEST(ParamsFormat, FormatValueWritesTomlThatReadsBackAsTheSameType) {
  EXPECT_EQ(format_value(ParamValue{0.004}), "0.004");
  EXPECT_EQ(format_value(ParamValue{30.0}), "30.0");
  EXPECT_EQ(format_value(ParamValue{-0.004}), "-0.004");
  EXPECT_EQ(format_value(ParamValue{0.6}), "0.6");
  EXPECT_EQ(format_value(ParamValue{1.0e7}), "1e+07");
  EXPECT_EQ(format_value(ParamValue{1.0e-6}), "1e-06");
  EXPECT_EQ(format_value(ParamValue{0.1 + 0.2}), "0.30000000000000004");
  EXPECT_EQ(format_value(ParamValue{std::numeric_limits<double>::infinity()}), "inf");
  EXPECT_EQ(format_value(ParamValue{-std::numeric_limits<double>::infinity()}), "-inf");
  EXPECT_EQ(format_value(ParamValue{std::nan("")}), "nan");
  EXPECT_EQ(format_value(ParamValue{std::int64_t{30}}), "30");
  EXPECT_EQ(format_value(ParamValue{std::int64_t{-7}}), "-7");
  EXPECT_EQ(format_value(ParamValue{std::string("no-slip")}), "\"no-slip\"");
  EXPECT_EQ(format_value(ParamValue{std::string("a \"b\" \\ c\n")}), "\"a \\\"b\\\" \\\\ c\\n\"");
  EXPECT_EQ(format_value(ParamValue{true}), "true");
  EXPECT_EQ(format_value(ParamValue{false}), "false");
}

TEST(ParamsOrigin, WhereNamesFileAndLineOrTheSource) {
  EXPECT_EQ((ParamOrigin{"quick.toml", 7}.where()), "quick.toml:7");
  EXPECT_EQ((ParamOrigin{"quick.toml", 0}.where()), "quick.toml");
  EXPECT_EQ((ParamOrigin{"--set", 0}.where()), "--set");
  EXPECT_EQ((ParamOrigin{"default", 0}.where()), "default");
}

TEST(ParamsSet, DefaultsFillUnsetParameters) {
  const ParamSet p;
  EXPECT_TRUE(p.has("scene.dx"));
  EXPECT_FALSE(p.is_set("scene.dx"));
  EXPECT_EQ(p.real("scene.dx"), 0.004);
  EXPECT_EQ(p.text("scene.wall"), "no-slip");
  EXPECT_EQ(p.text("study.description"), "");
  EXPECT_EQ(p.integer("numerics.sort_every"), 20);
  EXPECT_TRUE(p.boolean("numerics.kernel_correction"));
  EXPECT_EQ(p.origin("scene.dx").where(), "default");
}

TEST(ParamsSet, ExplicitValuesWinAndKeepTheirOrigin) {
  ParamSet p;
  p.set("scene.dx", 0.005, ParamOrigin{"a.toml", 3});
  p.set("scene.wall", std::string("free-slip"), ParamOrigin{"a.toml", 4});
  p.set("numerics.sort_every", std::int64_t{5}, ParamOrigin{"--set", 0});
  p.set("numerics.kernel_correction", false, ParamOrigin{"a.toml", 9});
  EXPECT_TRUE(p.is_set("scene.dx"));
  EXPECT_EQ(p.real("scene.dx"), 0.005);
  EXPECT_EQ(p.text("scene.wall"), "free-slip");
  EXPECT_EQ(p.integer("numerics.sort_every"), 5);
  EXPECT_FALSE(p.boolean("numerics.kernel_correction"));
  EXPECT_EQ(p.origin("scene.dx").where(), "a.toml:3");
  EXPECT_EQ(p.origin("numerics.sort_every").where(), "--set");

  p.set("scene.dx", 0.002, ParamOrigin{"--set", 0});  // a later value replaces the earlier
  EXPECT_EQ(p.real("scene.dx"), 0.002);
  EXPECT_EQ(p.origin("scene.dx").where(), "--set");
}

TEST(ParamsSet, AnIntegerStoredForARealReadsAsADouble) {
  ParamSet p;
  p.set("material.phi0", std::int64_t{30}, ParamOrigin{"a.toml", 1});
  EXPECT_EQ(p.real("material.phi0"), 30.0);
  const auto all = p.resolved();
  const auto it =
      std::find_if(all.begin(), all.end(), [](const auto& e) { return e.first == "material.phi0"; });
  ASSERT_NE(it, all.end());
  EXPECT_EQ(it->second, ParamValue{30.0});
}

TEST(ParamsSet, DerivedDefaultsHaveNoValueUntilSet) {
  ParamSet p;
  EXPECT_FALSE(p.has("stages.geostatic.K0"));
  try {
    p.real("stages.geostatic.K0");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "stages.geostatic.K0: no value and no default");
  }
  p.set("stages.geostatic.K0", 0.5, ParamOrigin{"a.toml", 2});
  EXPECT_TRUE(p.has("stages.geostatic.K0"));
  EXPECT_EQ(p.real("stages.geostatic.K0"), 0.5);
}

TEST(ParamsSet, MisuseIsALogicError) {
  ParamSet p;
  EXPECT_THROW(p.real("scene.dz"), std::logic_error);
  EXPECT_THROW(p.has("scene.dz"), std::logic_error);
  EXPECT_THROW(p.is_set("scene.dz"), std::logic_error);
  EXPECT_THROW(p.origin("scene.dz"), std::logic_error);
  EXPECT_THROW(p.integer("scene.dx"), std::logic_error);
  EXPECT_THROW(p.real("numerics.sort_every"), std::logic_error);
  EXPECT_THROW(p.text("scene.dx"), std::logic_error);
  EXPECT_THROW(p.boolean("scene.wall"), std::logic_error);
  EXPECT_THROW(p.set("scene.dz", 1.0, ParamOrigin{}), std::logic_error);
  EXPECT_THROW(p.set("scene.dx", std::string("x"), ParamOrigin{}), std::logic_error);
  EXPECT_THROW(p.set("numerics.sort_every", 2.0, ParamOrigin{}), std::logic_error);
}

TEST(ParamsSet, ResolvedListsEveryValueInDeclarationOrder) {
  ParamSet p;
  p.set("stages.geostatic.K0", 0.5, ParamOrigin{"a.toml", 2});
  p.set("scene.dx", 0.005, ParamOrigin{"a.toml", 3});
  const auto all = p.resolved();

  std::vector<std::string> expected;
  for (const ParamSpec& spec : declared_parameters()) {
    if (spec.fallback || spec.key == "stages.geostatic.K0") expected.push_back(spec.key);
  }
  std::vector<std::string> got;
  for (const auto& [key, value] : all) got.push_back(key);
  EXPECT_EQ(got, expected);
  EXPECT_EQ(std::find(got.begin(), got.end(), "study.name"), got.end());  // derived, unset

  for (const auto& [key, value] : all) {
    if (key == "scene.dx") {
      EXPECT_EQ(value, ParamValue{0.005});
    }
    if (key == "stages.geostatic.K0") {
      EXPECT_EQ(value, ParamValue{0.5});
    }
    if (key == "scene.L") {
      EXPECT_EQ(value, ParamValue{0.6});
    }
  }
}

TEST(ParamsListing, HasABlockForEveryKeyInOrder) {
  std::istringstream listing(format_parameter_listing());
  std::vector<std::string> headers;
  std::vector<std::string> descriptions;
  for (std::string line; std::getline(listing, line);) {
    if (line.rfind("    ", 0) == 0) {
      descriptions.push_back(line.substr(4));
    } else {
      headers.push_back(line.substr(0, line.find("  ")));
    }
  }
  std::vector<std::string> keys;
  std::vector<std::string> expected_descriptions;
  for (const ParamSpec& spec : declared_parameters()) {
    keys.push_back(spec.key);
    expected_descriptions.push_back(spec.description);
  }
  EXPECT_EQ(headers, keys);
  EXPECT_EQ(descriptions, expected_descriptions);
}

TEST(ParamsListing, HeaderLinesShowTypeUnitRangeAndDefault) {
  const std::string listing = format_parameter_listing();
  auto has_line = [&](const std::string& line) {
    return listing.rfind(line + "\n", 0) == 0 || listing.find("\n" + line + "\n") != std::string::npos;
  };
  EXPECT_TRUE(has_line("scene.dx  real, m, in (0, 1000], default 0.004"));
  EXPECT_TRUE(has_line("    initial particle spacing (square lattice); L, H and B must be multiples of it"));
  EXPECT_TRUE(has_line("scene.wall  choice of \"no-slip\", \"free-slip\", default \"no-slip\""));
  EXPECT_TRUE(has_line("material.nu  real, in [0, 0.5), default 0.3"));
  EXPECT_TRUE(has_line("material.phi0  real, degrees, in [0, 89], default 30.0"));
  EXPECT_TRUE(has_line("numerics.sort_every  integer, in [1, 1000000], default 20"));
  EXPECT_TRUE(has_line("numerics.threads  integer, in [0, 4096], default 0 (not physics)"));
  EXPECT_TRUE(has_line("numerics.kernel_correction  boolean, default true"));
  EXPECT_TRUE(has_line("stages.geostatic.K0  real, in [0, 10], default: nu/(1-nu), the elastic value"));
  EXPECT_TRUE(has_line("study.name  string, default: the study file's name without .toml (not physics)"));
  EXPECT_TRUE(has_line("study.description  string, default \"\" (not physics)"));
}

}  // namespace
}  // namespace caldera
