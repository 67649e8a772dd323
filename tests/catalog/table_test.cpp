// Comparison tables: formulas, reference columns, failed runs left out, and the same bytes from
// the same catalogue.

#include "catalog/table.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "catalog/catalog.hpp"
#include "core/error.hpp"

namespace caldera::catalog {
namespace {

namespace fs = std::filesystem;

TEST(Formula, ArithmeticFunctionsAndNames) {
  const auto names = [](const std::string& n) -> double {
    if (n == "psi0") return 30.0;
    if (n == "H") return 0.2;
    throw InputError("unknown " + n);
  };
  EXPECT_DOUBLE_EQ(evaluate_formula("psi0", names), 30.0);
  EXPECT_DOUBLE_EQ(evaluate_formula("1 + 2 * 3 - 4 / 2", names), 5.0);
  EXPECT_DOUBLE_EQ(evaluate_formula("-2 ^ 2", names), -4.0);
  EXPECT_DOUBLE_EQ(evaluate_formula("2 ^ 3 ^ 2", names), 512.0);
  EXPECT_NEAR(evaluate_formula("tan(psi0 + 15)", names), 1.0, 1e-15);
  EXPECT_NEAR(evaluate_formula("(1 - exp(-2 * H)) / (2 * H)", names), (1 - std::exp(-0.4)) / 0.4, 1e-15);
  EXPECT_THROW(evaluate_formula("psi0 +", names), InputError);
  EXPECT_THROW(evaluate_formula("phi0", names), InputError);
  // Nesting is bounded: deep enough for any formula, and past it an error, not a stack overflow.
  const auto nested = [](int n) { return std::string(n, '(') + "psi0" + std::string(n, ')'); };
  EXPECT_DOUBLE_EQ(evaluate_formula(nested(64), names), 30.0);
  EXPECT_DOUBLE_EQ(evaluate_formula(std::string(64, '-') + "psi0", names), 30.0);
  for (const int n : {65, 70, 30000}) {
    try {
      evaluate_formula(nested(n), names);
      ADD_FAILURE() << n << " levels: no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(": nested more than 64 deep at column 66"), std::string::npos)
          << n << ": " << e.what();
    }
  }
  EXPECT_THROW(evaluate_formula(std::string(100000, '-') + "1", names), InputError);
}

TEST(TableSpec, RendersTheSameBytesAndLeavesFailedRunsOut) {
  const fs::path dir = fs::path(::testing::TempDir()) / "caldera_table_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    Catalog c((dir / "c.db").string());
    int k = 0;
    for (const double psi : {30.0, 0.0, 10.0}) {
      const std::string id = "r" + std::to_string(k++);
      c.add_run({id,
                 "s",
                 "s.toml",
                 "runs/" + id,
                 {{"material.psi0", psi, "real"}, {"material.phi0", 30.0, "real"}}});
      Provenance me;
      me.pid = getpid();
      c.claim(id, me, 60);
      if (psi == 10.0) {
        c.stop(id, "failed", "unstable");
      } else {
        c.finish(id, "", {{"theta", psi + 1.5, "degrees"}}, {});
      }
    }
  }
  std::ofstream(dir / "spec.toml") << R"([table]
title = "theta"
runs = "study = s"
rows = ["psi0"]
columns = ["theta"]
[[table.reference]]
name = "psi"
formula = "psi0"
compare = "theta"
)";
  const TableSpec spec = load_table_spec((dir / "spec.toml").string());
  Catalog c((dir / "c.db").string());
  const std::string md = render_table(c.db(), spec, "markdown", {});
  EXPECT_EQ(md, render_table(c.db(), spec, "markdown", {}));
  EXPECT_EQ(render_table(c.db(), spec, "csv", {}),
            "material.psi0,theta,psi,theta - (psi),run\n0.0,1.5,0,1.5,r1\n30.0,31.5,30,1.5,r0\n");
  EXPECT_NE(render_table(c.db(), spec, "latex", {}).find("\\begin{tabular}{rrrrr}"), std::string::npos);
  TableSpec all = spec;
  all.include_failed = true;
  EXPECT_NE(render_table(c.db(), all, "csv", {}).find("r2"), std::string::npos);
  fs::remove_all(dir);
}

/// Catalogues each (id, parameters) as a done run of study "s" with F0 = 1.
void add_done_runs(Catalog& c, const std::vector<std::pair<std::string, std::vector<ParameterRow>>>& runs) {
  for (const auto& [id, params] : runs) {
    c.add_run({id, "s", "s.toml", "runs/" + id, params});
    Provenance me;
    me.pid = getpid();
    c.claim(id, me, 60);
    c.finish(id, "", {{"F0", 1.0, "N/m"}}, {});
  }
}

