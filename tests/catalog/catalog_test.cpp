// The catalogue: migrations, registering and claiming runs (cache hits, live and dead owners),
// recording results, and the wide view.

#include "catalog/catalog.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "core/error.hpp"

namespace caldera::catalog {
namespace {

namespace fs = std::filesystem;

class CatalogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / (std::string("caldera_catalog_") +
                                             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "c.db").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  static NewRun a_run(const std::string& id) {
    return {id,
            "study",
            "s.toml",
            "runs/" + id,
            {{"material.psi0", 30.0, "real"},
             {"numerics.threads", std::int64_t{2}, "integer"},
             {"material.model", std::string("drucker-prager"), "text"}}};
  }
  static Provenance me() {
    Provenance p;
    p.pid = getpid();
    p.threads = 2;
    return p;
  }
  fs::path dir_;
  std::string path_;
};

TEST_F(CatalogTest, MigratesAFreshFileToTheLatestSchema) {
  Catalog c(path_);
  EXPECT_EQ(c.schema_version(), static_cast<int>(migrations().size()));
  EXPECT_GE(migrations().size(), 2u);
  EXPECT_STREQ(migrations()[0].name, "001_initial.sql");
  Statement q = c.db().prepare("PRAGMA journal_mode");
  ASSERT_TRUE(q.step());
  EXPECT_EQ(q.text(0), "wal");
}

TEST_F(CatalogTest, TheLoadCurveKeepsTheViscousWorkAndAnUnknownOneAsNull) {
  Catalog c(path_);
  c.add_run(a_run("r1"));
  c.claim("r1", me(), 60);
  LoadRow known{.delta = 0.001, .fy = 5.0, .step = 10, .work_viscous = 0.25};
  LoadRow unknown{.delta = 0.002, .fy = 4.0, .step = 20};  // work_viscous NaN
  c.finish("r1", "", {}, {known, unknown});
  const std::vector<LoadRow> back = c.load_curve_of("r1");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].work_viscous, 0.25);
  EXPECT_TRUE(std::isnan(back[1].work_viscous));
  Statement q =
      c.db().prepare("SELECT count(*) FROM load_curve WHERE run_id = 'r1' AND work_viscous IS NULL");
  ASSERT_TRUE(q.step());
  EXPECT_EQ(q.integer(0), 1);
}

TEST_F(CatalogTest, ManyProcessesOpeningOneNewFileAtOnceAllSucceed) {
  // The first opening switches the new file to WAL and migrates it; processes that open it in
  // the same instant must wait for that, not fail with "database is locked". Each round starts
  // eight processes on a file that does not exist yet and releases them together.
  constexpr int kProcesses = 8;
  for (int round = 0; round < 10; ++round) {
    const std::string path = (dir_ / ("race" + std::to_string(round) + ".db")).string();
    int gate[2];
    ASSERT_EQ(pipe(gate), 0);
    std::vector<pid_t> children;
    for (int k = 0; k < kProcesses; ++k) {
      const pid_t pid = fork();
      ASSERT_GE(pid, 0);
      if (pid == 0) {
        close(gate[1]);
        char byte = 0;
        (void)!read(gate[0], &byte, 1);  // returns at EOF, when the parent closes its end
        try {
          Catalog c(path);
          _exit(c.schema_version() == static_cast<int>(migrations().size()) ? 0 : 2);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "round %d, process %d: %s\n", round, k, e.what());
          _exit(1);
        }
      }
      children.push_back(pid);
    }
    close(gate[0]);
    close(gate[1]);
    for (const pid_t pid : children) {
      int status = 0;
      ASSERT_EQ(waitpid(pid, &status, 0), pid);
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "round " << round;
    }
  }
}

