// The query language: typed comparisons, names by their last part, ambiguity and syntax errors
// with positions, and user text that never becomes SQL.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "catalog/catalog.hpp"
#include "catalog/select.hpp"
#include "core/error.hpp"

namespace caldera::catalog {
namespace {

namespace fs = std::filesystem;

class QueryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("caldera_query_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    catalog_.emplace((dir_ / "c.db").string());
    // Six runs: psi0 in {0, 10, 30} x H in {0.1, 0.2}; theta = psi0 + 10 H; r5 failed.
    int k = 0;
    for (const double psi : {0.0, 10.0, 30.0}) {
      for (const double H : {0.1, 0.2}) {
        const std::string id = "r" + std::to_string(k++);
        catalog_->add_run({id,
                           k <= 2 ? "a" : "b",
                           "s.toml",
                           "runs/" + id,
                           {{"material.psi0", psi, "real"},
                            {"scene.H", H, "real"},
                            {"numerics.threads", std::int64_t{2}, "integer"},
                            {"material.model", std::string("drucker-prager"), "text"},
                            {"stages.geostatic.K0", 0.5, "real"}}});
        Provenance me;
        me.pid = getpid();
        catalog_->claim(id, me, 60);
        if (id == "r5") {
          catalog_->stop(id, "failed", "unstable");
        } else {
          catalog_->finish(id, "", {{"theta", psi + 10.0 * H, "degrees"}, {"geostatic.K0", 0.43, ""}}, {});
        }
      }
    }
  }
  void TearDown() override {
    catalog_.reset();
    fs::remove_all(dir_);
  }