TEST(TableSpec, RowsSortByTextParametersToo) {
  // Numbers by value, text by text, and a run that lacks the parameter last.
  const fs::path dir = fs::path(::testing::TempDir()) / "caldera_table_text_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    Catalog c((dir / "c.db").string());
    const std::vector<std::pair<std::string, std::vector<ParameterRow>>> runs = {
        {"a", {{"scene.symmetry", std::string("half"), "text"}, {"numerics.integrator", std::string("paper"), "text"}}},
        {"b", {{"scene.symmetry", std::string("full"), "text"}}},
        {"c", {{"scene.symmetry", std::string("full"), "text"}, {"numerics.integrator", std::string("symplectic"), "text"}}},
        {"d", {{"scene.symmetry", std::string("half"), "text"}, {"numerics.integrator", std::string("symplectic"), "text"}}},
    };
    add_done_runs(c, runs);
  }
  std::ofstream(dir / "spec.toml") << "[table]\ntitle = \"t\"\nrows = [\"numerics.integrator\", \"scene.symmetry\"]\n"
                                      "columns = [\"F0\"]\n";
  Catalog c((dir / "c.db").string());
  EXPECT_EQ(render_table(c.db(), load_table_spec((dir / "spec.toml").string()), "csv", {}),
            "numerics.integrator,scene.symmetry,F0,run\npaper,half,1,a\nsymplectic,full,1,c\nsymplectic,half,1,d\n"
            ",full,1,b\n");
  fs::remove_all(dir);
}

TEST(TableSpec, CountsPrintWholeAndRealsToFourFigures) {
  const fs::path dir = fs::path(::testing::TempDir()) / "caldera_table_count_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    Catalog c((dir / "c.db").string());
    c.add_run({"a", "s", "s.toml", "runs/a", {{"material.psi0", 30.0, "real"}}});
    Provenance me;
    me.pid = getpid();
    c.claim("a", me, 60);
    c.finish("a", "", {{"steps", 10110.0, ""}, {"theta", 31.23456, "degrees"}}, {});
  }
  std::ofstream(dir / "spec.toml")
      << "[table]\ntitle = \"t\"\nrows = [\"psi0\"]\ncolumns = [\"steps\", \"theta\"]\n";
  Catalog c((dir / "c.db").string());
  EXPECT_EQ(render_table(c.db(), load_table_spec((dir / "spec.toml").string()), "csv", {}),
            "material.psi0,steps,theta,run\n30.0,10110,31.23,a\n");
  fs::remove_all(dir);
}