TEST_F(CatalogTest, AnOlderCatalogueIsUpgradedInPlaceWithItsRowsKept) {
  {
    Database db(path_);  // a catalogue written by a build that knew only the first migration
    db.exec(migrations()[0].sql);
    db.exec("PRAGMA user_version = 1");
    db.exec(
        "INSERT INTO runs (id, study, study_file, run_dir, created_at, status) VALUES "
        "('old', 's', 's.toml', 'runs/old', '2026-01-01T00:00:00.000Z', 'done')");
    db.exec("INSERT INTO metrics (run_id, name, value) VALUES ('old', 'theta', 29.5)");
  }
  Catalog c(path_);
  EXPECT_EQ(c.schema_version(), static_cast<int>(migrations().size()));
  const auto row = c.find("old");
  ASSERT_TRUE(row.has_value());
  EXPECT_EQ(row->status, "done");
  ASSERT_EQ(c.metrics_of("old").size(), 1u);
  EXPECT_EQ(c.metrics_of("old")[0].value, 29.5);
  Statement q = c.db().prepare("SELECT slurm_job FROM runs WHERE id = 'old'");  // the new column
  ASSERT_TRUE(q.step());
  EXPECT_TRUE(q.is_null(0));
  // The run belongs to the study that catalogued it (version 7), and to a study that plans it now.
  EXPECT_EQ(c.studies_of("old"), (std::vector<std::string>{"s"}));
  EXPECT_FALSE(c.add_run({"old", "t", "t.toml", "runs/old", {}}));
  EXPECT_EQ(c.studies_of("old"), (std::vector<std::string>{"s", "t"}));
  EXPECT_EQ(c.find("old")->study, "s");
  // The views, rebuilt by the upgrade, name both studies (version 8).
  for (const char* sql :
       {"SELECT study, studies, theta FROM run_table WHERE id = 'old'",
        "SELECT study, studies, value FROM run_values WHERE run_id = 'old' AND name = 'theta'"}) {
    Statement v = c.db().prepare(sql);
    ASSERT_TRUE(v.step()) << sql;
    EXPECT_EQ(v.text(0), "s") << sql;
    EXPECT_EQ(v.text(1), "s,t") << sql;
    EXPECT_EQ(v.real(2), 29.5) << sql;
  }
}

TEST_F(CatalogTest, ARunPlannedByTwoStudiesIsEachStudysAndCataloguedOnce) {
  Catalog c(path_);
  NewRun first = a_run("shared");
  first.study = "first";
  NewRun second = a_run("shared");
  second.study = "second";
  EXPECT_TRUE(c.add_run(first));
  EXPECT_FALSE(c.add_run(second));
  EXPECT_FALSE(c.add_run(second));  // once a study
  EXPECT_EQ(c.studies_of("shared"), (std::vector<std::string>{"first", "second"}));
  for (const char* study : {"first", "second"}) {
    const auto rows = c.runs_of(study);
    ASSERT_EQ(rows.size(), 1u) << study;
    EXPECT_EQ(rows[0].id, "shared");
    EXPECT_EQ(rows[0].study, "first");  // the row itself is the first study's
  }
  Statement n = c.db().prepare("SELECT count(*) FROM parameters WHERE run_id = 'shared'");
  ASSERT_TRUE(n.step());
  EXPECT_EQ(n.integer(0), static_cast<std::int64_t>(first.parameters.size()));
  EXPECT_TRUE(c.runs_of("neither").empty());
  c.add_to_study("shared", "third");
  c.add_to_study("shared", "third");
  EXPECT_EQ(c.studies_of("shared"), (std::vector<std::string>{"first", "second", "third"}));
  // The views name every study; a study's runs are selected through study_runs.
  c.db().exec("INSERT INTO study_runs (study, run_id) VALUES ('a_study', 'shared')");  // sorts first
  for (const char* sql :
       {"SELECT studies FROM run_table WHERE id IN (SELECT run_id FROM study_runs WHERE study = 'third')",
        "SELECT DISTINCT studies FROM run_values WHERE run_id = 'shared'"}) {
    Statement v = c.db().prepare(sql);
    ASSERT_TRUE(v.step()) << sql;
    EXPECT_EQ(v.text(0), "a_study,first,second,third") << sql;
    EXPECT_FALSE(v.step()) << sql;
  }
  // A run inserted as an older caldera would, knowing nothing of study_runs, still has its study.
  c.db().exec(
      "INSERT INTO runs (id, study, study_file, run_dir, created_at) VALUES "
      "('older', 'old_study', 'o.toml', 'runs/older', '2026-01-01T00:00:00.000Z')");
  EXPECT_EQ(c.studies_of("older"), (std::vector<std::string>{"old_study"}));
  ASSERT_EQ(c.runs_of("old_study").size(), 1u);
}

