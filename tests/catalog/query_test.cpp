// The query language: typed comparisons, names by their last part, ambiguity and syntax errors
// with positions, and user text that never becomes SQL.

#include "catalog/query.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "catalog/catalog.hpp"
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