TEST(TableSpec, TextWithCommasQuotesAndBarsStaysInItsCell) {
  const fs::path dir = fs::path(::testing::TempDir()) / "caldera_table_text_cells_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    Catalog c((dir / "c.db").string());
    add_done_runs(c, {{"a", {{"study.description", std::string("a, \"b\" | c"), "text"}}}});
  }
  std::ofstream(dir / "spec.toml")
      << "[table]\ntitle = \"t\"\nrows = [\"study.description\"]\ncolumns = [\"F0\"]\n";
  const TableSpec spec = load_table_spec((dir / "spec.toml").string());
  Catalog c((dir / "c.db").string());
  EXPECT_EQ(render_table(c.db(), spec, "csv", {}), "study.description,F0,run\n\"a, \"\"b\"\" | c\",1,a\n");
  EXPECT_EQ(
      render_table(c.db(), spec, "markdown", {}),
      "**t**\n\n| study.description | F0 | run |\n| ---: | ---: | ---: |\n| a, \"b\" \\| c | 1 | a |\n");
  // The same in the query's own formats.
  const Table t = select_runs(c.db(), "", {"description"}, {});
  EXPECT_EQ(format_table(t, "csv"), "id,study,status,study.description\na,s,done,\"a, \"\"b\"\" | c\"\n");
  EXPECT_NE(format_table(t, "markdown").find("| a  | s     | done   | a, \"b\" \\| c       |\n"),
            std::string::npos)
      << format_table(t, "markdown");
  // A reference formula takes numbers only: a text parameter is refused, not read as 0.
  std::ofstream(dir / "ref.toml")
      << "[table]\ntitle = \"t\"\nrows = [\"description\"]\ncolumns = [\"F0\"]\n[[table.reference]]\n"
         "name = \"d\"\nformula = \"description\"\ncompare = \"F0\"\n";
  try {
    render_table(c.db(), load_table_spec((dir / "ref.toml").string()), "csv", {});
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ref.toml: table.reference: formula name 'description' is "
                                         "study.description, a text parameter"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(TableSpec, ARunWithoutARowTakesTheDeclaredDefaultInRowsAndFormulas) {
  // "old" was catalogued before material.c existed; "new" holds it. The formula and the row
  // take old's c at its declared default, 2.
  const fs::path dir = fs::path(::testing::TempDir()) / "caldera_table_defaults";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    Catalog c((dir / "c.db").string());
    const std::vector<std::pair<std::string, std::vector<ParameterRow>>> runs = {
        {"old", {{"material.phi0", 30.0, "real"}}},
        {"new", {{"material.phi0", 40.0, "real"}, {"material.c", 5.0, "real"}}},
    };
    add_done_runs(c, runs);
  }
  std::ofstream(dir / "spec.toml")
      << "[table]\ntitle = \"t\"\nrows = [\"material.phi0\", \"material.c\"]\n"
         "columns = [\"F0\"]\n[[table.reference]]\nname = \"r\"\nformula = \"10 * c\"\n";
  Catalog c((dir / "c.db").string());
  Declared declared;
  declared.keys = {"material.c", "material.phi0"};
  declared.defaults = {{"material.c", 2.0}};
  const TableSpec spec = load_table_spec((dir / "spec.toml").string());
  EXPECT_EQ(render_table(c.db(), spec, "csv", declared),
            "material.phi0,material.c,F0,r,run\n30.0,2.0,1,20,old\n40.0,5.0,1,50,new\n");
  // Without the declaration the row is empty and the formula has nothing to take.
  EXPECT_EQ(render_table(c.db(), spec, "csv", {}),
            "material.phi0,material.c,F0,r,run\n30.0,,1,,old\n40.0,5.0,1,50,new\n");
  fs::remove_all(dir);
}

TEST(TableSpec, BadSpecsAreRefused) {
  const fs::path path = fs::path(::testing::TempDir()) / "caldera_bad_spec.toml";
  const auto error_of = [&](const std::string& text) {
    std::ofstream(path) << text;
    try {
      load_table_spec(path.string());
    } catch (const InputError& e) {
      return std::string(e.what()).substr(path.string().size());
    }
    return std::string("(no error)");
  };
  const std::string rows = "rows = [\"psi0\"]\n";
  EXPECT_EQ(error_of("[table]\ncolumns = [\"theta\"]\n"), ": table.rows: expected at least one parameter");
  // Every key is known and of its type: a misspelt or mistyped one is not dropped in silence.
  EXPECT_EQ(error_of("[table]\ntitel = \"x\"\n" + rows),
            ": table.titel: unknown key; expected title, runs, rows, columns, include_failed, reference");
  EXPECT_EQ(error_of("[foo]\n[table]\n" + rows), ": foo: unknown key; expected table");
  EXPECT_EQ(error_of("[table]\nruns = 5\n" + rows), ": table.runs: expected a query in quotes");
  EXPECT_EQ(error_of("[table]\ntitle = 5\n" + rows), ": table.title: expected a title in quotes");
  EXPECT_EQ(error_of("[table]\ninclude_failed = \"yes\"\n" + rows),
            ": table.include_failed: expected true or false");
  EXPECT_EQ(error_of("[table]\n" + rows +
                     "[[table.reference]]\nname = \"a\"\nformula = \"psi0\"\nunits = \"deg\"\n"),
            ": table.reference.units: unknown key; expected name, formula, compare");
  EXPECT_EQ(error_of("[table]\n" + rows + "[[table.reference]]\nname = \"a\"\nformula = 3\n"),
            ": table.reference.formula: expected a formula in quotes");
  EXPECT_EQ(error_of("[table]\n" + rows + "[[table.reference]]\nname = \"a\"\n"),
            ": table.reference: expected a name and a formula");
  EXPECT_EQ(error_of("[table]\ntitle = \"t\"\nruns = \"psi0 = 1\"\ninclude_failed = true\n" + rows +
                     "columns = [\"theta\"]\n[[table.reference]]\nname = \"a\"\nformula = \"psi0\"\n"
                     "compare = \"theta\"\n"),
            "(no error)");
  EXPECT_EQ(error_of(""), ": expected a [table] with its rows and columns");
  // A syntax error names the line, the column and the table it is in, as a study's does.
  EXPECT_EQ(
      error_of("[table]\n" + rows + "[[table.reference]]\nname = \"a\"\nname = \"b\"\n"),
      ":5:8: invalid TOML: Error while parsing key-value pair: cannot redefine existing string 'name' (in "
      "[table.reference])");
  EXPECT_EQ(error_of("title = \n[table]\n"),
            ":1:9: invalid TOML: Error while parsing key-value pair: expected value, saw '\\n'");
  fs::remove(path);
  for (const fs::path& wrong :
       {fs::path(::testing::TempDir()) / "caldera_no_such_spec.toml", fs::path(::testing::TempDir())}) {
    try {
      load_table_spec(wrong.string());
      ADD_FAILURE() << wrong << ": no error";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()),
                wrong.string() + (fs::is_directory(wrong) ? ": is a folder; expected a table spec (TOML)"
                                                          : ": no such table spec"));
    }
  }
}