TEST_F(CatalogTest, AReadOnlyCatalogueIsReadAndNeverWritten) {
  {
    Catalog c(path_);
    c.add_run(a_run("r1"));
  }
  const auto bytes = [&] {
    std::ifstream in(path_, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string before = bytes();
  {
    Catalog c(path_, Access::read_only);
    EXPECT_TRUE(c.read_only());
    ASSERT_TRUE(c.find("r1").has_value());
    EXPECT_EQ(c.studies_of("r1"), (std::vector<std::string>{"study"}));
    EXPECT_THROW(c.add_run(a_run("r2")), RunError);
    // Nothing is created beside it either: a -wal or -shm file of this process's would stop the
    // catalogue's owner writing it.
    EXPECT_FALSE(fs::exists(path_ + "-wal"));
    EXPECT_FALSE(fs::exists(path_ + "-shm"));
  }
  EXPECT_EQ(bytes(), before);
  EXPECT_FALSE(fs::exists(path_ + "-wal"));
  EXPECT_FALSE(fs::exists(path_ + "-shm"));
  // While a writer has it open, its write-ahead log is read too: a run it has just added shows.
  {
    Catalog writer(path_);
    writer.db().exec("PRAGMA wal_autocheckpoint = 0");
    writer.add_run(a_run("r3"));
    ASSERT_GT(fs::file_size(path_ + "-wal"), 0u);
    Catalog reader(path_, Access::read_only);
    EXPECT_TRUE(reader.find("r3").has_value());
  }
  // An older schema is read through a copy upgraded in memory (the test below).
}

TEST_F(CatalogTest, AReadOnlyCatalogueOfAnOlderSchemaIsReadUpgradedInMemoryAndLeftAsItWas) {
  // A catalogue as the build of schema 7 left it: its migrations only, and a run with a metric.
  {
    Database db(path_);
    for (std::size_t k = 0; k < 7; ++k) db.exec(migrations()[k].sql);
    db.exec("PRAGMA user_version = 7");
    db.exec(
        "INSERT INTO runs (id, study, study_file, run_dir, created_at, status) VALUES "
        "('old1', 'archive', 'a.toml', 'runs/old1', '2026-01-01T00:00:00.000Z', 'done')");
    db.exec(
        "INSERT INTO metrics (run_id, name, value, unit, position) VALUES ('old1', 'theta', 12.5, 'degrees', "
        "0)");
    db.exec("PRAGMA wal_checkpoint(TRUNCATE)");
  }
  ASSERT_GT(migrations().size(), 7u);
  const auto bytes = [&] {
    std::ifstream in(path_, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  ASSERT_FALSE(fs::exists(path_ + "-wal"));
  const std::string before = bytes();
  {
    Catalog c(path_, Access::read_only);
    EXPECT_EQ(c.schema_version(), static_cast<int>(migrations().size()));
    ASSERT_TRUE(c.find("old1").has_value());
    EXPECT_EQ(c.runs_of("archive").size(), 1u);
    // db/008_study_views.sql's views, which schema 7 lacks, answer.
    Statement v =
        c.db().prepare("SELECT studies, value FROM run_values WHERE run_id = 'old1' AND name = 'theta'");
    ASSERT_TRUE(v.step());
    EXPECT_EQ(v.text(0), "archive");
    EXPECT_EQ(v.real(1), 12.5);
    // The copy refuses writes, as the file would.
    EXPECT_THROW(c.add_run(a_run("new")), RunError);
    EXPECT_FALSE(c.find("new").has_value());
  }
  EXPECT_EQ(bytes(), before);
  EXPECT_FALSE(fs::exists(path_ + "-wal"));
  EXPECT_FALSE(fs::exists(path_ + "-shm"));
  Database db(path_, {}, Access::read_only);
  Statement version = db.prepare("PRAGMA user_version");
  ASSERT_TRUE(version.step());
  EXPECT_EQ(version.integer(0), 7);
}

TEST_F(CatalogTest, ARollbackJournalDatabaseIsReadWithLocksAndSeesAnotherWriter) {
  // Not in WAL mode (another tool's file, or a catalogue converted back): read with mode=ro,
  // which takes a shared lock per read, so that no read sees a write half done; it sees what
  // another connection commits, and creates no file beside the database.
  Database writer(path_);
  writer.exec("PRAGMA journal_mode = DELETE; CREATE TABLE t (x); INSERT INTO t VALUES (1)");
  Database reader(path_, nullptr, Access::read_only);
  const auto value = [&] {
    Statement q = reader.prepare("SELECT x FROM t");
    EXPECT_TRUE(q.step());
    return q.integer(0);
  };
  EXPECT_EQ(value(), 1);
  writer.exec("UPDATE t SET x = 2");
  EXPECT_EQ(value(), 2);
  for (const char* side : {"-wal", "-shm", "-journal"}) EXPECT_FALSE(fs::exists(path_ + side)) << side;
}

TEST_F(CatalogTest, ANewerCatalogueIsRefused) {
  {
    Database db(path_);
    db.exec("PRAGMA user_version = 999");
  }
  EXPECT_THROW(Catalog c(path_), RunError);
}

TEST_F(CatalogTest, RunsAreRegisteredOnceAndClaimedOnce) {
  Catalog c(path_);
  EXPECT_TRUE(c.add_run(a_run("r1")));
  EXPECT_FALSE(c.add_run(a_run("r1")));  // already catalogued: nothing changes
  EXPECT_EQ(c.find("r1")->status, "pending");
  EXPECT_EQ(c.claim("r1", me(), 60), Claim::claimed);
  EXPECT_EQ(c.find("r1")->status, "running");
  // This process is alive and its heartbeat fresh: nobody else may take the run.
  EXPECT_EQ(c.claim("r1", me(), 60), Claim::running_elsewhere);
  c.finish("r1", "runs/r1/results.h5", {{"F0", 176.5, "N/m"}, {"theta", 29.0, "degrees"}},
           {{0.001, 100.0, 0.1, 0.2, 0.3, 0.05, 10}, {0.002, 90.0, 0.1, 0.2, 0.3, 0.1, 20}});
  EXPECT_EQ(c.find("r1")->status, "done");
  EXPECT_EQ(c.claim("r1", me(), 60), Claim::done);  // a cache hit
  EXPECT_EQ(c.find("r1")->attempts, 1);
  const auto m = c.metrics_of("r1");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].name, "F0");  // in the order reported
  EXPECT_EQ(m[1].unit, "degrees");
  Statement q = c.db().prepare("SELECT count(*), max(fy) FROM load_curve WHERE run_id = 'r1'");
  ASSERT_TRUE(q.step());
  EXPECT_EQ(q.integer(0), 2);
  EXPECT_EQ(q.real(1), 100.0);
}

TEST_F(CatalogTest, AMetricWithoutAValueReadsBackAsNaNNotZero) {
  // SQLite keeps a NaN as NULL; a run whose velocity band has no points, say, must not read back
  // as an angle of 0 (a cache hit's report, `caldera show`, `caldera verify`).
  Catalog c(path_);
  c.add_run(a_run("r1"));
  ASSERT_EQ(c.claim("r1", me(), 60), Claim::claimed);
  c.finish("r1", "runs/r1/results.h5",
           {{"theta_velocity", std::nan(""), "degrees"}, {"theta", 0.0, "degrees"}}, {});
  const auto m = c.metrics_of("r1");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_TRUE(std::isnan(m[0].value)) << m[0].value;
  EXPECT_EQ(m[1].value, 0.0);
}

TEST_F(CatalogTest, ParametersKeepTheirTypes) {
  Catalog c(path_);
  c.add_run(a_run("r1"));
  Statement q = c.db().prepare(
      "SELECT typeof(value) FROM parameters WHERE run_id = 'r1' ORDER BY key");  // model, psi0, threads
  std::vector<std::string> types;
  while (q.step()) types.push_back(q.text(0));
  EXPECT_EQ(types, (std::vector<std::string>{"text", "real", "integer"}));
  Statement n = c.db().prepare(
      "SELECT count(*) FROM parameters WHERE key = 'material.psi0' AND value > 4");  // 30 > 4 numerically
  ASSERT_TRUE(n.step());
  EXPECT_EQ(n.integer(0), 1);
}

TEST_F(CatalogTest, ADeadOwnerOrAStaleHeartbeatLetsTheRunBeTakenOver) {
  Catalog c(path_);
  c.add_run(a_run("dead"));
  Provenance gone = me();
  gone.pid = 999999999;  // no such process on this host
  ASSERT_EQ(c.claim("dead", gone, 3600), Claim::claimed);
  EXPECT_EQ(c.claim("dead", me(), 3600), Claim::claimed);
  EXPECT_EQ(c.find("dead")->attempts, 2);

  c.add_run(a_run("stale"));
  Provenance elsewhere = me();
  elsewhere.host = "another-host";  // its pid cannot be checked from here
  ASSERT_EQ(c.claim("stale", elsewhere, 60), Claim::claimed);
  EXPECT_EQ(c.claim("stale", me(), 60), Claim::running_elsewhere);
  c.db().exec("UPDATE runs SET heartbeat_at = '2026-01-01T00:00:00.000Z' WHERE id = 'stale'");
  EXPECT_EQ(c.claim("stale", me(), 60), Claim::claimed);
}

TEST_F(CatalogTest, AFailedRunRecordsItsErrorAndCanRunAgain) {
  Catalog c(path_);
  c.add_run(a_run("f"));
  c.claim("f", me(), 60);
  c.stop("f", "failed", "step 12: particle 3 failed the 'speed' check");
  EXPECT_EQ(c.find("f")->status, "failed");
  EXPECT_EQ(c.find("f")->error, "step 12: particle 3 failed the 'speed' check");
  EXPECT_EQ(c.claim("f", me(), 60), Claim::claimed);
  EXPECT_EQ(c.find("f")->error, "");
}

TEST_F(CatalogTest, ARunFailedSinceTheGivenTimeIsNotTakenAgain) {
  Catalog c(path_);
  c.add_run(a_run("f"));
  c.claim("f", me(), 60);
  c.stop("f", "failed", "step 12: particle 3 failed the 'speed' check");
  c.db().exec("UPDATE runs SET ended_at = '2026-06-01T12:00:00.000Z' WHERE id = 'f'");
  EXPECT_EQ(c.claim("f", me(), 60, "2026-06-01T12:00:00.000Z"), Claim::failed_since);
  EXPECT_EQ(c.claim("f", me(), 60, "2026-06-01T11:59:59.999Z"), Claim::failed_since);
  EXPECT_EQ(c.find("f")->status, "failed");
  EXPECT_EQ(c.find("f")->attempts, 1);
  // Failed before that time: taken, as a failed run is on any rerun.
  EXPECT_EQ(c.claim("f", me(), 60, "2026-06-01T12:00:00.001Z"), Claim::claimed);
  EXPECT_EQ(c.find("f")->attempts, 2);
  // Only a failure counts: an interrupted run that stopped after the time is taken, and so is
  // a failed run with no end time on record.
  c.add_run(a_run("i"));
  c.claim("i", me(), 60);
  c.stop("i", "interrupted", "interrupted by SIGTERM");
  c.db().exec("UPDATE runs SET ended_at = '2026-06-01T13:00:00.000Z' WHERE id = 'i'");
  EXPECT_EQ(c.claim("i", me(), 60, "2026-06-01T12:00:00.000Z"), Claim::claimed);
  c.add_run(a_run("n"));
  c.claim("n", me(), 60);
  c.stop("n", "failed", "step 1: particle 0 failed the 'speed' check");
  c.db().exec("UPDATE runs SET ended_at = NULL WHERE id = 'n'");
  EXPECT_EQ(c.claim("n", me(), 60, "2026-06-01T12:00:00.000Z"), Claim::claimed);
}

TEST_F(CatalogTest, TheWideViewHasAColumnPerParameterAndMetric) {
  Catalog c(path_);
  c.add_run(a_run("r1"));
  c.claim("r1", me(), 60);
  c.finish("r1", "", {{"theta", 29.0, "degrees"}}, {});
  Statement q = c.db().prepare("SELECT id, \"material.psi0\", \"numerics.threads\", theta FROM run_table");
  ASSERT_TRUE(q.step());
  EXPECT_EQ(q.text(0), "r1");
  EXPECT_EQ(q.real(1), 30.0);
  EXPECT_EQ(q.integer(2), 2);
  EXPECT_EQ(q.real(3), 29.0);
}

}  // namespace
}  // namespace caldera::catalog