  std::vector<std::string> ids(const std::string& expr) {
    const Table t = select_runs(catalog_->db(), expr, {}, {});
    std::vector<std::string> out;
    for (const auto& row : t.rows) out.push_back(std::get<std::string>(row[0]));
    return out;
  }
  std::string error_of(const std::string& expr) {
    try {
      ids(expr);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }

  fs::path dir_;
  std::optional<Catalog> catalog_;
};

using Ids = std::vector<std::string>;

TEST_F(QueryTest, NumbersCompareAsNumbers) {
  EXPECT_EQ(ids("psi0 = 30 and H = 0.2"), (Ids{"r5"}));
  EXPECT_EQ(ids("material.psi0 = 30.0"), (Ids{"r4", "r5"}));
  EXPECT_EQ(ids("psi0 > 5"), (Ids{"r2", "r3", "r4", "r5"}));  // 10 > 5, not "10" < "5"
  EXPECT_EQ(ids("psi0 <= 10 and H < 0.15"), (Ids{"r0", "r2"}));
  EXPECT_EQ(ids("psi0 != 10"), (Ids{"r0", "r1", "r4", "r5"}));
  EXPECT_EQ(ids("threads = 2 and theta >= 30"), (Ids{"r4"}));  // r5 failed: no theta
}

TEST_F(QueryTest, InNotOrParenthesesStatusAndStudy) {
  EXPECT_EQ(ids("psi0 in (0, 30) and H = 0.1"), (Ids{"r0", "r4"}));
  EXPECT_EQ(ids("not status = done"), (Ids{"r5"}));
  EXPECT_EQ(ids("status = failed or (psi0 = 0 and not H = 0.2)"), (Ids{"r0", "r5"}));
  EXPECT_EQ(ids("study = \"a\""), (Ids{"r0", "r1"}));
  EXPECT_EQ(ids("model = 'drucker-prager' and psi0 = 0"), (Ids{"r0", "r1"}));
  EXPECT_EQ(ids("model = drucker-prager and psi0 = 0"), (Ids{"r0", "r1"}));  // a bare word
  EXPECT_EQ(ids(""), (Ids{"r0", "r1", "r2", "r3", "r4", "r5"}));
}

// Run ids are hex digits: one that starts with digits ("5e676806..." reads as a number up to
// its 'c'), or is all digits, is still an id without quotes.
TEST_F(QueryTest, AnIdThatStartsWithDigitsNeedsNoQuotes) {
  // 1234e56789012345 reads as a number that overflows: as an id it is text all the same.
  for (const char* id : {"1bdb8309dd4b437e", "5e676806c30c25b1", "1234567890123456", "1234e56789012345"})
    catalog_->add_run({id, "d", "d.toml", std::string("runs/") + id, {}});
  EXPECT_EQ(ids("id = 1234e56789012345"), (Ids{"1234e56789012345"}));
  EXPECT_EQ(ids("id = 1bdb8309dd4b437e"), (Ids{"1bdb8309dd4b437e"}));
  EXPECT_EQ(ids("id = 5e676806c30c25b1"), (Ids{"5e676806c30c25b1"}));
  EXPECT_EQ(ids("id = 1234567890123456"), (Ids{"1234567890123456"}));
  EXPECT_EQ(ids("id in (5e676806c30c25b1, r2)"), (Ids{"r2", "5e676806c30c25b1"}));  // in catalogue order
  EXPECT_EQ(ids("id = '1bdb8309dd4b437e'"), (Ids{"1bdb8309dd4b437e"}));
  EXPECT_EQ(ids("psi0 = 3e1 and H = 0.1"), (Ids{"r4"}));  // an exponent is still a number
}

// An id's prefix selects the runs whose ids start with it, as `caldera show` takes one; the
// order comparisons keep to the whole text.
TEST_F(QueryTest, AnIdPrefixSelectsTheRunsItStarts) {
  for (const char* id : {"1bdb8309dd4b437e", "1bdc000000000000", "5e676806c30c25b1"})
    catalog_->add_run({id, "d", "d.toml", std::string("runs/") + id, {}});
  EXPECT_EQ(ids("id = 1bdb"), (Ids{"1bdb8309dd4b437e"}));
  EXPECT_EQ(ids("id = 1bd"), (Ids{"1bdb8309dd4b437e", "1bdc000000000000"}));
  EXPECT_EQ(ids("id = 5e67"), (Ids{"5e676806c30c25b1"}));  // reads as a number, taken as text
  EXPECT_EQ(ids("id in (1bdc, r3)"), (Ids{"r3", "1bdc000000000000"}));
  EXPECT_EQ(ids("id != 1bd and study = d"), (Ids{"5e676806c30c25b1"}));
  EXPECT_EQ(ids("not id = 1bd"), ids("id != 1bd"));
  EXPECT_EQ(ids("id = 1bdb8309dd4b437e0"), (Ids{}));  // longer than any id
  EXPECT_EQ(ids("id = ffff"), (Ids{}));
  EXPECT_EQ(ids("id < 1bdc and study = d"), (Ids{"1bdb8309dd4b437e"}));  // text order, no prefix
  EXPECT_THROW(ids("id = ''"), InputError);  // an empty prefix would select every run
}

TEST_F(QueryTest, AStudySelectsEveryRunItPlannedThoughAnotherStudyRanItFirst) {
  // Study c plans r1 (study a's) and r4 (study b's) again: the same physics, one run each.
  for (const char* id : {"r1", "r4"}) {
    EXPECT_FALSE(catalog_->add_run({id, "c", "c.toml", std::string("runs/") + id, {}}));
  }
  EXPECT_EQ(ids("study = c"), (Ids{"r1", "r4"}));
  EXPECT_EQ(ids("study = a"), (Ids{"r0", "r1"}));  // still a's
  EXPECT_EQ(ids("study != c"), (Ids{"r0", "r2", "r3", "r5"}));
  EXPECT_EQ(ids("not study = c"), ids("study != c"));
  EXPECT_EQ(ids("study in (c, nothing) and psi0 = 30"), (Ids{"r4"}));
  EXPECT_EQ(ids("study = a and study = c"), (Ids{"r1"}));
  EXPECT_EQ(ids("study = nothing"), (Ids{}));
  // The column shows the study that catalogued the run first.
  const Table t = select_runs(catalog_->db(), "study = c", {"study"}, {});
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(std::get<std::string>(t.rows[0][1]), "a");
  EXPECT_EQ(std::get<std::string>(t.rows[1][1]), "b");
}

TEST_F(QueryTest, TheMentionedNamesBecomeColumns) {
  const Table t = select_runs(catalog_->db(), "psi0 = 30 and theta > 0", {}, {});
  EXPECT_EQ(t.header, (std::vector<std::string>{"id", "study", "status", "material.psi0", "theta"}));
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(display(t.rows[0][3]), "30.0");
  EXPECT_EQ(display(t.rows[0][4]), "31.0");
  const Table c = select_runs(catalog_->db(), "", {"H", "threads"}, {});
  EXPECT_EQ(c.header.back(), "numerics.threads");
  EXPECT_EQ(display(c.rows[0].back()), "2");
  EXPECT_EQ(format_table(select_runs(catalog_->db(), "psi0 = 0 and H = 0.1", {}, {}), "csv"),
            "id,study,status,material.psi0,scene.H\nr0,a,done,0.0,0.1\n");
}

// JSON gives each parameter in its kind: a boolean as true or false, a list as an array.
TEST_F(QueryTest, JsonGivesBooleansAndListsTheirKind) {
  catalog_->add_run({"r7",
                     "e",
                     "e.toml",
                     "runs/r7",
                     {{"material.softening", std::int64_t{1}, "boolean"},
                      {"output.snapshots", std::string("[0.0025, 0.005]"), "list"},
                      {"numerics.threads", std::int64_t{2}, "integer"}}});
  const std::string json =
      format_table(select_runs(catalog_->db(), "study = e",
                               {"material.softening", "output.snapshots", "numerics.threads"}, {}),
                   "json");
  EXPECT_NE(json.find("\"material.softening\": true"), std::string::npos) << json;
  EXPECT_NE(json.find("\"output.snapshots\": [\n      0.0025,\n      0.005\n    ]"), std::string::npos)
      << json;
  EXPECT_NE(json.find("\"numerics.threads\": 2\n"), std::string::npos) << json;
  // Text formats keep the catalogue's text.
  EXPECT_NE(
      format_table(select_runs(catalog_->db(), "study = e", {"material.softening"}, {}), "csv").find(",1\n"),
      std::string::npos);
}

// A count metric (is_count_metric), kept as a REAL, comes back an integer; other metrics keep
// their real's '.', whole or not.
TEST_F(QueryTest, CountMetricsComeBackAsIntegers) {
  catalog_->add_run({"r8", "f", "f.toml", "runs/r8", {{"material.psi0", 5.0, "real"}}});
  Provenance me;
  me.pid = getpid();
  catalog_->claim("r8", me, 60);
  catalog_->finish("r8", "", {{"lowering.steps", 9430.0, ""}, {"wall_seconds", 12.0, "s"}}, {});
  const Table t = select_runs(catalog_->db(), "study = f", {"lowering.steps", "wall_seconds"}, {});
  EXPECT_EQ(format_table(t, "csv"), "id,study,status,lowering.steps,wall_seconds\nr8,f,done,9430,12.0\n");
  const std::string json = format_table(t, "json");
  EXPECT_NE(json.find("\"lowering.steps\": 9430,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"wall_seconds\": 12.0\n"), std::string::npos) << json;
  EXPECT_TRUE(is_count_metric("lowering.steps"));
  EXPECT_FALSE(is_count_metric("wall_seconds"));
}

TEST_F(QueryTest, ARunWithoutAParametersRowComparesAndShowsAsItsDeclaredDefault) {
  // r2-r6, catalogued before scene.jitter and scene.wall existed, have no rows for them; r0 and
  // r1 hold their values (r0 the defaults, r1 others). material.phir has a derived default: no
  // fallback.
  catalog_->add_run({"r6", "c", "s.toml", "runs/r6", {{"material.psi0", 10.0, "real"}}});
  for (const std::string id : {"r0", "r1"}) {
    catalog_->db().exec("INSERT INTO parameters (run_id, key, value, kind) VALUES ('" + id +
                        "', 'scene.jitter', " + (id == "r0" ? "0.0" : "0.1") + ", 'real'), ('" + id +
                        "', 'scene.wall', '" + (id == "r0" ? "no-slip" : "free-slip") + "', 'text')");
  }
  // r6 holds a NULL for scene.wall: a value, if none the catalogue writes, not a missing row.
  catalog_->db().exec(
      "INSERT INTO parameters (run_id, key, value, kind) VALUES ('r6', 'scene.wall', NULL, 'text')");
  catalog_->db().exec(
      "INSERT OR IGNORE INTO names (what, name) VALUES ('parameter', 'scene.jitter'), ('parameter', "
      "'scene.wall')");
  Declared declared;
  declared.keys = {"scene.jitter", "scene.wall", "material.phir", "material.psi0", "scene.H"};
  declared.defaults = {{"scene.jitter", 0.0}, {"scene.wall", std::string("no-slip")}};
  const auto select = [&](const std::string& expr) {
    std::vector<std::string> out;
    for (const auto& row : select_runs(catalog_->db(), expr, {}, declared).rows)
      out.push_back(std::get<std::string>(row[0]));
    return out;
  };
  // The default meets the comparison: every run without the row matches, r1 (0.1) does not.
  EXPECT_EQ(select("jitter = 0"), (Ids{"r0", "r2", "r3", "r4", "r5", "r6"}));
  EXPECT_EQ(select("jitter <= 0.05 and psi0 = 10"), (Ids{"r2", "r3", "r6"}));
  EXPECT_EQ(select("jitter in (0, 0.5)"), (Ids{"r0", "r2", "r3", "r4", "r5", "r6"}));
  EXPECT_EQ(select("wall = 'no-slip'"), (Ids{"r0", "r2", "r3", "r4", "r5"}));
  EXPECT_EQ(select("wall in (no-slip, x) and psi0 = 0"), (Ids{"r0"}));
  // A value of the other kind than the declared default's matches nothing: refused, by name.
  const auto refused = [&](const std::string& expr) {
    try {
      select(expr);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(refused("jitter < 'a'"),
            "query: scene.jitter is a number, not 'a' at column 1\n  jitter < 'a'\n  ^");
  EXPECT_EQ(refused("jitter in (0, nan)").rfind("query: scene.jitter is a number, not 'nan'", 0), 0u);
  EXPECT_EQ(
      refused("psi0 = 0 and wall = 3").rfind("query: scene.wall is a name, such as no-slip, not 3.0", 0), 0u);
  EXPECT_EQ(refused("phir = abc"), "(no error)");  // no plain default, so no kind to hold it to
  // A boolean is stored as 0 or 1: true for a real parameter or a metric is a mistake, not 1.
  EXPECT_EQ(refused("jitter = true"),
            "query: scene.jitter is a number, not the boolean true at column 1\n  jitter = true\n  ^");
  EXPECT_EQ(refused("theta in (1, false)").rfind("query: theta is a number, not the boolean false", 0), 0u);
  EXPECT_EQ(refused("theta > 1 or theta = abc").rfind("query: theta is a number, not 'abc' at column 14", 0),
            0u)
      << refused("theta > 1 or theta = abc");  // a metric is always one
  EXPECT_EQ(select("not jitter > 0"), (Ids{"r0", "r2", "r3", "r4", "r5", "r6"}));
  EXPECT_EQ(select("not jitter = 0"), (Ids{"r1"}));
  EXPECT_EQ(select("not (jitter = 0 and wall = no-slip)"), (Ids{"r1", "r6"}));
  // It does not: the stored rows alone decide.
  EXPECT_EQ(select("jitter > 0"), (Ids{"r1"}));
  EXPECT_EQ(select("jitter != 0"), (Ids{"r1"}));
  EXPECT_EQ(select("wall = free-slip"), (Ids{"r1"}));
  EXPECT_EQ(select("wall < 'n'"), (Ids{"r1"}));  // 'free-slip' < 'n' < 'no-slip'
  // No plain default: a run without the row matches no comparison, and shows empty.
  EXPECT_EQ(select("phir >= 0"), (Ids{}));
  // A shown column takes the default where the row is missing.
  const Table t =
      select_runs(catalog_->db(), "psi0 = 10 and H = 0.2", {"jitter", "wall", "phir", "H"}, declared);
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(format_table(t, "csv"),
            "id,study,status,scene.jitter,scene.wall,material.phir,scene.H\nr3,b,done,0.0,no-slip,,0.2\n");
  const Table old = select_runs(catalog_->db(), "study = c", {"jitter", "wall", "H"}, declared);
  EXPECT_EQ(format_table(old, "csv"),
            "id,study,status,scene.jitter,scene.wall,scene.H\nr6,c,pending,0.0,,\n");
  // Without declared defaults a missing row is just missing.
  EXPECT_EQ(ids("jitter = 0"), (Ids{"r0"}));
}

TEST_F(QueryTest, AmbiguousAndUnknownNamesAreRefused) {
  EXPECT_EQ(error_of("K0 = 0.5"),
            "query: at column 1: ambiguous name 'K0': it could be stages.geostatic.K0, geostatic.K0");
  EXPECT_EQ(error_of("psi0 = 0 and phi = 3"),
            "query: at column 14: unknown name 'phi' (not a parameter, metric, status, study or id)");
}

TEST_F(QueryTest, SyntaxErrorsPointAtTheirPosition) {
  EXPECT_EQ(error_of("psi0 = and H = 0.2"),
            "query: expected a value after '=' at column 8\n  psi0 = and H = 0.2\n         ^");
  EXPECT_EQ(error_of("psi0 30"),
            "query: expected = != < <= > >= or 'in' after 'psi0' at column 6\n  psi0 30\n       ^");
  EXPECT_EQ(error_of("(psi0 = 30"), "query: expected ')' at column 11\n  (psi0 = 30\n            ^");
  EXPECT_EQ(error_of("psi0 = 30 H = 1"),
            "query: expected 'and', 'or' or the end, got 'H' at column 11\n  psi0 = 30 H = 1\n            ^");
  // Numbers are decimal and finite: strtod's hexadecimal and overflow to infinity are refused.
  EXPECT_EQ(error_of("psi0 < 0x15"),
            "query: expected a finite decimal number at column 8\n  psi0 < 0x15\n         ^");
  EXPECT_EQ(error_of("psi0 < 1e999"),
            "query: expected a finite decimal number at column 8\n  psi0 < 1e999\n         ^");
}

TEST_F(QueryTest, LongAndDeepQueriesAreBoundedAndAStatusMustBeOneOfTheFive) {
  // A long chain stays flat in the SQL: 250 comparisons run; the 251st is refused by name.
  std::string chain = "psi0 = 30";
  for (int k = 1; k < 250; ++k) chain += " or psi0 = 30";
  EXPECT_EQ(ids(chain), (Ids{"r4", "r5"}));
  EXPECT_NE(
      error_of(chain + " or psi0 = 30").find("query: more than 250 comparisons; use 'in (...)' for a list"),
      std::string::npos);
  std::string both = "psi0 >= 0";
  for (int k = 1; k < 200; ++k) both += k % 2 ? " and H > 0" : " and psi0 < 100";
  EXPECT_EQ(ids(both).size(), 6u);
  // Parentheses and `not` nest 20 deep, in shapes whose SQL nests too (SQLite's own parser
  // overflows near 27 levels of these); deeper is an error, not a stack overflow.
  const auto nested = [](int n, const std::string& join) {
    std::string q = "psi0 = 30";
    for (int k = 0; k < n; ++k) q = "(H = 7 " + join + " " + q + ")";
    return q;
  };
  EXPECT_EQ(ids(nested(20, "or")), (Ids{"r4", "r5"}));
  EXPECT_EQ(ids(nested(10, "or not")), (Ids{"r4", "r5"}));  // ten parentheses and ten nots: 20
  for (const int n : {21, 20000}) {
    EXPECT_NE(error_of(nested(n, "or")).find("query: parentheses and 'not' nested more than 20 deep"),
              std::string::npos)
        << n;
  }
  const auto bare = [](int n) { return std::string(n, '(') + "psi0 = 30" + std::string(n, ')'); };
  EXPECT_NE(error_of(bare(20000)).find("nested more than 20 deep at column 21"), std::string::npos);
  std::string nots;
  for (int k = 0; k < 20; ++k) nots += "not ";
  EXPECT_EQ(ids(nots + "psi0 = 30"), (Ids{"r4", "r5"}));  // an even number of them
  EXPECT_NE(error_of("not " + nots + "psi0 = 30").find("nested more than 20 deep"), std::string::npos);
  // A misspelt status would match no run in silence.
  EXPECT_EQ(error_of("status = donee"),
            "query: status is pending, running, interrupted, failed or done, not 'donee' at column 1\n"
            "  status = donee\n  ^");
  EXPECT_NE(error_of("status < 3").find("status compares with =, != or 'in', not '<'"), std::string::npos);
  EXPECT_NE(error_of("status in (done, 3)").find("not '3'"), std::string::npos);
  EXPECT_EQ(ids("status in (failed, pending)"), (Ids{"r5"}));
  EXPECT_EQ(ids("status != done"), (Ids{"r5"}));
}

TEST_F(QueryTest, AnInjectionAttemptIsJustAnErrorAndTheCatalogueIsIntact) {
  EXPECT_EQ(error_of("psi0 = 1; DROP TABLE runs"),
            "query: unexpected character ';' at column 9\n  psi0 = 1; DROP TABLE runs\n          ^");
  // Quotes inside a string are data: this matches no run and changes nothing.
  EXPECT_EQ(ids("study = \"a'; DROP TABLE runs; --\""), Ids{});
  EXPECT_EQ(ids("model = 'x\" OR 1=1 --'"), Ids{});
  EXPECT_EQ(ids("").size(), 6u);
}

}  // namespace
}  // namespace caldera::catalog