TEST(TableSpec, AnUnknownNameIsReportedWithTheSpecAndItsKey) {
  const fs::path dir = fs::path(::testing::TempDir()) / "caldera_table_names";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    Catalog c((dir / "c.db").string());
    c.add_run({"a", "s", "s.toml", "runs/a", {{"material.phi0", 30.0, "real"}}});
    Provenance me;
    me.pid = getpid();
    c.claim("a", me, 60);
    c.finish("a", "", {{"theta", 1.0, "degrees"}}, {});
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"runs = \"phi9 = 1\"\nrows = [\"material.phi0\"]\ncolumns = [\"theta\"]\n",
       ": table.runs: query: at column 1: unknown name 'phi9'"},
      {"rows = [\"material.phi9\"]\ncolumns = [\"theta\"]\n", ": table.rows: unknown name 'material.phi9'"},
      {"rows = [\"material.phi0\"]\ncolumns = [\"theta9\"]\n", ": table.columns: unknown name 'theta9'"},
      // A reference is checked even when the query selects no run to evaluate it on.
      {"runs = \"study = none\"\nrows = [\"material.phi0\"]\ncolumns = [\"theta\"]\n"
       "[[table.reference]]\nname = \"r\"\nformula = \"tan(phi9)\"\n",
       ": table.reference.formula: formula: unknown name 'phi9'"},
      {"runs = \"study = none\"\nrows = [\"material.phi0\"]\ncolumns = [\"theta\"]\n"
       "[[table.reference]]\nname = \"r\"\nformula = \"2 * (phi0\"\n",
       ": table.reference.formula: formula '2 * (phi0': expected ')'"},
      {"runs = \"study = none\"\nrows = [\"material.phi0\"]\ncolumns = [\"theta\"]\n"
       "[[table.reference]]\nname = \"r\"\nformula = \"theta\"\n",
       ": table.reference.formula: formula: 'theta' is not a parameter"},
      {"runs = \"study = none\"\nrows = [\"material.phi0\"]\ncolumns = [\"theta\"]\n"
       "[[table.reference]]\nname = \"r\"\nformula = \"phi0\"\ncompare = \"phi0\"\n",
       ": table.reference.compare: 'phi0' is not one of table.columns"},
      // Each header once: a csv or json reader could not tell two of one name apart.
      {"rows = [\"material.phi0\"]\ncolumns = [\"theta\", \"theta\"]\n",
       ": table.columns: expected a name of its own, got 'theta', which table.columns names already"},
      {"rows = [\"material.phi0\"]\ncolumns = [\"theta\"]\n[[table.reference]]\nname = \"theta\"\n"
       "formula = \"phi0\"\ncompare = \"theta\"\n",
       ": table.reference.name: expected a name of its own, got 'theta', which table.columns names already"},
      {"rows = [\"material.phi0\"]\ncolumns = [\"theta\"]\n[[table.reference]]\nname = \"run\"\n"
       "formula = \"phi0\"\n",
       ": table.reference.name: expected a name of its own, got 'run', which the table's last column names "
       "already"},
  };
  Catalog c((dir / "c.db").string());
  for (const auto& [body, message] : cases) {
    const fs::path spec = dir / "spec.toml";
    std::ofstream(spec) << "[table]\ntitle = \"t\"\n" << body;
    try {
      render_table(c.db(), load_table_spec(spec.string()), "csv", {});
      ADD_FAILURE() << body << ": no error";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(spec.string() + message, 0), 0u) << e.what();
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace caldera::catalog
