// End-to-end tests of the `caldera` command: the real binary runs as a child process, with its
// working directory set to a fresh temporary folder and stdout and stderr captured separately.

#include "support/cli.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <omp.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "catalog/catalog.hpp"
#include "catalog/select.hpp"
#include "catalog/sqlite.hpp"
#include "core/params.hpp"
#include "io/checkpoint.hpp"
#include "io/hdf5.hpp"
#include "io/results.hpp"
#include "study/run_directory.hpp"
#include "support/h5_datasets.hpp"

namespace caldera {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* const kSee = "; see 'caldera params' for the declared keys";
// The small box most of the studies below run: 20 x 10 particles, seconds per run.
const char* const kSmallBox = "[scene]\nL = 0.1\nH = 0.05\nB = 0.04\ndx = 0.005\n";
using testing::CliTest;
using testing::listing;
using testing::Outcome;
using testing::slurp;

// --- bad input: exit 2, the message on stderr, nothing else -----------------------------------

class CliBadInputTest : public CliTest {};

TEST_F(CliBadInputTest, UnknownKey) {
  write("[scene]\nL = 0.6\ndz = 0.004\n");
  expect_refused({}, path_ + ":3: unknown key 'scene.dz'" + kSee + " (did you mean 'scene.dx'?)");
}

TEST_F(CliBadInputTest, UnknownKeyWithARelativePath) {
  // The child runs in dir_, so a bare file name is found there and quoted as typed.
  write("[material]\nmu = 0.3\n");
  expect_refused(
      {}, std::string("study.toml:2: unknown key 'material.mu'") + kSee + " (did you mean 'material.nu'?)",
      "study.toml");
}

TEST_F(CliBadInputTest, WrongType) {
  write("[scene]\ndx = \"tall\"\n");
  expect_refused({}, path_ +
                         ":2: scene.dx: expected a number in (0, 1000] (m), got the string "
                         "\"tall\"");
}

TEST_F(CliBadInputTest, ValueOutOfRange) {
  write("[material]\nnu = 0.6\n");
  expect_refused({}, path_ + ":2: material.nu: expected a number in [0, 0.5), got 0.6");
}

TEST_F(CliBadInputTest, DilatancyAboveFriction) {
  write("[material]\nphi0 = 30\npsi0 = 40\n");
  expect_refused({}, path_ +
                         ":3: material.psi0: expected psi0 <= phi0 = 30.0 degrees (a dilatancy "
                         "angle above the friction angle makes the plastic work negative), got "
                         "40.0");
}

TEST_F(CliBadInputTest, WallRepulsionTooStiffForTheTimeStep) {
  write("[numerics]\ncfl = 1.0\nwall_repulsion = 1.0\n");
  expect_refused({}, path_ +
                         ":3: numerics.wall_repulsion: expected at most 0.884868 with this scene's time step "
                         "(8.04984e-05 s; a stiffer repulsion would make the explicit step unstable), got 1.0");
}

TEST_F(CliBadInputTest, HeightNotAMultipleOfDx) {
  write("[scene]\ndx = 0.004\nH = 0.201\n");
  expect_refused({}, path_ + ":3: scene.H: expected a multiple of scene.dx = 0.004 m, got 0.201 (50.25 dx)");
}

TEST_F(CliBadInputTest, TrapdoorWidthNotAMultipleOfDx) {
  write("[scene]\nB = 0.203\n");
  expect_refused({}, path_ + ":2: scene.B: expected a multiple of scene.dx = 0.004 m, got 0.203 (50.75 dx)");
}

TEST_F(CliBadInputTest, TrapdoorNotNarrowerThanTheBox) {
  write("[scene]\nB = 0.8\n");
  expect_refused({}, path_ + ":2: scene.B: expected less than scene.L = 0.6 m, got 0.8");
  write("[scene]\nL = 0.3\nB = 0.3\n");
  expect_refused({}, path_ + ":3: scene.B: expected less than scene.L = 0.3 m, got 0.3");
}

TEST_F(CliBadInputTest, ASpacingThatGivesMoreParticlesThanTheBoundIsRefused) {
  write("[scene]\ndx = 1e-6\n");
  expect_refused({},
                 path_ +
                     ":2: scene.dx: expected a box of at most 1e+08 particles, got about 1.20003e+11 from "
                     "scene.dx = 1e-06 m, scene.L = 0.6 m, scene.H = 0.2 m and scene.wall_above = 0.0 m");
  write("[scene]\ndx = 1e-300\n");  // before the multiples, whose ratios overflow
  EXPECT_EQ(run({"run", path_}).status, 2);
  // The count is the box's: a wall raised too high on the command line is named, not dx.
  write("[scene]\ndx = 0.004\n");
  expect_refused(
      {"--set", "scene.wall_above=100000"},
      "--set scene.wall_above=100000: scene.wall_above: expected a box of at most 1e+08 particles, got "
      "about 1.50008e+08 from scene.dx = 0.004 m, scene.L = 0.6 m, scene.H = 0.2 m and "
      "scene.wall_above = 1e+05 m");
}

// Text goes into the catalogue and its JSON, which hold UTF-8 only: bytes that are not are refused
// before anything runs, rather than failing a finished run's report and every JSON query after.
TEST_F(CliBadInputTest, TextAndPathsThatAreNotUtf8AreRefused) {
  write("[scene]\ndx = 0.004\n");
  const std::string bad =
      "ab\xff"
      "cd";
  expect_refused({"--set", "study.description=" + bad},
                 "--set study.description=" + bad +
                     ": study.description: expected text in UTF-8; the value holds "
                     "bytes that are not");
  expect_refused(
      {"--set", "study.name=" + bad},
      "--set study.name=" + bad + ": study.name: expected text in UTF-8; the value holds bytes that are not");
  expect_refused({"--output", bad},
                 "--output " + bad + ": expected a path in UTF-8 (the catalogue and its JSON record it)");
  // A study file whose name is not UTF-8 would name the study by it.
  const fs::path named = dir_ / (bad + ".toml");
  fs::copy_file(path_, named);
  const Outcome o = run({"run", named.string()});
  EXPECT_EQ(o.status, 2);
  EXPECT_EQ(o.err, "caldera: error: " + named.string() +
                       ": expected a study file whose path is UTF-8 (it is recorded in the catalogue)\n");
  EXPECT_FALSE(fs::exists(dir_ / "caldera.db"));
}

// The folder the results go to is checked before the catalogue is written: a path through a
// file, or a folder that cannot be written, is bad input, and no catalogue row is made.
TEST_F(CliBadInputTest, AnOutputFolderThatCannotBeMadeIsRefusedBeforeTheCatalogue) {
  write("[scene]\ndx = 0.004\n");
  std::ofstream(dir_ / "afile") << "x";
  const Outcome o = run({"run", path_, "--output", "afile/sub"});
  EXPECT_EQ(o.status, 2);
  EXPECT_EQ(o.err,
            "caldera: error: --output afile/sub: afile is a file; expected a folder (or a path of folders "
            "to make) for the results\n");
  EXPECT_FALSE(fs::exists(dir_ / "caldera.db"));
  EXPECT_EQ(listing(dir_), (std::vector<fs::path>{dir_ / "afile", path_}));
}

// A FIFO as the catalogue would block its open for ever (and a stop signal with it).
TEST_F(CliBadInputTest, ACatalogueThatIsNotARegularFileIsRefused) {
  write("[scene]\ndx = 0.004\n");
  ASSERT_EQ(mkfifo((dir_ / "fifo.db").c_str(), 0644), 0);
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"run", path_, "--catalog", "fifo.db"},
        std::vector<std::string>{"run", path_, "--catalog", "fifo.db", "--dry-run"},
        std::vector<std::string>{"query", "--catalog", "fifo.db"}}) {
    const Outcome o = run(args);
    EXPECT_EQ(o.status, 2) << args.front();
    EXPECT_EQ(o.err,
              "caldera: error: fifo.db: is not a regular file (a FIFO, a device or a socket); --catalog "
              "expects the catalogue's file\n")
        << args.front();
  }
}

TEST_F(CliBadInputTest, AThetaFitThroughMoreParticlesThanASideHoldsIsRefused) {
  write("[scene]\ndx = 0.004\n");  // 0.6 m by 0.2 m: 150 by 50 particles, 3750 a side
  expect_refused(
      {"--set", "analysis.theta_count=3751"},
      "--set analysis.theta_count=3751: analysis.theta_count: expected at most the 3750 soil particles "
      "on one side of the centre line, got 3751");
}

TEST_F(CliBadInputTest, AMistypedCommandIsNamedWithTheCommandsThereAre) {
  const Outcome o = run({"rn", "study.toml"});
  EXPECT_EQ(o.status, 2);
  EXPECT_EQ(o.err.rfind("caldera: error: 'rn': no such command; the commands are params, query, ", 0), 0u)
      << o.err;
  EXPECT_NE(o.err.find(" run, resume, "), std::string::npos) << o.err;
  // A folder given to measure: its results.h5, or what is missing.
  fs::create_directories(dir_ / "empty");
  const Outcome m = run({"measure", "empty"});
  EXPECT_EQ(m.status, 2);
  EXPECT_EQ(
      m.err,
      "caldera: error: empty: is a folder without a results.h5; expected a results.h5, a run's folder or a "
      "run id\n");
}

TEST_F(CliBadInputTest, ABoxWithoutSoilFarFromItsWallsForTheGeostaticCheckIsRefused) {
  write("[scene]\nL = 0.3\nH = 0.02\nB = 0.1\ndx = 0.01\n");
  expect_refused({}, path_ +
                         ":3: scene.H: expected at least 0.07 m (the geostatic check needs soil farther than "
                         "2h = 0.03 m from the base and the surface), got 0.02");
  write("[scene]\nL = 0.06\nH = 0.1\nB = 0.02\ndx = 0.01\n");
  expect_refused({}, path_ +
                         ":2: scene.L: expected at least 0.07 m (the geostatic check needs soil farther than "
                         "2h = 0.03 m from both side walls), got 0.06");
  // A start off the lattice needs its jitter to spare: with h = 1.7 dx the row at 3.5 dx is
  // 0.1 dx past 2h, and a jitter of 0.2 dx could take it inside.
  write("[scene]\nL = 0.3\nH = 0.07\nB = 0.1\ndx = 0.01\njitter = 0.2\n[numerics]\nh_over_dx = 1.7\n");
  expect_refused(
      {}, path_ +
              ":3: scene.H: expected at least 0.09 m (the geostatic check needs soil farther than "
              "2h = 0.034 m, and the start's jitter 0.002 m more, from the base and the surface), got 0.07");
  // The least boxes that pass run their geostatic stage to the end, the tie 2h = 2.5 dx
  // (h = 1.25 dx, H = 6 dx) included: the check takes the sites in the stage's own arithmetic.
  for (const char* box : {"L = 0.3\nH = 0.07\nB = 0.1\ndx = 0.01\n",
                          "L = 0.3\nH = 0.06\nB = 0.1\ndx = 0.01\n[numerics]\nh_over_dx = 1.25\n"}) {
    write(std::string("[scene]\n") + box + "[stages.lowering]\nenabled = false\n");
    const Outcome o = run({"run", path_, "--catalog", "none", "--output", "none", "--no-progress"});
    EXPECT_EQ(o.status, 0) << box << o.err;
  }
}

TEST_F(CliBadInputTest, ARampLongerThanTheLoweringIsRefused) {
  write("[stages.lowering]\nspeed = 0.05\ndelta_max = 0.002\n");
  expect_refused({}, path_ +
                         ":3: stages.lowering.delta_max: expected at least the ramp the speed needs, "
                         "0.00200152 m (pi V^2 / (0.4 g) at stages.lowering.speed = 0.05 m/s; the analysis "
                         "reads the load after it), got 0.002; lower the speed or set stages.lowering.ramp");
  write("[stages.lowering]\nramp = 0.01\ndelta_max = 0.005\n");
  expect_refused({},
                 path_ +
                     ":2: stages.lowering.ramp: expected at most stages.lowering.delta_max = 0.005 m (the "
                     "analysis reads the load after the ramp), got 0.01");
  // Without the lowering, nothing of it is checked; a ramp as long as the lowering is allowed.
  for (const char* lowering :
       {"enabled = false\nramp = 0.01\ndelta_max = 0.005\n", "ramp = 0.005\ndelta_max = 0.005\n"}) {
    write(std::string("[stages.lowering]\n") + lowering);
    EXPECT_EQ(run({"run", path_, "--dry-run", "--catalog", "none"}).status, 0) << lowering;
  }
}

TEST_F(CliBadInputTest, ALoadCurveOfMoreThanAMillionSamplesIsRefused) {
  // Before, a record_every of 1e-300 hung the run at its first sample, deaf to signals.
  write("[stages.lowering]\ndelta_max = 0.01\nrecord_every = 1e-300\n");
  expect_refused({}, path_ +
                         ":3: stages.lowering.record_every: expected at least stages.lowering.delta_max / "
                         "1e+06 = 1e-08 m (at most a million samples of the load curve), got 1e-300");
  write("[stages.lowering]\ndelta_max = 0.01\nrecord_every = 1e-8\n");
  EXPECT_EQ(run({"run", path_, "--dry-run", "--catalog", "none"}).status, 0);
}

TEST_F(CliBadInputTest, ASweepOfMoreThanAHundredThousandRunsIsRefusedBeforeItIsExpanded) {
  // Before, ten million points took the machine's memory; now the product is counted first.
  std::string sweep = "[sweep]\n";
  for (const char* key : {"material.E", "material.nu", "material.c", "numerics.alpha_visc", "numerics.cfl",
                          "material.psi0", "scene.g"}) {
    sweep += std::string(key) + " = [";
    for (int k = 1; k <= 10; ++k)
      sweep += (k > 1 ? ", " : "") + std::to_string(k * 0.01 + (key[0] == 'm' ? 0.2 : 0.0));
    sweep += "]\n";
  }
  write(sweep);
  expect_refused({"--dry-run"},
                 path_ +
                     ":2: sweep: expected at most 100000 runs, got 10 x 10 x 10 x 10 x 10 x 10 x "
                     "10 = 10000000; split the study, or sweep fewer values");
}

TEST_F(CliBadInputTest, AStudyNameThatCannotNameAFolderOrAJobIsRefusedBySubmit) {
  // The name is a line of the reports: no control characters anywhere.
  write("[study]\nname = \"x\\necho injected\"\n");
  expect_refused({"--dry-run"},
                 path_ +
                     ":2: study.name: expected a name without control characters (it is a line of "
                     "the reports), got \"x\\necho injected\"");
  // `caldera submit` names slurm/<name>-<time>/ and the jobs by it, and sbatch expands '%' in
  // the log paths; `caldera run` puts the name in no path and takes these.
  for (const char* name : {"a/b", "../escape", ".hidden", "two words", "qs%j", "it's", "run#2"}) {
    write(std::string(kSmallBox) + "[study]\nname = \"" + name + "\"\n[stages.lowering]\nenabled = false\n");
    const Outcome o = run({"submit", path_, "--dry-run", "--catalog", "none"});
    EXPECT_EQ(o.status, 2) << name;
    EXPECT_NE(
        o.err.find(path_ + ":7: study.name: expected a name without spaces, quotes, '/', '\\', '%' or '#' "),
        std::string::npos)
        << o.err;
    EXPECT_EQ(run({"run", path_, "--dry-run", "--catalog", "none"}).status, 0) << name;
  }
  write(std::string(kSmallBox) + "[study]\nname = \"paper_box-2.v1\"\n[stages.lowering]\nenabled = false\n");
  EXPECT_EQ(run({"submit", path_, "--dry-run", "--catalog", "none"}).status, 0);
  // A prologue's shell line may hold a tab.
  const Outcome tab =
      run({"submit", path_, "--dry-run", "--catalog", "none", "--prologue", "source env.sh\t# here"});
  EXPECT_EQ(tab.status, 0) << tab.err;
}

TEST_F(CliBadInputTest, AParameterWrittenTwiceAsAQuotedKeyAndUnderItsTableIsRefused) {
  // TOML takes "material.nu" at the top and nu under [material] as two keys; before, the study
  // kept one of them without a word.
  write("\"material.nu\" = 0.2\n[material]\nnu = 0.3\n");
  expect_refused(
      {"--dry-run"},
      path_ + ":3: material.nu: expected each parameter once, got it again (first at " + path_ + ":1)");
}

TEST_F(CliBadInputTest, SubmitRefusesFlagsThatWouldBreakTheBatchScriptAndPathsRunRefuses) {
  write(std::string(kSmallBox) + "[stages.lowering]\nenabled = false\n");
  const auto refused = [&](const std::vector<std::string>& extra, const std::string& message) {
    std::vector<std::string> args = {"submit", path_, "--dry-run"};
    args.insert(args.end(), extra.begin(), extra.end());
    const Outcome o = run(args);
    EXPECT_EQ(o.status, 2) << extra[0];
    EXPECT_EQ(o.err, "caldera: error: " + message + "\n");
    EXPECT_EQ(o.out, "");
  };
  refused({"--mem", "4G\nrm -rf /tmp/x"},
          "--mem: expected one line without control characters, got '4G\nrm -rf /tmp/x'");
  refused({"--mem", "lots"},
          "--mem: expected a size as sbatch --mem takes it (a whole number, optionally with K, M, G or T, "
          "such as "
          "4G), got 'lots'");
  refused({"--slurm-option", "--partition=a\necho pwned"},
          "--slurm-option: expected one line without control characters, got '--partition=a\necho pwned'");
  refused({"--slurm-option", "partition=a"},
          "--slurm-option: expected an sbatch option such as --partition=long, got 'partition=a'");
  refused({"--prologue", "module load x\nrm -rf ~"},
          "--prologue: expected one line without control characters, got 'module load x\nrm -rf ~'");
  // A dry run checks the catalogue's and the output's paths as a real submit does.
  fs::create_directory(dir_ / "folder");
  refused({"--catalog", (dir_ / "folder").string()},
          (dir_ / "folder").string() + ": is a folder; --catalog expects the catalogue's file (such as " +
              (dir_ / "folder" / "caldera.db").string() + ")");
  refused({"--catalog", (dir_ / "no" / "c.db").string()}, (dir_ / "no" / "c.db").string() + ": the folder " +
                                                              (dir_ / "no").string() +
                                                              " does not exist; create it first");
  refused({"--output", path_},
          "--output " + path_ + ": is a file; expected a folder for the run directories");
  const Outcome fine =
      run({"submit", path_, "--dry-run", "--mem", "4G", "--slurm-option", "--partition=long"});
  EXPECT_EQ(fine.status, 0) << fine.err;
  EXPECT_NE(fine.out.find("#SBATCH --mem=4G\n"), std::string::npos) << fine.out;
}

TEST_F(CliBadInputTest, ALoweringOfMoreThanTenBillionStepsAndASnapshotTwiceAreRefused) {
  write("[stages.lowering]\nspeed = 1e-300\ndelta_max = 0.01\n");
  const Outcome slow = run({"run", path_, "--dry-run", "--catalog", "none"});
  EXPECT_EQ(slow.status, 2);
  EXPECT_NE(
      slow.err.find(path_ + ":2: stages.lowering.speed: expected a lowering of at most 1e10 steps, got "),
      std::string::npos)
      << slow.err;
  EXPECT_NE(slow.err.find("at stages.lowering.speed = 1e-300 m/s, a step of "), std::string::npos)
      << slow.err;
  write("[stages.lowering]\ndelta_max = 0.01\n[output]\nsnapshots = [0.002, 0.001, 0.002]\n");
  expect_refused({"--dry-run"},
                 path_ + ":4: output.snapshots: expected each displacement once, got 0.002 m twice");
}

TEST_F(CliBadInputTest, NoGravityAndAVanishingDensityAreOutOfRange) {
  write("[scene]\ng = 0.0\n");
  expect_refused({}, path_ + ":2: scene.g: expected a number in (0, 100] (m/s^2), got 0.0");
  write("[material]\nrho = 1e-300\n");
  expect_refused({}, path_ + ":2: material.rho: expected a number in [1, 100000] (kg/m^3), got 1e-300");
}

TEST_F(CliBadInputTest, TwoSweepPointsThatAreOneRunAreRefused) {
  write("[scene]\ndx = 0.01\n[sweep]\nstudy.name = [\"a\", \"b\"]\n");
  const Outcome o = run({"run", path_, "--catalog", "c.db"});
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(
      o.err.find(path_ +
                 ":4: sweep: the points (study.name = \"a\") and (study.name = \"b\") are the same run "),
      std::string::npos)
      << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "c.db"));
  // The line is the axis's on which the two points lie apart.
  write("[scene]\ndx = 0.01\n[sweep]\nmaterial.E = [1.0e6, 2.0e6]\nmaterial.nu = [0.3, 0.30]\n");
  const Outcome twice = run({"run", path_, "--dry-run"});
  EXPECT_EQ(twice.status, 2);
  EXPECT_NE(twice.err.find(path_ + ":5: sweep: the points (material.E = 1e+06, material.nu = 0.3) and "),
            std::string::npos)
      << twice.err;
}

TEST_F(CliBadInputTest, ACataloguePathThatCannotBeOneIsRefusedBeforeAnyRun) {
  write("[scene]\ndx = 0.01\n");
  expect_refused({"--catalog", ""}, "--catalog: expected the catalogue's file, got an empty path");
  expect_refused({"--catalog", (dir_ / "no" / "c.db").string()},
                 (dir_ / "no" / "c.db").string() + ": the folder " + (dir_ / "no").string() +
                     " does not exist; create it first");
  fs::create_directory(dir_ / "folder");
  const Outcome folder = run({"run", path_, "--catalog", (dir_ / "folder").string()});
  EXPECT_EQ(folder.status, 2);
  EXPECT_EQ(folder.err, "caldera: error: " + (dir_ / "folder").string() +
                            ": is a folder; --catalog expects the catalogue's file (such as " +
                            (dir_ / "folder" / "caldera.db").string() + ")\n");
  EXPECT_TRUE(fs::is_empty(dir_ / "folder"));
  fs::remove(dir_ / "folder");
  std::ofstream(dir_ / "notes.db") << "not a database\n";
  const Outcome junk = run({"run", path_, "--catalog", "notes.db"});
  EXPECT_EQ(junk.status, 2);
  EXPECT_EQ(junk.err, "caldera: error: notes.db: not a catalogue (not an SQLite database)\n");
  EXPECT_EQ(slurp(dir_ / "notes.db"), "not a database\n");
  EXPECT_EQ(listing(dir_), (std::vector<fs::path>{dir_ / "notes.db", path_}));
  // The commands that read a catalogue say the same.
  const Outcome q = run({"query", "", "--catalog", "notes.db"});
  EXPECT_EQ(q.status, 2);
  EXPECT_EQ(q.err, junk.err);
}

TEST_F(CliBadInputTest, AnotherProgramsDatabaseIsRefusedUntouched) {
  write("[scene]\ndx = 0.01\n");
  {
    catalog::Database other((dir_ / "other.db").string());
    other.exec("PRAGMA journal_mode = DELETE; CREATE TABLE samples (x); CREATE TABLE runs (name TEXT)");
  }
  const std::string before = slurp(dir_ / "other.db");
  const std::string message =
      "caldera: error: other.db: an SQLite database, but not a caldera catalogue: it holds "
      "tables of its own (runs, samples) and no caldera schema version; give --catalog a "
      "new file or an existing catalogue\n";
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"run", path_, "--catalog", "other.db"},
        std::vector<std::string>{"run", path_, "--dry-run", "--catalog", "other.db"},
        std::vector<std::string>{"submit", path_, "--dry-run", "--catalog", "other.db"},
        std::vector<std::string>{"query", "", "--catalog", "other.db"}}) {
    const Outcome o = run(args);
    EXPECT_EQ(o.status, 2) << args[0];
    EXPECT_EQ(o.err, message) << args[0];
  }
  // Not a byte of it changed, its journal mode included, and no -wal or -shm file was left.
  EXPECT_EQ(slurp(dir_ / "other.db"), before);
  EXPECT_EQ(listing(dir_), (std::vector<fs::path>{dir_ / "other.db", path_}));
}

TEST_F(CliBadInputTest, TheReadingCommandsDoNotWriteASchemaIntoAnEmptyFile) {
  std::ofstream(dir_ / "empty.db").close();
  const std::string message =
      "caldera: error: empty.db: an empty file, not a catalogue yet (run a study with --catalog empty.db "
      "first)\n";
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"query", "", "--catalog", "empty.db"},
        std::vector<std::string>{"show", "abc", "--catalog", "empty.db"},
        std::vector<std::string>{"sync", "s", "--catalog", "empty.db"}}) {
    const Outcome o = run(args);
    EXPECT_EQ(o.status, 2) << args[0];
    EXPECT_EQ(o.err, message) << args[0];
    EXPECT_EQ(fs::file_size(dir_ / "empty.db"), 0u) << args[0];
  }
  // A study may start a catalogue in an empty file (what `caldera run` opens).
  catalog::Catalog started((dir_ / "empty.db").string());
  EXPECT_GT(started.schema_version(), 0);
}

TEST_F(CliBadInputTest, AnOutputPathThatIsAFileIsRefusedBeforeTheCatalogue) {
  write("[scene]\ndx = 0.01\n");
  expect_refused({"--output", path_}, "--output " + path_ + ": is a file; expected a folder for the results");
}

TEST_F(CliBadInputTest, AnEmptyOutputPathIsRefusedNotTakenForTheDefault) {
  write("[scene]\ndx = 0.01\n");
  for (const char* command : {"run", "submit"}) {
    const Outcome o = run({command, path_, "--dry-run", "--catalog", "none", "--output", ""});
    EXPECT_EQ(o.status, 2) << command;
    EXPECT_NE(o.err.find("--output: expected a folder, got an empty path"), std::string::npos) << o.err;
  }
}

TEST_F(CliBadInputTest, OverrideWithAnUnknownKey) {
  write("[scene]\ndx = 0.004\n");
  expect_refused({"--set", "scene.dz=0.004"}, std::string("--set scene.dz=0.004: unknown key "
                                                          "'scene.dz'") +
                                                  kSee + " (did you mean 'scene.dx'?)");
}

TEST_F(CliBadInputTest, OverrideOutOfRange) {
  write("[material]\nnu = 0.3\n");
  expect_refused({"--set", "material.nu=0.6"},
                 "--set material.nu=0.6: material.nu: expected a number in [0, 0.5), got 0.6");
}

TEST_F(CliBadInputTest, OverrideFailsACrossCheck) {
  write("[material]\nphi0 = 30\n");
  expect_refused({"--set", "scene.dx=0.005", "--set", "material.psi0=40"},
                 "--set material.psi0=40: material.psi0: expected psi0 <= phi0 = 30.0 degrees (a "
                 "dilatancy angle above the friction angle makes the plastic work negative), got "
                 "40.0");
}

TEST_F(CliBadInputTest, MissingStudyFile) {
  const std::string absent = (dir_ / "absent.toml").string();
  expect_refused({}, absent + ": cannot read the study file (No such file or directory)", absent);
  EXPECT_TRUE(listing(dir_).empty());
}

TEST_F(CliBadInputTest, InvalidToml) {
  write("[scene]\ndx = 0.004\nL = \n");
  expect_refused({}, path_ +
                         ":3:5: invalid TOML: Error while parsing key-value pair: expected value, "
                         "saw '\\n' (in [scene])");
}

// --- usage errors -----------------------------------------------------------------------------

class CliUsageTest : public CliTest {};

TEST_F(CliUsageTest, UsageErrorsExitWithTwoAndPrintNothingOnStdout) {
  const std::string quickstart = std::string(CALDERA_WORKFLOWS) + "/quickstart.toml";
  const std::vector<std::vector<std::string>> cases = {
      {"frobnicate"}, {"run"}, {}, {"run", quickstart, "--format", "xml"}};
  for (const auto& args : cases) {
    SCOPED_TRACE(::testing::PrintToString(args));
    const Outcome o = run(args);
    EXPECT_EQ(o.status, 2);
    EXPECT_EQ(o.out, "");
    EXPECT_NE(o.err, "");  // CLI11 says what is wrong
    EXPECT_TRUE(listing(dir_).empty());
  }
}

// --- caldera params ---------------------------------------------------------------------------

class CliParamsTest : public CliTest {};

TEST_F(CliParamsTest, ListsEveryDeclaredKeyWithItsDescription) {
  const Outcome o = run({"params"});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(o.err, "");
  ASSERT_FALSE(declared_parameters().empty());
  const std::string text = "\n" + o.out;
  for (const ParamSpec& spec : declared_parameters()) {
    const auto at = text.find("\n" + spec.key + " ");
    ASSERT_NE(at, std::string::npos) << "no line starts with " << spec.key;
    EXPECT_EQ(text.find("\n" + spec.key + " ", at + 1), std::string::npos) << "listed twice";
    // The block runs to the next line that is not indented; the description is in it.
    auto end = at + 1;
    while ((end = text.find('\n', end)) != std::string::npos && end + 1 < text.size() &&
           text[end + 1] == ' ') {
      ++end;
    }
    const std::string block = text.substr(at, end == std::string::npos ? end : end - at);
    EXPECT_NE(block.find(spec.description), std::string::npos) << block;
  }
}

TEST_F(CliParamsTest, JsonListsEveryKeyWithItsDefaultAsAStudyWritesItAndAsTheCatalogueStoresIt) {
  const Outcome o = run({"params", "--format", "json"});
  ASSERT_EQ(o.status, 0) << o.err;
  const json all = json::parse(o.out);
  ASSERT_EQ(all.size(), declared_parameters().size());
  std::map<std::string, json> by_key;
  for (std::size_t k = 0; k < all.size(); ++k) {
    EXPECT_EQ(all[k]["key"], declared_parameters()[k].key);  // in listing order
    EXPECT_EQ(all[k]["physics"], declared_parameters()[k].physics);
    by_key[all[k]["key"]] = all[k];
  }
  EXPECT_EQ(by_key.at("scene.wall")["default"], "no-slip");
  EXPECT_EQ(by_key.at("scene.wall")["stored_default"], "no-slip");
  EXPECT_EQ(by_key.at("material.softening")["default"], false);
  EXPECT_EQ(by_key.at("material.softening")["stored_default"], 0);  // a boolean as 0 or 1
  EXPECT_EQ(by_key.at("scene.H")["stored_default"], 0.2);
  EXPECT_EQ(by_key.at("output.snapshots")["stored_default"], "[]");  // a list as its TOML
  EXPECT_EQ(by_key.at("scene.jitter")["identity_when_set"], true);
  EXPECT_TRUE(by_key.at("material.phir")["default"].is_null());  // derived
  EXPECT_TRUE(by_key.at("material.phir")["stored_default"].is_null());
  EXPECT_NE(by_key.at("material.phir")["derived_default"].get<std::string>(), "");
  EXPECT_EQ(run({"params", "--format", "yaml"}).status, 2);
}

// --- caldera run, JSON ------------------------------------------------------------------------

class CliRunTest : public CliTest {
 protected:
  static std::string quickstart() { return std::string(CALDERA_WORKFLOWS) + "/quickstart.toml"; }

  /// The parsed stdout of a successful `caldera run quickstart --format json extra...`.
  json run_json(const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"run", quickstart(), "--format", "json"};
    args.insert(args.end(), extra.begin(), extra.end());
    const Outcome o = run(args);
    EXPECT_EQ(o.status, 0) << o.err;
    EXPECT_EQ(o.err, "");
    json doc = json::parse(o.out, nullptr, /*allow_exceptions=*/false);
    EXPECT_FALSE(doc.is_discarded()) << o.out;
    return doc;
  }
};

double metric(const json& doc, const std::string& name) {
  const json& v = doc.at("metrics").at(name);
  if (!v.is_number()) ADD_FAILURE() << name << " is not a number: " << v;
  return v.is_number() ? v.get<double>() : NAN;
}

TEST_F(CliRunTest, JsonReportsParametersAndGeostaticMetrics) {
  const json doc = run_json({});
  ASSERT_TRUE(doc.is_object());
  EXPECT_EQ(doc.value("status", ""), "done");
  ASSERT_TRUE(doc.contains("parameters") && doc["parameters"].is_object());
  ASSERT_TRUE(doc.contains("metrics") && doc["metrics"].is_object());

  // What quickstart.toml sets; every other parameter with a default must show that default.
  const std::map<std::string, json> in_file = {
      {"study.name", "quickstart"},
      {"study.description", "coarse critical-state box, trapdoor lowered 1 cm"},
      {"scene.L", 0.3},
      {"scene.H", 0.1},
      {"scene.B", 0.1},
      {"scene.dx", 0.005},
      {"scene.wall", "no-slip"},
      {"material.model", "drucker-prager"},
      {"material.rho", 1800.0},
      {"material.E", 1.0e6},
      {"material.nu", 0.3},
      {"material.phi0", 49.0},
      {"material.phir", 15.0},
      {"material.psi0", 30.0},
      {"material.softening", true},
      {"material.eta_c", 0.1},
      {"stages.geostatic.init", "k0"},
      {"stages.lowering.speed", 0.025},
      {"stages.lowering.delta_max", 0.01},
      {"output.snapshots", json::array({0.0025, 0.005})}};
  const json& params = doc["parameters"];
  for (const ParamSpec& spec : declared_parameters()) {
    const auto it = in_file.find(spec.key);
    if (!spec.fallback && it == in_file.end()) continue;
    ASSERT_TRUE(params.contains(spec.key)) << spec.key;
    const json expected =
        it != in_file.end() ? it->second : std::visit([](const auto& x) { return json(x); }, *spec.fallback);
    EXPECT_EQ(params[spec.key], expected) << spec.key;
    if (spec.type == ParamType::Real) {
      EXPECT_TRUE(params[spec.key].is_number_float()) << spec.key;
    }
    if (spec.type == ParamType::Integer) {
      EXPECT_TRUE(params[spec.key].is_number_integer()) << spec.key;
    }
  }
  for (const auto& [key, value] : params.items()) {
    EXPECT_NE(find_parameter(key), nullptr) << "undeclared key in parameters: " << key;
  }
  EXPECT_TRUE(params["scene.dx"].is_number());
  EXPECT_EQ(params.value("scene.dx", 0.0), 0.005);

  for (const char* name : {"F0", "F0_expected", "geostatic.sigma_yy_error", "geostatic.K0",
                           "geostatic.kinetic_ratio", "geostatic.steps"}) {
    ASSERT_TRUE(doc["metrics"].contains(name)) << name;
    EXPECT_TRUE(std::isfinite(metric(doc, name))) << name;
  }
  // The geostatic stage on the coarse box: the trapdoor carries the overburden, the vertical
  // stress is lithostatic, the lateral ratio is the elastic K0 = nu/(1-nu), and it is at rest.
  const double F0_expected = metric(doc, "F0_expected");
  EXPECT_NEAR(F0_expected, 1800.0 * 9.81 * 0.1 * 0.1, 1e-9);
  EXPECT_LE(std::fabs(metric(doc, "F0") / F0_expected - 1), 0.01);
  EXPECT_GE(metric(doc, "geostatic.sigma_yy_error"), 0.0);
  EXPECT_LE(metric(doc, "geostatic.sigma_yy_error"), 0.01);
  EXPECT_LE(std::fabs(metric(doc, "geostatic.K0") / (0.3 / 0.7) - 1), 0.03);
  EXPECT_GE(metric(doc, "geostatic.kinetic_ratio"), 0.0);
  EXPECT_LT(metric(doc, "geostatic.kinetic_ratio"), 1e-6);
  EXPECT_GT(metric(doc, "geostatic.steps"), 0.0);

  // The lowering and the analysis: the load curve, its metrics and the shear bands.
  for (const char* name : {"Fy_min", "delta_at_Fy_min", "Fy_final", "Fy_min_ratio", "Fy_final_ratio",
                           "theta_left", "theta_right", "theta", "theta_extent", "lowering.steps",
                           "lowering.viscous_work", "lowering.viscous_work_ratio", "snapshot_2.theta"}) {
    ASSERT_TRUE(doc["metrics"].contains(name)) << name;
    EXPECT_TRUE(std::isfinite(metric(doc, name))) << name;
  }
  // Counts come as JSON integers, every other metric as a real (or null).
  for (const auto& [name, value] : doc["metrics"].items())
    EXPECT_EQ(value.is_number_integer(), catalog::is_count_metric(name)) << name;
  EXPECT_TRUE(doc["metrics"]["lowering.steps"].is_number_integer());
  EXPECT_EQ(metric(doc, "Fy_min_ratio"), metric(doc, "Fy_min") / metric(doc, "F0"));
  EXPECT_LT(metric(doc, "Fy_min_ratio"), 1.0);
  ASSERT_TRUE(doc.contains("load_curve"));
  const json& curve = doc["load_curve"];
  ASSERT_EQ(curve["delta"].size(), 400u);  // record_every = delta_max/400
  EXPECT_GE(curve["delta"].back().get<double>(), 0.01 * (1 - 1e-12));
  EXPECT_EQ(curve["fy"].back().get<double>(), metric(doc, "Fy_final"));
  // The results file, in the run's directory under the working directory, named by its id.
  const std::string id = doc.value("id", "");
  EXPECT_EQ(id.size(), 16u);
  EXPECT_EQ(doc.value("results_file", ""), "runs/" + id + "/results.h5");
  EXPECT_TRUE(fs::exists(dir_ / "runs" / id / "results.h5"));
  EXPECT_TRUE(fs::exists(dir_ / "runs" / id / "results.xdmf"));

  // Run again, it is a cache hit, reported from the catalogue with the same keys and values.
  EXPECT_EQ(doc.value("cache_hit", true), false);
  json again = run_json({});
  EXPECT_EQ(again.value("cache_hit", false), true);
  again["cache_hit"] = false;
  EXPECT_EQ(again, doc);
  // Other snapshots make no other run: the cache hit says it has the ones it was run with.
  const Outcome other = run({"run", quickstart(), "--set", "output.snapshots=[0.004]"});
  ASSERT_EQ(other.status, 0) << other.err;
  EXPECT_EQ(other.err,
            "caldera: " + id +
                ": a cache hit, with the snapshots it was run with, output.snapshots = [0.0025, 0.005], "
                "not this study's [0.004] (snapshots do not change a run's id); to write those, run "
                "it again into another folder without the catalogue (`--catalog none --output DIR`)\n");
  // A cache hit reports the parameters the run was made with, not this invocation's.
  ASSERT_NE(doc["parameters"]["numerics.threads"], 3);
  const json threads = run_json({"--set", "numerics.threads=3"});
  EXPECT_EQ(threads["parameters"], doc["parameters"]);
}

TEST_F(CliRunTest, DryRunListsTheSweepsRunsAndRunsNothing) {
  write(std::string(kSmallBox) + R"([sweep]
material.nu = [0.2, 0.3]
[[sweep.zip]]
material.phi0 = [20, 40]
material.psi0 = [0, 20]
)");
  const Outcome o = run({"run", path_, "--dry-run"});
  ASSERT_EQ(o.status, 0) << o.err;
  std::istringstream lines(o.out);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "4 runs of " + path_ + ", 4 to execute");
  std::vector<std::string> ids;
  while (std::getline(lines, line)) {
    ASSERT_GT(line.size(), 18u) << line;
    ids.push_back(line.substr(0, 16));
  }
  ASSERT_EQ(ids.size(), 4u);
  EXPECT_EQ(o.out.substr(o.out.find('\n') + 19, 74),
            "material.nu = 0.2, material.phi0 = 20.0, material.psi0 = 0.0  (would run)\n");
  // The same as JSON: each run's id, swept values and whether it would run.
  const Outcome j = run({"run", path_, "--dry-run", "--format", "json"});
  ASSERT_EQ(j.status, 0) << j.err;
  const json plan = json::parse(j.out);
  ASSERT_EQ(plan.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(plan[k]["id"], ids[k]);
    EXPECT_EQ(plan[k]["status"], "new");
    EXPECT_EQ(plan[k]["would_run"], true);
  }
  EXPECT_EQ(plan[0]["swept"], json({{"material.nu", 0.2}, {"material.phi0", 20.0}, {"material.psi0", 0.0}}));
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(std::unique(ids.begin(), ids.end()), ids.end()) << "two runs share an id";
  EXPECT_EQ(listing(dir_), std::vector<fs::path>{path_}) << "a dry run wrote into its working directory";
}

/// A csv table's header, and its rows' cells keyed by the cells of one column.
struct CsvByColumn {
  std::string header;
  std::map<std::string, std::vector<std::string>> rows;
};
CsvByColumn csv_by_column(const std::string& text, std::size_t column) {
  CsvByColumn out;
  std::istringstream lines(text);
  std::getline(lines, out.header);
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    if (cells.size() > column) out.rows[cells[column]] = cells;
  }
  return out;
}

/// The .toml files of a shipped folder (workflows/, analysis/tables/), sorted.
std::vector<fs::path> toml_files(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST_F(CliRunTest, EveryShippedStudyValidatesAndExpands) {
  // A study file in workflows/ that a change broke (a renamed key, a value out of range, two
  // keys that exclude each other) fails here rather than when a user runs it.
  const std::vector<fs::path> studies = toml_files(CALDERA_WORKFLOWS);
  ASSERT_GE(studies.size(), 10u);
  for (const fs::path& study : studies) {
    const Outcome o = run({"run", study.string(), "--dry-run", "--catalog", "none"});
    EXPECT_EQ(o.status, 0) << study << ": " << o.err;
    EXPECT_NE(o.out.find("(would run)"), std::string::npos) << study << ": " << o.out;
  }
}

TEST_F(CliRunTest, EveryShippedTableSpecRenders) {
  // A spec in analysis/tables/ whose query, rows or columns name a parameter or metric that no
  // longer exists fails here. The names come from the catalogue, so it holds one short
  // quickstart run, which records every parameter and the trapdoor's metrics.
  const Outcome made = run({"run", quickstart(), "--output", "none", "--catalog", "c.db", "--no-progress",
                            "--set", "stages.lowering.delta_max=0.001"});
  ASSERT_EQ(made.status, 0) << made.err;
  const std::vector<fs::path> specs = toml_files(CALDERA_TABLES);
  ASSERT_GE(specs.size(), 5u);
  for (const fs::path& spec : specs) {
    const Outcome o = run({"table", spec.string(), "--catalog", "c.db", "--format", "csv"});
    EXPECT_EQ(o.status, 0) << spec << ": " << o.err;
    EXPECT_EQ(o.err, "") << spec;
  }
  // The check can fail: a misspelt column is an error.
  std::ofstream(dir_ / "bad.toml") << "[table]\ntitle = \"t\"\nruns = \"study = quickstart\"\n"
                                      "rows = [\"material.phi0\"]\ncolumns = [\"theta_extnt\"]\n";
  const Outcome bad = run({"table", "bad.toml", "--catalog", "c.db"});
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.err.find("bad.toml: table.columns: unknown name 'theta_extnt'"), std::string::npos)
      << bad.err;
}

TEST_F(CliRunTest, MeasureReadsARunsResultsFileAndWritesNothing) {
  const json doc = run_json({"--output", "runs", "--catalog", "c.db", "--no-progress", "--set",
                             "stages.lowering.delta_max=0.002", "--set", "output.snapshots=[0.001]"});
  const std::string id = doc.value("id", "");
  ASSERT_EQ(id.size(), 16u);
  const double theta_extent = metric(doc, "theta_extent");
  const auto bytes = [](const fs::path& f) {
    std::ifstream in(f, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string catalogue = bytes(dir_ / "c.db");
  const fs::path results = dir_ / doc.value("results_file", "");
  ASSERT_TRUE(fs::is_regular_file(results)) << results;
  const std::string before = bytes(results);

  // By id, at the run's own settings: the final row gives the catalogued theta_extent exactly.
  const Outcome own = run({"measure", id.substr(0, 8), "--catalog", "c.db", "--format", "csv"});
  ASSERT_EQ(own.status, 0) << own.err;
  // The cells of an output's last line.
  const auto last_cells = [](const std::string& out) {
    std::istringstream lines(out);
    std::string line, last;
    while (std::getline(lines, line)) last = line;
    std::vector<std::string> cells;
    std::istringstream cut(last);
    for (std::string cell; std::getline(cut, cell, ',');) cells.push_back(cell);
    return cells;
  };
  std::string header, row;
  std::istringstream lines(own.out);
  std::getline(lines, header);
  EXPECT_EQ(header.rfind("snapshot,delta,door_speed,theta_left,theta_right,theta,n_extent_left,", 0), 0u)
      << header;
  const std::vector<std::string> cells = last_cells(own.out);
  // Every row ends with the settings the fits ran with, so a saved csv file says them.
  ASSERT_EQ(cells.size(), 17u) << own.out;
  EXPECT_EQ(std::stod(cells[10]), theta_extent) << own.out;
  EXPECT_EQ(cells[14] + "," + cells[15] + "," + cells[16], "20,0.25,equivalent") << own.out;

  // json rows carry the same three settings; table and markdown say them once, above the table.
  const Outcome as_json = run({"measure", id, "--catalog", "c.db", "--format", "json"});
  ASSERT_EQ(as_json.status, 0) << as_json.err;
  const json rows = json::parse(as_json.out);
  ASSERT_TRUE(rows.is_array() && !rows.empty()) << as_json.out;
  for (const json& r : rows) {
    EXPECT_EQ(r.value("theta_count", -1), 20) << r.dump();
    EXPECT_EQ(r.value("extent_fraction", -1.0), 0.25) << r.dump();
    EXPECT_EQ(r.value("strain", ""), "equivalent") << r.dump();
  }
  EXPECT_EQ(rows.back().value("theta_extent", 0.0), theta_extent) << as_json.out;
  for (const std::string format : {"table", "markdown"}) {
    const Outcome people = run({"measure", id, "--catalog", "c.db", "--format", format});
    ASSERT_EQ(people.status, 0) << people.err;
    std::istringstream people_lines(people.out);
    std::string first, table_header;
    std::getline(people_lines, first);
    EXPECT_EQ(first, results.string() + ": theta_count 20, extent_fraction 0.25, strain equivalent")
        << format << ":\n"
        << people.out;
    std::getline(people_lines, table_header);  // the blank line
    std::getline(people_lines, table_header);
    EXPECT_NE(table_header.find("theta_extent"), std::string::npos) << format << ":\n" << people.out;
    EXPECT_EQ(table_header.find("theta_count"), std::string::npos) << format << ":\n" << people.out;
  }

  // By file, with another threshold: fewer particles in the extent fit.
  const Outcome half = run({"measure", results.string(), "--extent-fraction", "0.5", "--format", "csv"});
  ASSERT_EQ(half.status, 0) << half.err;
  const std::vector<std::string> half_cells = last_cells(half.out);
  ASSERT_EQ(half_cells.size(), 17u) << half.out;
  EXPECT_LT(std::stoll(half_cells[6]), std::stoll(cells[6])) << half.out << own.out;  // n_extent_left
  EXPECT_EQ(half_cells[14] + "," + half_cells[15] + "," + half_cells[16], "20,0.5,equivalent") << half.out;
  EXPECT_EQ(bytes(dir_ / "c.db"), catalogue) << "measure wrote into the catalogue";
  EXPECT_EQ(bytes(results), before) << "measure wrote into the results file";

  // By query: one row a run, its final state.
  const Outcome by_query =
      run({"measure", "--runs", "study = quickstart", "--catalog", "c.db", "--format", "csv"});
  ASSERT_EQ(by_query.status, 0) << by_query.err;
  std::istringstream query_lines(by_query.out);
  std::getline(query_lines, header);
  EXPECT_EQ(header,
            "id,study,status,delta,theta,n_extent_left,theta_extent,theta_velocity,theta_count,"
            "extent_fraction,strain");
  std::getline(query_lines, row);
  EXPECT_EQ(row.substr(0, id.size() + 16), id + ",quickstart,done") << by_query.out;
  EXPECT_EQ(row.substr(row.size() - 19), ",20,0.25,equivalent") << by_query.out;
  EXPECT_FALSE(std::getline(query_lines, row)) << by_query.out;
  // --delta: the snapshot nearest it instead of the end.
  const Outcome early = run({"measure", "--runs", "study = quickstart", "--delta", "0.0012", "--catalog",
                             "c.db", "--format", "csv"});
  ASSERT_EQ(early.status, 0) << early.err;
  std::istringstream early_lines(early.out);
  std::getline(early_lines, header);
  std::getline(early_lines, row);
  const std::size_t from = id.size() + std::string(",quickstart,done,").size();
  const std::string delta_cell = row.substr(from, row.find(',', from) - from);
  EXPECT_EQ(std::stod(delta_cell), metric(doc, "snapshot_0.delta")) << early.out;
  EXPECT_NEAR(std::stod(delta_cell), 0.001, 1e-4) << early.out;
  EXPECT_EQ(bytes(dir_ / "c.db"), catalogue) << "measure --runs wrote into the catalogue";

  const Outcome bad = run({"measure", "0123456789abcdef", "--catalog", "c.db"});
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.err.find("c.db: no run '0123456789abcdef'"), std::string::npos) << bad.err;
  const Outcome range = run({"measure", id, "--catalog", "c.db", "--extent-fraction", "1.5"});
  EXPECT_NE(range.status, 0);
  EXPECT_NE(range.err.find("--extent-fraction: expected a share between 0 and 1"), std::string::npos)
      << range.err;
}

TEST_F(CliRunTest, DryRunTakesAnEmptyCatalogueFileForAnEmptyCatalogue) {
  write(kSmallBox);
  const fs::path empty = dir_ / "empty.db";
  { std::ofstream(empty.string()); }  // what `sqlite3 empty.db` leaves behind: no tables
  const Outcome o = run({"run", path_, "--dry-run", "--catalog", empty.string()});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(o.out.substr(0, o.out.find('\n')), "1 run of " + path_ + ", 1 to execute");
  EXPECT_NE(o.out.find("(would run)"), std::string::npos) << o.out;
  EXPECT_EQ(fs::file_size(empty), 0u) << "a dry run wrote into the catalogue";
}

TEST_F(CliRunTest, OutputNoneWritesNoFiles) {
  const Outcome o = run({"run", quickstart(), "--output", "none", "--catalog", "none", "--set",
                         "stages.lowering.delta_max=0.001"});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(listing(dir_), std::vector<fs::path>{}) << "the run wrote into its working directory";
}

TEST_F(CliRunTest, MetricsDoNotDependOnTheThreadCount) {
  // Without a catalogue: with one, the second run would be a cache hit of the first. Without
  // one it runs over the first's finished results only when told to (--fresh).
  const json one = run_json({"--set", "numerics.threads=1", "--catalog", "none"});
  const json two = run_json({"--set", "numerics.threads=2", "--catalog", "none", "--fresh"});
  ASSERT_TRUE(one.contains("metrics") && two.contains("metrics"));
  EXPECT_EQ(metric(one, "threads"), 1.0);
  EXPECT_EQ(metric(two, "threads"), 2.0);
  EXPECT_EQ(one["parameters"]["numerics.threads"], 1);
  EXPECT_EQ(two["parameters"]["numerics.threads"], 2);
  json params_one = one["parameters"];
  json params_two = two["parameters"];
  params_one.erase("numerics.threads");
  params_two.erase("numerics.threads");
  EXPECT_EQ(params_one, params_two);
  const auto timing = [](const std::string& name) { return testing::timing_metric(name) || name == "threads"; };
  std::vector<std::string> names_one;
  std::vector<std::string> names_two;
  for (const auto& [name, value] : one["metrics"].items()) names_one.push_back(name);
  for (const auto& [name, value] : two["metrics"].items()) names_two.push_back(name);
  EXPECT_EQ(names_one, names_two);
  int compared = 0;
  for (const auto& [name, value] : one["metrics"].items()) {
    if (timing(name) || !two["metrics"].contains(name)) continue;
    EXPECT_EQ(value, two["metrics"][name]) << name;  // exact: JSON doubles round-trip
    ++compared;
  }
  EXPECT_GE(compared, 6);
}

// --- caldera run, text ------------------------------------------------------------------------

class CliTextTest : public CliRunTest {};

/// The value on the line whose first word is `name`, or NaN when there is no such line.
double text_metric(const std::string& out, const std::string& name) {
  std::istringstream lines(out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string first;
    double value = NAN;
    if (words >> first && first == name && words >> value) return value;
  }
  return NAN;
}

TEST_F(CliTextTest, DefaultFormatPrintsMetricLinesAndNoProgress) {
  const Outcome o = run({"run", quickstart()});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(o.err, "") << "progress output although stderr is not a terminal";
  EXPECT_NE(("\n" + o.out).find("\nF0 "), std::string::npos) << o.out;
  EXPECT_NE(("\n" + o.out).find("\ngeostatic.sigma_yy_error "), std::string::npos) << o.out;
  const double F0 = text_metric(o.out, "F0");
  const double F0_expected = text_metric(o.out, "F0_expected");
  EXPECT_NEAR(F0_expected, 176.58, 1e-6);
  EXPECT_LE(std::fabs(F0 / F0_expected - 1), 0.01) << o.out;
  EXPECT_LE(text_metric(o.out, "geostatic.sigma_yy_error"), 0.01) << o.out;
  EXPECT_EQ(o.out.find('{'), std::string::npos) << "text output looks like JSON";
}

// A deliberately unstable run ends with the error and exit status 1, never with numbers.
TEST_F(CliTextTest, UnstableRunFailsWithoutResults) {
  const Outcome o = run({"run", quickstart(), "--set", "numerics.cfl=2", "--format", "json"});
  EXPECT_EQ(o.status, 1) << o.err;
  EXPECT_EQ(o.out, "");
  EXPECT_EQ(o.err.rfind("caldera: run failed: step ", 0), 0u) << o.err;
  EXPECT_NE(o.err.find("' check: "), std::string::npos) << o.err;
  // The results file keeps what was written and says the run failed; it holds no metrics.
  ASSERT_TRUE(fs::exists(dir_ / "runs"));
  const auto run_dirs = listing(dir_ / "runs");
  ASSERT_FALSE(run_dirs.empty());
  const std::string h5 = (run_dirs.front() / "results.h5").string();
  ASSERT_TRUE(fs::exists(h5));
  const io::Handle f = io::open_file_read(h5);
  EXPECT_EQ(io::read_string_attribute(f.get(), "status", h5), "failed");
  EXPECT_EQ(o.err, "caldera: run failed: " + io::read_string_attribute(f.get(), "error", h5) + "\n");
  EXPECT_FALSE(io::has_link(f.get(), "metrics"));
}

// --- the catalogue shared by many processes ---------------------------------------------------

class CliCatalogTest : public CliTest {
 protected:
  /// A 12-run sweep of a tiny box that stops after the geostatic stage (a fraction of a second
  /// per run).
  void write_sweep() {
    write(std::string(kSmallBox) + R"([material]
model = "elastic"
[stages.lowering]
enabled = false
[numerics]
threads = 1
[sweep]
material.nu = [0.2, 0.25, 0.3]
material.E = [1.0e6, 2.0e6, 3.0e6, 4.0e6]
)");
  }
  /// (status, attempts) of every run in the catalogue.
  std::vector<std::pair<std::string, std::int64_t>> runs_in_catalogue() {
    catalog::Database db((dir_ / "caldera.db").string());
    catalog::Statement q = db.prepare("SELECT status, attempts FROM runs ORDER BY id");
    std::vector<std::pair<std::string, std::int64_t>> rows;
    while (q.step()) rows.emplace_back(q.text(0), q.integer(1));
    return rows;
  }
  /// Waits (up to 30 s) until the catalogue holds `count` runs, all running.
  bool wait_until_running(std::size_t count) {
    for (int i = 0; i < 600; ++i) {
      usleep(50000);
      if (!fs::exists(dir_ / "caldera.db")) continue;
      try {
        const auto rows = runs_in_catalogue();
        if (rows.size() == count &&
            std::all_of(rows.begin(), rows.end(), [](const auto& r) { return r.first == "running"; }))
          return true;
      } catch (const std::exception&) {  // the catalogue is being made
      }
    }
    return false;
  }
};

TEST_F(CliCatalogTest, EstimateAndShowGiveEachRunItsDxErrorFromItsResolutionSeries) {
  // The small box lowered 1.5 mm at dx = 2.5 and 5 mm: a series of two, so the finest run's error
  // is its difference to the other (the partner at twice its dx) and the coarser one's twice that.
  write(std::string(testing::kLowering) + "[sweep]\nscene.dx = [0.0025, 0.005]\n");
  const Outcome r = run({"run", path_, "--no-progress", "--set", "stages.lowering.delta_max=0.0015", "--set",
                         "output.snapshots=[0.001]"});
  ASSERT_EQ(r.status, 0) << r.err;
  const Outcome e = run({"estimate", "study = lowering", "--format", "csv"});
  ASSERT_EQ(e.status, 0) << e.err;
  const CsvByColumn table = csv_by_column(e.out, 2);
  EXPECT_EQ(table.header,
            "id,study,dx,series_dx,partner_dx,F_error,F_vs_finest,theta_error,theta_extent_error");
  const auto& by_dx = table.rows;
  ASSERT_EQ(by_dx.size(), 2u) << e.out;
  const auto& fine = by_dx.at("0.0025");
  const auto& coarse = by_dx.at("0.005");
  EXPECT_EQ(fine[3], "0.0025 0.005");
  EXPECT_EQ(fine[4], "0.005");
  EXPECT_EQ(std::stod(fine[6]), 0.0);
  const double d = std::stod(fine[5]);
  EXPECT_GT(d, 0.0);
  // csv keeps every digit: vs finest is the very same difference, and the error adds the finest's.
  EXPECT_EQ(std::stod(coarse[6]), d);
  EXPECT_EQ(std::stod(coarse[5]), 2.0 * d);
  ASSERT_EQ(fine.size(), 9u) << e.out;
  ASSERT_EQ(coarse.size(), 9u) << e.out;
  // theta: the finest's error is its difference to the partner, the coarser run's twice that.
  const double t = std::stod(fine[7]);
  EXPECT_NEAR(std::stod(coarse[7]), 2.0 * t, 2e-3 * std::max(t, 1e-3));
  // Any metric by name, in its own unit; a name no run has is refused, naming it.
  const Outcome named =
      run({"estimate", "study = lowering", "--metrics", "Fy_final_ratio", "--format", "csv"});
  ASSERT_EQ(named.status, 0) << named.err;
  EXPECT_EQ(named.out.substr(0, named.out.find('\n')),
            "id,study,dx,series_dx,partner_dx,F_error,F_vs_finest,Fy_final_ratio_error");
  // The finest run's error is its difference to the other run, the coarser one's twice that.
  const Outcome ratios =
      run({"query", "study = lowering", "--columns", "dx,Fy_final_ratio", "--format", "csv"});
  ASSERT_EQ(ratios.status, 0) << ratios.err;
  std::map<std::string, double> ratio_at, error_at;
  const auto last_cells = [](const std::string& text, std::map<std::string, double>& out) {
    std::istringstream rows(text);
    std::string row;
    std::getline(rows, row);  // the header
    while (std::getline(rows, row)) {
      std::vector<std::string> cells;
      std::istringstream in(row);
      for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
      ASSERT_GE(cells.size(), 5u) << row;
      out[cells[cells[2] == "done" ? 3 : 2]] = std::stod(cells.back());  // by dx (query: after status)
    }
  };
  last_cells(ratios.out, ratio_at);
  last_cells(named.out, error_at);
  ASSERT_EQ(ratio_at.size(), 2u) << ratios.out;
  ASSERT_EQ(error_at.size(), 2u) << named.out;
  const double step = std::abs(ratio_at.at("0.0025") - ratio_at.at("0.005"));
  EXPECT_GT(step, 0.0);
  EXPECT_EQ(error_at.at("0.0025"), step);
  EXPECT_EQ(error_at.at("0.005"), 2.0 * step);
  const Outcome bad = run({"estimate", "study = lowering", "--thetas", "theta,theta_extnt"});
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.out, "");
  EXPECT_NE(bad.err.find("estimate --metrics: no run has a metric 'theta_extnt'"), std::string::npos)
      << bad.err;
  const Outcome s = run({"show", fine[0]});
  ASSERT_EQ(s.status, 0) << s.err;
  EXPECT_NE(s.out.find("dx error estimate"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("F/F0 curve (RMS over delta)"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("theta (degrees)"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("snapshot_0.theta (degrees)"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("theta_velocity (degrees)"), std::string::npos) << s.out;
  EXPECT_EQ(s.out.find("theta_left (degrees)"), std::string::npos) << s.out;
}

TEST_F(CliCatalogTest, EstimateAlongTheSpeedExtrapolatesEachRunTowardsASlowerTrapdoor) {
  // The small box lowered 1.5 mm at 1 and 2 cm/s: the slower run's error is its difference to the
  // faster (the partner at twice its speed), the faster one's twice that.
  write(std::string(testing::kLowering) + "[sweep]\nstages.lowering.speed = [0.01, 0.02]\n");
  const Outcome r = run({"run", path_, "--no-progress", "--set", "stages.lowering.delta_max=0.0015", "--set",
                         "output.snapshots=[0.001]"});
  ASSERT_EQ(r.status, 0) << r.err;
  const Outcome e =
      run({"estimate", "study = lowering", "--along", "stages.lowering.speed", "--format", "csv"});
  ASSERT_EQ(e.status, 0) << e.err;
  const CsvByColumn table = csv_by_column(e.out, 2);
  EXPECT_EQ(table.header,
            "id,study,speed,series_speed,partner_speed,F_error,F_vs_slowest,theta_error,theta_extent_error");
  ASSERT_EQ(table.rows.size(), 2u) << e.out;
  const auto& slow = table.rows.at("0.01");
  const auto& fast = table.rows.at("0.02");
  ASSERT_EQ(slow.size(), 9u) << e.out;
  ASSERT_EQ(fast.size(), 9u) << e.out;
  EXPECT_EQ(slow[3], "0.01 0.02");
  EXPECT_EQ(slow[4], "0.02");
  EXPECT_EQ(std::stod(slow[6]), 0.0);
  const double d = std::stod(slow[5]);
  EXPECT_GT(d, 0.0);
  EXPECT_EQ(std::stod(fast[6]), d);
  EXPECT_EQ(std::stod(fast[5]), 2.0 * d);
  // The dx estimate of the same runs: each is alone in its dx series.
  const Outcome dx = run({"estimate", "study = lowering", "--format", "csv"});
  ASSERT_EQ(dx.status, 0) << dx.err;
  EXPECT_EQ(std::count(dx.out.begin(), dx.out.end(), '\n'), 3) << dx.out;
  const CsvByColumn dx_rows = csv_by_column(dx.out, 0);  // both at one dx: by id
  ASSERT_EQ(dx_rows.rows.size(), 2u) << dx.out;
  for (const auto& [id, row] : dx_rows.rows) EXPECT_EQ(row.at(3), "none") << id << ": " << dx.out;
  const Outcome s = run({"show", slow[0]});
  ASSERT_EQ(s.status, 0) << s.err;
  EXPECT_NE(s.out.find("speed error estimate (study/estimate.hpp), towards a trapdoor lowered infinitely "
                       "slowly: series in stages.lowering.speed 0.01 0.02 m/s"),
            std::string::npos)
      << s.out;
  EXPECT_EQ(s.out.find("dx error estimate"), std::string::npos) << s.out;
  const Outcome both =
      run({"estimate", "--along", "stages.lowering.speed", "--against", "stages.lowering.speed"});
  EXPECT_NE(both.status, 0);
  EXPECT_EQ(both.out, "");
  EXPECT_NE(both.err.find("excludes"), std::string::npos) << both.err;
  const Outcome other = run({"estimate", "--along", "material.E"});
  EXPECT_NE(other.status, 0);
  EXPECT_NE(other.err.find("--along"), std::string::npos) << other.err;
}

TEST_F(CliCatalogTest, EstimateAgainstAShortcutsKeyGivesEachRunItsDifferenceFromItsReference) {
  // The small box lowered 1.5 mm in the full and the half box: the half run is measured against
  // the full one, which is its own reference and has no estimate.
  write(std::string(testing::kLowering) + "[sweep]\nscene.symmetry = [\"full\", \"half\"]\n");
  const Outcome r = run({"run", path_, "--no-progress", "--set", "scene.dx=0.005", "--set",
                         "stages.lowering.delta_max=0.0015", "--set", "output.snapshots=[0.001]"});
  ASSERT_EQ(r.status, 0) << r.err;
  const Outcome ids = run({"query", "study = lowering", "--columns", "symmetry", "--format", "csv"});
  ASSERT_EQ(ids.status, 0) << ids.err;
  std::map<std::string, std::string> id_of;  // by symmetry
  {
    std::istringstream rows(ids.out);
    std::string row;
    std::getline(rows, row);
    while (std::getline(rows, row)) id_of[row.substr(row.rfind(',') + 1)] = row.substr(0, row.find(','));
  }
  ASSERT_EQ(id_of.size(), 2u) << ids.out;
  const Outcome e = run({"estimate", "study = lowering", "--against", "scene.symmetry", "--format", "csv"});
  ASSERT_EQ(e.status, 0) << e.err;
  const CsvByColumn table = csv_by_column(e.out, 0);
  EXPECT_EQ(table.header,
            "id,study,scene.symmetry,reference,reference_value,F_difference,theta_difference,"
            "theta_extent_difference");
  const auto& by_id = table.rows;
  ASSERT_EQ(by_id.size(), 2u) << e.out;
  const auto& half = by_id.at(id_of.at("half"));
  ASSERT_EQ(half.size(), 8u) << e.out;
  EXPECT_EQ(half[2], "half");
  EXPECT_EQ(half[3], id_of.at("full"));
  EXPECT_EQ(half[4], "full");
  // The mirror holds the solution symmetric: the half box's load is the full box's to round-off
  // and a little more (its sums run in another order), far inside the 1 % of the chart's test.
  const double f = std::stod(half[5]);
  EXPECT_GE(f, 0.0);
  EXPECT_LT(f, 0.01);
  EXPECT_EQ(by_id.at(id_of.at("full"))[3], "none");
  const Outcome s = run({"show", id_of.at("half")});
  ASSERT_EQ(s.status, 0) << s.err;
  EXPECT_NE(s.out.find("scene.symmetry shortcut (study/estimate.hpp): half against run " + id_of.at("full") +
                       ", the full box (scene.symmetry = full)"),
            std::string::npos)
      << s.out;
  const Outcome full = run({"show", id_of.at("full")});
  ASSERT_EQ(full.status, 0) << full.err;
  EXPECT_EQ(full.out.find("shortcut"), std::string::npos) << full.out;
  // A key that is no shortcut is refused.
  const Outcome bad = run({"estimate", "--against", "scene.H"});
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.out, "");
}

TEST_F(CliCatalogTest, AQueryTakesARunWithoutAParametersRowAtItsDefaultAndEstimateChecksOnlyNamesGiven) {
  // One run that stops after the geostatic stage: no theta in the catalogue.
  write(std::string(kSmallBox) + "[material]\nmodel = \"elastic\"\n[stages.lowering]\nenabled = false\n");
  const Outcome r = run({"run", path_, "--no-progress"});
  ASSERT_EQ(r.status, 0) << r.err;
  // The default thetas are not checked: the run is listed without an estimate.
  const Outcome e = run({"estimate", "--format", "csv"});
  ASSERT_EQ(e.status, 0) << e.err;
  EXPECT_NE(e.out.find(",none,"), std::string::npos) << e.out;
  const Outcome given = run({"estimate", "--metrics", "theta"});
  EXPECT_EQ(given.status, 2);
  EXPECT_NE(given.err.find("no run has a metric 'theta'"), std::string::npos) << given.err;
  // The run as if catalogued before scene.jitter existed: it compares and shows as the default
  // 0, and only where the default meets the condition.
  catalog::Database db((dir_ / "caldera.db").string());
  db.exec("DELETE FROM parameters WHERE key = 'scene.jitter'");
  const Outcome found = run({"query", "jitter = 0", "--columns", "jitter", "--format", "csv"});
  ASSERT_EQ(found.status, 0) << found.err;
  const std::string row = found.out.substr(found.out.find('\n') + 1);
  EXPECT_EQ(row.substr(row.find(",done,")), ",done,0.0\n") << found.out;
  const Outcome none = run({"query", "jitter > 0", "--format", "csv"});
  ASSERT_EQ(none.status, 0) << none.err;
  EXPECT_EQ(none.out, "id,study,status,scene.jitter\n");
}

TEST_F(CliCatalogTest, AStudysQueryStatusAndTableHoldTheRunsAnotherStudyRanFirst) {
  // Two studies of the small box share the run at nu = 0.25: the second finds it done.
  const std::string body = std::string(kSmallBox) +
                           "[material]\nmodel = \"elastic\"\n[stages.lowering]\nenabled = false\n[sweep]\n";
  const std::string first = (dir_ / "first.toml").string(), second = (dir_ / "second.toml").string();
  std::ofstream(first) << "[study]\nname = \"first\"\n" << body << "material.nu = [0.2, 0.25]\n";
  std::ofstream(second) << "[study]\nname = \"second\"\n" << body << "material.nu = [0.25, 0.3]\n";
  for (const std::string& f : {first, second}) {
    const Outcome r = run({"run", f, "--no-progress"});
    ASSERT_EQ(r.status, 0) << r.err;
  }
  const auto nus = [&](const std::string& expr) {
    const Outcome q = run({"query", expr, "--columns", "nu", "--format", "csv"});
    EXPECT_EQ(q.status, 0) << q.err;
    std::vector<std::string> values;
    std::istringstream lines(q.out);
    std::string line;
    std::getline(lines, line);  // the header
    while (std::getline(lines, line)) values.push_back(line.substr(line.find(",done,") + 6));
    std::sort(values.begin(), values.end());
    return values;
  };
  EXPECT_EQ(nus("study = second"), (std::vector<std::string>{"0.25", "0.3"}));
  EXPECT_EQ(nus("study = first"), (std::vector<std::string>{"0.2", "0.25"}));
  EXPECT_EQ(nus("study != second"), (std::vector<std::string>{"0.2"}));
  const Outcome all = run({"query", "", "--format", "csv"});
  EXPECT_EQ(std::count(all.out.begin(), all.out.end(), '\n'), 4) << all.out;  // three runs, one each
  // A table of the second study has both its rows.
  const std::string spec = (dir_ / "second_table.toml").string();
  std::ofstream(spec) << "[table]\ntitle = \"second\"\nruns = \"study = second\"\nrows = [\"material.nu\"]\n"
                         "columns = [\"F0\"]\n";
  const Outcome t = run({"table", spec, "--format", "csv"});
  ASSERT_EQ(t.status, 0) << t.err;
  EXPECT_EQ(std::count(t.out.begin(), t.out.end(), '\n'), 3) << t.out;
  EXPECT_NE(t.out.find("\n0.25,"), std::string::npos) << t.out;
  // caldera status of the second study lists the shared run; show names both studies.
  const Outcome st = run({"status", "second"});
  ASSERT_EQ(st.status, 0) << st.err;
  const Outcome shared = run({"query", "nu = 0.25", "--format", "csv"});
  const std::string shared_line = shared.out.substr(shared.out.find('\n') + 1);
  const std::string shared_id = shared_line.substr(0, shared_line.find(','));
  ASSERT_EQ(shared_id.size(), 16u) << shared.out;
  EXPECT_NE(st.out.find(shared_id), std::string::npos) << st.out;
  // A study the catalogue does not know, a misspelt name most likely, is an error naming those it has.
  const Outcome unknown = run({"status", "secnod"});
  EXPECT_EQ(unknown.status, 2);
  EXPECT_EQ(unknown.out, "");
  EXPECT_NE(unknown.err.find("no study 'secnod' in "), std::string::npos) << unknown.err;
  EXPECT_NE(unknown.err.find("; its studies: first, second\n"), std::string::npos) << unknown.err;
  const Outcome unsynced = run({"sync", "secnod"});  // and sync, which would take in nothing
  EXPECT_EQ(unsynced.status, 2);
  EXPECT_EQ(unsynced.out, "");
  EXPECT_EQ(
      unsynced.err,
      "caldera: error: caldera sync secnod: no study 'secnod' in caldera.db; its studies: first, second\n");
  // status and sync take a study's name; its file is refused with the name to give instead.
  for (const char* command : {"status", "sync"}) {
    const Outcome file = run({command, second});
    EXPECT_EQ(file.status, 2) << command;
    EXPECT_EQ(file.err, std::string("caldera: error: caldera ") + command + " " + second +
                            ": expected a study's name (its study.name, by default the file's name without "
                            ".toml, such as 'second'), not its file\n");
  }
  const Outcome sh = run({"show", shared_id});
  ASSERT_EQ(sh.status, 0) << sh.err;
  EXPECT_NE(sh.out.find("studies        first, second\n"), std::string::npos) << sh.out;
  // A third study whose runs are all done: `caldera submit` submits nothing, and the runs are
  // its as well (no Slurm is asked, since nothing is left to submit).
  const std::string third = (dir_ / "third.toml").string();
  std::ofstream(third) << "[study]\nname = \"third\"\n" << body << "material.nu = [0.2, 0.3]\n";
  const Outcome sub = run({"submit", third, "--time", "60"});
  ASSERT_EQ(sub.status, 0) << sub.err;
  EXPECT_NE(sub.out.find("nothing to submit: of 2 runs, 2 done"), std::string::npos) << sub.out;
  EXPECT_EQ(nus("study = third"), (std::vector<std::string>{"0.2", "0.3"}));
}

TEST_F(CliCatalogTest, IdsAreHexPrefixesMeasureOptionsKeepTheirRangesAndACommandSaysWhatFailed) {
  write(std::string(kSmallBox) + "[material]\nmodel = \"elastic\"\n[stages.lowering]\nenabled = false\n");
  ASSERT_EQ(run({"run", path_, "--no-progress"}).status, 0);
  for (const char* pattern : {"%", "_", "a%", "0123456789abcdef0"}) {
    const Outcome o = run({"show", pattern});
    EXPECT_EQ(o.status, 2) << pattern;
    EXPECT_EQ(o.err,
              std::string("caldera: error: '") + pattern + "': expected a run id, or its first hex digits\n");
  }
  const Outcome none = run({"show", "ABCDEF"});  // hex, in either case, and no run begins so
  EXPECT_EQ(none.status, 2);
  EXPECT_EQ(none.err, "caldera: error: caldera.db: no run 'ABCDEF'\n");
  const Outcome count = run({"measure", "0", "--theta-count", "1000000000"});
  EXPECT_EQ(count.status, 2);
  EXPECT_NE(count.err.find("--theta-count: Value 1000000000 not in range 2 to 100000"), std::string::npos)
      << count.err;
  const Outcome share = run({"measure", "0", "--extent-fraction", "1"});
  EXPECT_EQ(share.status, 2);
  EXPECT_NE(share.err.find("--extent-fraction: expected a share between 0 and 1, both excluded, got '1'"),
            std::string::npos)
      << share.err;
  for (const char* delta : {"nan", "-1", "inf"}) {
    const Outcome d = run({"measure", "--runs", "", "--delta", delta});
    EXPECT_EQ(d.status, 2) << delta;
    EXPECT_NE(
        d.err.find(std::string("--delta: expected a displacement (m) of 0 or more, got '") + delta + "'"),
        std::string::npos)
        << d.err;
  }
  const Outcome file = run({"measure", "runs/none/results.h5"});
  EXPECT_EQ(file.status, 2);
  EXPECT_EQ(
      file.err,
      "caldera: error: runs/none/results.h5: no such results file (expected a results.h5 or a run id)\n");
  // A catalogue from a newer build: the query says the query failed, not a run.
  {
    catalog::Database db((dir_ / "caldera.db").string());
    db.exec("PRAGMA user_version = 999");
  }
  const Outcome newer = run({"query", ""});
  EXPECT_EQ(newer.status, 1);
  EXPECT_EQ(newer.err.rfind("caldera: query failed: caldera.db: the catalogue's schema is version 999", 0),
            0u)
      << newer.err;
  // A dry run refuses it too, rather than read cache hits from tables that may mean other things.
  const Outcome plan = run({"run", path_, "--dry-run"});
  EXPECT_EQ(plan.status, 1);
  EXPECT_EQ(plan.out, "");
  EXPECT_NE(plan.err.find("caldera.db: the catalogue's schema is version 999, newer than this build's"),
            std::string::npos)
      << plan.err;
}

TEST_F(CliCatalogTest, FourProcessesShareOneStudyAndRunEachRunOnce) {
  write_sweep();
  const std::vector<std::string> tags = {"p0", "p1", "p2", "p3"};
  std::vector<pid_t> pids;
  for (const std::string& tag : tags) pids.push_back(start({"run", path_}, tag));
  for (std::size_t k = 0; k < tags.size(); ++k) {
    int status = 0;
    ASSERT_EQ(waitpid(pids[k], &status, 0), pids[k]);
    const std::string err = slurp(capture_ / (tags[k] + ".err"));
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << err;
    EXPECT_EQ(err, "");  // no "database is locked"
  }
  const auto rows = runs_in_catalogue();
  ASSERT_EQ(rows.size(), 12u);
  for (const auto& [status, attempts] : rows) {
    EXPECT_EQ(status, "done");
    EXPECT_EQ(attempts, 1) << "a run executed twice";
  }
  // Every process reported all 12 runs, each executed here or by another (skipped or cached).
  std::size_t executed = 0;
  for (const std::string& tag : tags) {
    const std::string out = slurp(capture_ / (tag + ".out"));
    for (std::size_t at = out.find("\nstages  "); at != std::string::npos;
         at = out.find("\nstages  ", at + 1)) {
      ++executed;
    }
  }
  EXPECT_EQ(executed, 12u);
  // A second run of the study is all cache hits and executes nothing.
  const Outcome again = run({"run", path_});
  ASSERT_EQ(again.status, 0) << again.err;
  std::size_t hits = 0;
  for (std::size_t at = again.out.find("cache hit"); at != std::string::npos;
       at = again.out.find("cache hit", at + 1)) {
    ++hits;
  }
  EXPECT_EQ(hits, 12u);
  EXPECT_EQ(again.out.find("\nstages  "), std::string::npos);
}

TEST_F(CliCatalogTest, JobsRunsTheStudyInSeveralProcesses) {
  write_sweep();
  const Outcome o = run({"run", path_, "--jobs", "3"});
  ASSERT_EQ(o.status, 0) << o.err;
  const auto rows = runs_in_catalogue();
  ASSERT_EQ(rows.size(), 12u);
  for (const auto& [status, attempts] : rows) {
    EXPECT_EQ(status, "done");
    EXPECT_EQ(attempts, 1);
  }
  catalog::Database db((dir_ / "caldera.db").string());
  catalog::Statement q = db.prepare("SELECT count(DISTINCT pid) FROM runs");
  ASSERT_TRUE(q.step());
  EXPECT_GE(q.integer(0), 2) << "one process did everything";
}

/// A folder this process cannot write, for as long as it lives: a read-only tmpfs where the
/// tests run as root (whom file modes do not stop), the modes 0555 and 0444 otherwise.
class ReadOnlyFolder {
 public:
  /// Copies `files` into `folder` and makes it read-only; ok() is false where that cannot be done.
  ReadOnlyFolder(const fs::path& folder, const std::vector<fs::path>& files) : folder_(folder) {
    fs::create_directories(folder);
    if (geteuid() == 0) {
      mounted_ = std::system(("mount -t tmpfs tmpfs '" + folder.string() + "' 2>/dev/null").c_str()) == 0;
      if (!mounted_) return;
    }
    for (const fs::path& f : files) fs::copy_file(f, folder / f.filename());
    if (mounted_) {
      ok_ = std::system(("mount -o remount,ro '" + folder.string() + "' 2>/dev/null").c_str()) == 0;
    } else {
      for (const fs::path& f : files) fs::permissions(folder / f.filename(), fs::perms(0444));
      fs::permissions(folder, fs::perms(0555));
      ok_ = true;
    }
  }
  ~ReadOnlyFolder() {
    if (mounted_) {
      [[maybe_unused]] const int rc = std::system(("umount '" + folder_.string() + "'").c_str());
    } else {
      std::error_code ec;
      fs::permissions(folder_, fs::perms(0755), ec);
    }
  }
  bool ok() const { return ok_; }

 private:
  fs::path folder_;
  bool mounted_ = false, ok_ = false;
};

TEST_F(CliCatalogTest, TheReadingCommandsReadACatalogueThisProcessCannotWrite) {
  write(std::string(kSmallBox) + R"([study]
name = "two"
[material]
model = "elastic"
[stages.lowering]
enabled = false
[numerics]
threads = 1
[sweep]
material.E = [1.0e6, 2.0e6]
)");
  ASSERT_EQ(run({"run", path_}).status, 0);
  const Outcome mine = run({"query", "study = two", "--columns", "material.E"});
  ASSERT_EQ(mine.status, 0) << mine.err;
  const fs::path ro = root_ / "ro";
  const std::string db = (ro / "caldera.db").string();
  {
    ReadOnlyFolder folder(ro, {dir_ / "caldera.db"});
    if (!folder.ok())
      GTEST_SKIP() << "no read-only folder can be made here (neither a tmpfs mount nor file modes)";
    const std::string before = slurp(db);
    const Outcome q = run({"query", "study = two", "--columns", "material.E", "--catalog", db});
    EXPECT_EQ(q.status, 0) << q.err;
    EXPECT_EQ(q.out, mine.out);
    EXPECT_EQ(q.err, "");
    // A path SQLite's URIs would misread: "//x" is the authority x there, "%" an escape.
    const Outcome slashes = run({"query", "study = two", "--columns", "material.E", "--catalog", "/" + db});
    EXPECT_EQ(slashes.status, 0) << slashes.err;
    EXPECT_EQ(slashes.out, mine.out);
    const Outcome st = run({"status", "two", "--catalog", db});
    EXPECT_EQ(st.status, 0) << st.err;
    EXPECT_NE(st.out.find("2 runs: 2 done"), std::string::npos) << st.out;
    // A command that writes says so, before it starts anything.
    const Outcome w = run({"run", path_, "--catalog", db});
    EXPECT_EQ(w.status, 2);
    EXPECT_EQ(w.err.rfind("caldera: error: " + db + ": cannot write the catalogue here (", 0), 0u) << w.err;
    EXPECT_NE(
        w.err.find("), and this command writes to it; give --catalog a file in a folder you can write\n"),
        std::string::npos)
        << w.err;
    EXPECT_EQ(slurp(db), before);
    EXPECT_EQ(listing(ro), (std::vector<fs::path>{ro / "caldera.db"}));
  }
  // A catalogue left with a write-ahead log but no -shm file (its writer died, or it was copied
  // while open) cannot be read without creating that file, and is refused rather than read as
  // its last checkpoint left it.
  fs::remove_all(ro);
  {
    catalog::Database open((dir_ / "caldera.db").string());
    open.exec(
        "PRAGMA wal_autocheckpoint = 0; UPDATE runs SET error = 'x' WHERE 0; "
        "INSERT INTO study_runs (study, run_id) SELECT 'three', id FROM runs");
    ASSERT_GT(fs::file_size(dir_ / "caldera.db-wal"), 0u);
    ReadOnlyFolder folder(ro, {dir_ / "caldera.db", dir_ / "caldera.db-wal"});
    ASSERT_TRUE(folder.ok());
    const Outcome q = run({"query", "study = three", "--catalog", db});
    EXPECT_EQ(q.status, 2);
    EXPECT_EQ(q.err,
              "caldera: error: " + db + ": a write-ahead log (" + db +
                  "-wal) is left beside the catalogue without its -shm file, by a process that did not "
                  "close it, and reading it would create that file; a caldera command that may write the "
                  "catalogue (such as `caldera status`, run by its owner) recovers it\n");
  }
  // With its -shm file beside it, as while its writer has it open, the log is read too.
  fs::remove_all(ro);
  {
    catalog::Database open((dir_ / "caldera.db").string());
    open.exec(
        "PRAGMA wal_autocheckpoint = 0; INSERT INTO study_runs (study, run_id) SELECT 'four', id FROM runs");
    ReadOnlyFolder folder(ro, {dir_ / "caldera.db", dir_ / "caldera.db-wal", dir_ / "caldera.db-shm"});
    ASSERT_TRUE(folder.ok());
    const Outcome q = run({"query", "study = four", "--catalog", db});
    EXPECT_EQ(q.status, 0) << q.err;
    EXPECT_EQ(std::count(q.out.begin(), q.out.end(), '\n'), 3) << q.out;  // the header and both runs
  }
}

// --jobs shares the cores: a run left at numerics.threads = 0 (every core) gets cores / jobs
// threads in each worker, as the catalogue's provenance records; unless OMP_NUM_THREADS is set,
// which the workers then keep.
TEST_F(CliCatalogTest, JobsShareTheCoresAmongTheWorkers) {
  write(std::string(kSmallBox) + R"([material]
model = "elastic"
[stages.lowering]
enabled = false
[sweep]
material.E = [1.0e6, 2.0e6, 3.0e6, 4.0e6]
)");
  const Outcome o = run({"run", path_, "--jobs", "2"});
  ASSERT_EQ(o.status, 0) << o.err;
  const int expected = std::getenv("OMP_NUM_THREADS") != nullptr ? omp_get_max_threads()
                                                                 : std::max(1, omp_get_num_procs() / 2);
  catalog::Database db((dir_ / "caldera.db").string());
  catalog::Statement q = db.prepare("SELECT threads FROM runs ORDER BY id");
  int rows = 0;
  while (q.step()) {
    EXPECT_EQ(q.integer(0), expected);
    ++rows;
  }
  EXPECT_EQ(rows, 4);
  // Run again, with one more point: the four done before are cache hits, the new one is not.
  write(std::string(kSmallBox) + R"([material]
model = "elastic"
[stages.lowering]
enabled = false
[sweep]
material.E = [1.0e6, 2.0e6, 3.0e6, 4.0e6, 5.0e6]
)");
  const Outcome again = run({"run", path_, "--jobs", "2", "--format", "json"});
  ASSERT_EQ(again.status, 0) << again.err;
  const json runs = json::parse(again.out);
  ASSERT_EQ(runs.size(), 5u) << again.out;
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(runs[k]["cache_hit"], k < 4) << k;
}

// The first run takes a few seconds; the other five fail within a few steps (the time step far
// too large), so one worker fails them all while the other is still on the first. That one then
// comes to five failed runs: without --failed-since it would take each again, as a rerun does.
TEST_F(CliCatalogTest, JobsLeaveARunThatOneWorkerFailedToThatFailure) {
  // The sand of the lowering tests: an elastic soil over the opening trapdoor would pull it up
  // and fail the 'trapdoor in tension' check.
  write(std::string(kSmallBox) + R"([material]
model = "drucker-prager"
[numerics]
threads = 1
[stages.lowering]
speed = 0.01
delta_max = 0.006
[[sweep.zip]]
numerics.cfl = [0.1, 3.0, 3.0, 3.0, 3.0, 3.0]
material.E = [1.0e6, 2.0e6, 3.0e6, 4.0e6, 5.0e6, 6.0e6]
)");
  const Outcome o = run({"run", path_, "--jobs", "2"});
  EXPECT_NE(o.status, 0);
  EXPECT_NE(o.err.find("5 of 6 runs failed"), std::string::npos) << o.err;
  catalog::Database db((dir_ / "caldera.db").string());
  catalog::Statement q = db.prepare(
      "SELECT r.status, r.attempts FROM runs r JOIN parameters p ON p.run_id = r.id "
      "WHERE p.key = 'numerics.cfl' ORDER BY p.value, r.id");
  std::vector<std::pair<std::string, std::int64_t>> rows;
  while (q.step()) rows.emplace_back(q.text(0), q.integer(1));
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[0], (std::pair<std::string, std::int64_t>{"done", 1}));
  for (std::size_t k = 1; k < rows.size(); ++k) {
    EXPECT_EQ(rows[k].first, "failed");
    EXPECT_EQ(rows[k].second, 1) << "a worker retried a run its sibling had failed";
  }
  // `show` of the failed run names what it wrote; of the done one, its progress is all of it.
  for (const char* status : {"failed", "done"}) {
    catalog::Statement id = db.prepare("SELECT id FROM runs WHERE status = ?1 LIMIT 1");
    id.bind(1, std::string(status));
    ASSERT_TRUE(id.step());
    const Outcome s = run({"show", id.text(0)});
    ASSERT_EQ(s.status, 0) << s.err;
    const std::string results = "runs/" + id.text(0) + "/results.h5 (what the run wrote before it stopped";
    if (std::string(status) == "failed") {
      EXPECT_NE(s.out.find(results), std::string::npos) << s.out;
      EXPECT_NE(s.out.find("load curve: 0 samples (a run's is catalogued once it is done)"),
                std::string::npos);
    } else {
      EXPECT_EQ(s.out.find(results), std::string::npos) << s.out;
      EXPECT_NE(s.out.find("  fraction       1.0\n"), std::string::npos) << s.out;
      EXPECT_EQ(s.out.find("  stage "), std::string::npos) << s.out;
    }
  }
  // A later invocation takes the failed runs again (they resume from their checkpoints).
  const Outcome again = run({"run", path_});
  EXPECT_NE(again.status, 0);
  for (const auto& [status, attempts] : runs_in_catalogue()) EXPECT_EQ(attempts, status == "done" ? 1 : 2);
}

// A refusal to run over another attempt's finished results, and a run's failure, are told once,
// by the --jobs process, from the catalogue: its workers leave them to it.
TEST_F(CliCatalogTest, JobsSayARefusalAndTellAFailureOnce) {
  write(std::string(kSmallBox) + R"([material]
model = "drucker-prager"
[numerics]
threads = 1
[stages.lowering]
speed = 0.01
delta_max = 0.002
[[sweep.zip]]
numerics.cfl = [0.1, 3.0]
material.E = [1.0e6, 2.0e6]
)");
  // The first point finishes without a catalogue; the second fails (the step far too large).
  const Outcome none = run({"run", path_, "--catalog", "none"});
  ASSERT_EQ(none.status, 1) << none.err;
  const Outcome o = run({"run", path_, "--jobs", "2"});
  EXPECT_EQ(o.status, 1);
  const auto count = [&](const std::string& text) {
    std::size_t n = 0;
    for (std::size_t at = o.err.find(text); at != std::string::npos; at = o.err.find(text, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("holds the finished results of run "), 1u) << o.err;
  EXPECT_EQ(count("has no attempt of it; nothing was run or overwritten"), 1u) << o.err;
  EXPECT_EQ(count("2 of 2 runs failed"), 1u) << o.err;  // the refusal and the failed point, told once
  // The refusal is in the catalogue: failed, with no attempt, and refused again the next time.
  const Outcome st = run({"status"});
  EXPECT_NE(st.out.find("  failed  0  "), std::string::npos) << st.out;
  EXPECT_NE(st.out.find("  failed  1  "), std::string::npos) << st.out;
  const Outcome again = run({"run", path_});
  EXPECT_EQ(again.status, 1);
  EXPECT_NE(again.err.find("holds the finished results of run "), std::string::npos) << again.err;
}

// A run directory whose lock cannot be taken (here a folder where the lock file goes; an
// unwritable run directory does the same for another user) fails the run before its attempt:
// catalogued failed with the reason, and a sweep's other runs go on.
TEST_F(CliCatalogTest, ARunDirectoryThatCannotBeLockedFailsTheRunInTheCatalogue) {
  write(std::string(kSmallBox) + R"([material]
model = "elastic"
[stages.lowering]
enabled = false
[numerics]
threads = 1
[sweep]
material.E = [1.0e6, 2.0e6]
)");
  const Outcome plan = run({"run", path_, "--dry-run", "--format", "json"});
  ASSERT_EQ(plan.status, 0) << plan.err;
  const std::string id = json::parse(plan.out)[0]["id"];
  fs::create_directories(dir_ / "runs" / id / ".lock");
  const Outcome o = run({"run", path_});
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("runs/" + id + "/.lock: cannot open the run's lock file: Is a directory"),
            std::string::npos)
      << o.err;
  EXPECT_NE(o.err.find("1 of 2 runs failed"), std::string::npos) << o.err;
  std::vector<std::pair<std::string, std::int64_t>> got = runs_in_catalogue();
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, (std::vector<std::pair<std::string, std::int64_t>>{{"done", 1}, {"failed", 0}}));
  const Outcome show = run({"show", id});
  EXPECT_NE(show.out.find("cannot open the run's lock file"), std::string::npos) << show.out;
  EXPECT_TRUE(std::regex_search(show.out, std::regex("\n  stages\\.lowering\\.enabled +false\n")))
      << show.out;
  // As JSON the sweep's array holds both: the finished run, and the other with why it did not run.
  const Outcome j = run({"run", path_, "--format", "json"});
  EXPECT_EQ(j.status, 1);
  const json runs = json::parse(j.out);
  ASSERT_EQ(runs.size(), 2u) << j.out;
  EXPECT_EQ(runs[0]["id"], id);
  EXPECT_EQ(runs[0]["status"], "not run");
  EXPECT_EQ(runs[0]["swept"], json({{"material.E", 1.0e6}}));
  EXPECT_NE(runs[0]["error"].get<std::string>().find("cannot open the run's lock file"), std::string::npos);
  EXPECT_EQ(runs[1]["status"], "done");
  EXPECT_EQ(runs[1]["cache_hit"], true);
  EXPECT_TRUE(runs[1]["metrics"].contains("F0"));
  // A run another live process holds is only reported: its row is that process's to write.
  {
    catalog::Database db((dir_ / "caldera.db").string());
    catalog::Statement u = db.prepare(
        "UPDATE runs SET status = 'running', host = ?2, pid = ?3, heartbeat_at = ?4 WHERE id = ?1");
    u.bind(1, id)
        .bind(2, catalog::this_host())
        .bind(3, static_cast<std::int64_t>(getpid()))
        .bind(4, catalog::utc_now());
    u.run();
  }
  EXPECT_EQ(run({"run", path_}).status, 1);
  got = runs_in_catalogue();
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, (std::vector<std::pair<std::string, std::int64_t>>{{"done", 1}, {"running", 0}}));
}

// A Slurm task (here run by hand) refuses a directory where a run finished without it.
TEST_F(CliCatalogTest, ATaskDoesNotRunOverWhatARunLeft) {
  write(std::string(kSmallBox) + "[material]\nmodel = \"elastic\"\n[stages.lowering]\nenabled = false\n");
  const Outcome first = run({"run", path_, "--catalog", "none", "--format", "json"});
  ASSERT_EQ(first.status, 0) << first.err;
  const std::string id = json::parse(first.out)["id"];
  const fs::path results = dir_ / "runs" / id / "results.h5";
  const std::string finished = slurp(results);
  const Outcome task = run({"task", "runs/" + id});
  EXPECT_EQ(task.status, 1);
  EXPECT_NE(task.err.find("runs/" + id + "/results.h5 holds the finished results of run " + id +
                          ", and no task has recorded an attempt of it there"),
            std::string::npos)
      << task.err;
  EXPECT_EQ(slurp(results), finished);
  EXPECT_FALSE(fs::exists(dir_ / "runs" / id / "state.json"));
}

// A stop signal sent to the --jobs process alone (`kill PID`, a scheduler's SIGTERM) reaches the
// workers: they checkpoint and stop, rather than finishing the study unseen.
TEST_F(CliCatalogTest, JobsHandAStopSignalToTheWorkers) {
  write(std::string(kSmallBox) + R"([material]
model = "drucker-prager"
[numerics]
threads = 1
[stages.lowering]
speed = 0.01
delta_max = 0.05
[sweep]
material.psi0 = [5.0, 10.0]
)");
  const pid_t pid = start({"run", path_, "--jobs", "2"}, "jobs");
  ASSERT_TRUE(wait_until_running(2)) << slurp(capture_ / "jobs.err");
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 128 + SIGTERM);
  const std::string err = slurp(capture_ / "jobs.err");
  EXPECT_NE(err.find("interrupted by SIGTERM; the worker processes checkpointed their runs"),
            std::string::npos)
      << err;
  const auto rows = runs_in_catalogue();
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& [status, attempts] : rows) EXPECT_EQ(status, "interrupted") << err;
}

TEST_F(CliCatalogTest, ARunKilledMidwayIsTakenOverByTheNextProcess) {
  write(std::string(kSmallBox) + R"([material]
model = "drucker-prager"
E = 1.0e6
[stages.lowering]
speed = 0.01
delta_max = 0.003
[numerics]
threads = 1
)");
  const pid_t pid = start({"run", path_}, "killed");
  // Wait until the run is catalogued as running, then kill it without warning.
  ASSERT_TRUE(wait_until_running(1)) << slurp(capture_ / "killed.err");
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  ASSERT_EQ(runs_in_catalogue()[0].first, "running");  // what it left: a run whose pid is gone

  const Outcome o = run({"run", path_});
  ASSERT_EQ(o.status, 0) << o.err;
  const auto rows = runs_in_catalogue();
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].first, "done");
  EXPECT_EQ(rows[0].second, 2);  // the killed attempt, then this one
}


// --- checkpoints and resume -------------------------------------------------------------------

class CliResumeTest : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    write(testing::kLowering);
    const Outcome o = run({"run", path_, "--catalog", "none", "--output", "straight", "--format", "json"});
    ASSERT_EQ(o.status, 0) << o.err;
    straight_ = json::parse(o.out);
    id_ = straight_["id"];
    run_dir_ = dir_ / "runs" / id_;
  }

  /// The run's checkpoints, oldest first.
  std::vector<std::string> checkpoints() {
    std::vector<std::string> out;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(run_dir_ / "checkpoints", ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("ckpt_", 0) == 0 && e.path().extension() == ".h5") out.push_back(e.path().string());
    }
    std::sort(out.begin(), out.end());
    return out;
  }

  /// Waits (up to 60 s) until `ready` holds, polling every `micros`; false when `pid` ended first.
  bool wait_for(pid_t pid, const std::function<bool()>& ready, int micros = 2000) {
    for (long waited = 0; waited < 60'000'000L; waited += micros) {
      if (ready()) return true;
      if (waitpid(pid, nullptr, WNOHANG) == pid) return false;
      usleep(static_cast<useconds_t>(micros));
    }
    return false;
  }

  bool has_checkpoint_of_stage(const std::string& stage) {
    for (const std::string& c : checkpoints())
      if (c.substr(c.size() - 5, 2) == stage) return true;
    return false;
  }

  std::string catalogued(const std::string& column) {
    catalog::Database db((dir_ / "caldera.db").string());
    catalog::Statement q = db.prepare("SELECT " + column + " FROM runs WHERE id = ?1");
    q.bind(1, id_);
    return q.step() ? catalog::display(q.value(0)) : "(absent)";
  }

  std::string results_status() {
    const std::string path = (run_dir_ / "results.h5").string();
    const io::Handle f = io::open_file_read(path);
    return io::read_string_attribute(f.get(), "status", path);
  }

  /// The finished run matches the uninterrupted one: every results dataset and every metric
  /// but the timings, bit for bit.
  void expect_same_as_straight(const std::string& report) {
    EXPECT_EQ(testing::h5_results((run_dir_ / "results.h5").string()),
              testing::h5_results((dir_ / "straight" / "results.h5").string()));
    const json got = json::parse(report);
    for (const auto& [name, value] : straight_["metrics"].items()) {
      if (testing::timing_metric(name)) continue;
      EXPECT_EQ(got["metrics"][name].get<double>(), value.get<double>()) << name;
    }
    EXPECT_EQ(got["load_curve"], straight_["load_curve"]);
  }

  /// Changes material.E in the run's run.toml (another run's parameters), and returns its text
  /// as it was.
  std::string edit_run_study() {
    const fs::path study = run_dir_ / "run.toml";
    const std::string kept = slurp(study);
    const std::size_t at = kept.find("\nmaterial.E = ");
    EXPECT_NE(at, std::string::npos) << kept;
    std::ofstream(study, std::ios::trunc)
        << kept.substr(0, at) << "\nmaterial.E = 2.5e6\n# was " << kept.substr(at + 1);
    return kept;
  }

  json straight_;
  std::string id_;
  fs::path run_dir_;
};

TEST_F(CliResumeTest, SigtermCheckpointsAndTheNextRunResumesToTheSameBytes) {
  const pid_t pid = start({"run", path_, "--format", "json"}, "first");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("01"); })) << slurp(capture_ / "first.err");
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 128 + SIGTERM);
  const std::string err = slurp(capture_ / "first.err");
  EXPECT_NE(err.find("caldera: interrupted by SIGTERM at step "), std::string::npos) << err;
  EXPECT_NE(err.find(" in stage lowering; checkpoint runs/" + id_ + "/checkpoints/ckpt_"), std::string::npos) << err;
  EXPECT_EQ(slurp(capture_ / "first.out"), "");  // no metrics from an unfinished run
  EXPECT_EQ(catalogued("status"), "interrupted");
  EXPECT_NE(catalogued("error").find("interrupted by SIGTERM"), std::string::npos);
  EXPECT_EQ(results_status(), "interrupted");
  EXPECT_LE(checkpoints().size(), 2u);  // output.checkpoints_kept
  {
    // A record of a checkpoint gone from the folder, as a build that removed the old files
    // before it recorded the new one could leave after a kill: the next save drops it.
    catalog::Database db((dir_ / "caldera.db").string());
    catalog::Statement add = db.prepare(
        "INSERT INTO checkpoints (run_id, path, step, sha256, created_at) VALUES (?1, ?2, 1, 'x', 'now')");
    add.bind(1, id_).bind(2, "runs/" + id_ + "/checkpoints/ckpt_000000000001_01.h5").run();
  }

  const Outcome o = run({"run", path_, "--format", "json"});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.err.find("caldera: " + id_ + ": resuming from runs/" + id_ + "/checkpoints/ckpt_"), std::string::npos)
      << o.err;
  EXPECT_NE(o.err.find("(stage lowering, step "), std::string::npos) << o.err;
  expect_same_as_straight(o.out);
  EXPECT_EQ(catalogued("status"), "done");
  EXPECT_EQ(catalogued("attempts"), "2");
  EXPECT_EQ(results_status(), "done");
  // The catalogue records exactly the checkpoints on disk, with their digests.
  catalog::Database db((dir_ / "caldera.db").string());
  catalog::Statement q = db.prepare("SELECT path, sha256 FROM checkpoints WHERE run_id = ?1 ORDER BY path");
  q.bind(1, id_);
  std::vector<std::string> recorded;
  while (q.step()) {
    recorded.push_back((dir_ / q.text(0)).string());
    EXPECT_EQ(q.text(1) + "\n", slurp(dir_ / (q.text(0) + ".sha256")));
  }
  EXPECT_EQ(recorded, checkpoints());
}

TEST_F(CliResumeTest, SigkillAtSeveralMomentsLosesNothing) {
  // 1: inside the geostatic stage.
  pid_t pid = start({"run", path_, "--format", "json"}, "k1");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("00"); }, 200));
  kill(pid, SIGKILL);
  wait_exit(pid);
  EXPECT_EQ(catalogued("status"), "running");  // what a kill leaves: a run whose process is gone

  // 2: in the middle of writing a checkpoint, which the test hook holds under its temporary
  // name for 300 ms before committing it.
  pid = start({"run", path_, "--format", "json"}, "k2", 0, {{"CALDERA_TEST_COMMIT_DELAY_MS", "300"}});
  bool mid_write = false;
  const auto writing = [&] {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(run_dir_ / "checkpoints", ec)) {
      if (e.path().extension() == ".tmp" && e.path().filename().string().rfind("ckpt_", 0) == 0) return true;
    }
    return false;
  };
  // A kill may have left a temporary file behind: look only once this attempt has resumed (and
  // removed it).
  ASSERT_TRUE(wait_for(pid, [&] { return slurp(capture_ / "k2.err").find("resuming from") != std::string::npos; }, 200))
      << slurp(capture_ / "k2.err");
  mid_write = wait_for(pid, writing, 1000);
  kill(pid, SIGKILL);
  wait_exit(pid);
  EXPECT_TRUE(mid_write) << "never caught a checkpoint being written";

  // 3: inside the lowering, once the first snapshot is in the results file.
  pid = start({"run", path_, "--format", "json"}, "k3");
  ASSERT_TRUE(wait_for(pid, [&] {
    try {
      const std::string path = (run_dir_ / "results.h5").string();
      const io::Handle f = io::open_file_read(path);
      return io::has_link(f.get(), "snapshots/0000");
    } catch (const std::exception&) {
      return false;
    }
  }));
  kill(pid, SIGKILL);
  wait_exit(pid);

  const Outcome o = run({"run", path_, "--format", "json"});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.err.find("resuming from"), std::string::npos) << o.err;
  expect_same_as_straight(o.out);
  EXPECT_EQ(catalogued("attempts"), "4");
}

// Two catalogues beside one runs/ folder share the run directories. The one that never ran a
// run resumes the other's checkpoints of it, rather than deleting them, and never runs over its
// finished results; nor does a run without a catalogue.
TEST_F(CliResumeTest, AnotherCatalogueResumesTheCheckpointsAndKeepsTheFinishedResults) {
  const pid_t pid = start({"run", path_, "--catalog", "a.db"}, "a");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("01"); })) << slurp(capture_ / "a.err");
  kill(pid, SIGTERM);
  ASSERT_EQ(wait_exit(pid), 128 + SIGTERM);

  const Outcome b = run({"run", path_, "--catalog", "b.db", "--format", "json"});
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_NE(b.err.find("caldera: " + id_ + ": resuming from runs/" + id_ + "/checkpoints/ckpt_"),
            std::string::npos)
      << b.err;
  expect_same_as_straight(b.out);

  const std::string finished = slurp(run_dir_ / "results.h5");
  const Outcome plan = run({"run", path_, "--catalog", "c.db", "--dry-run"});
  ASSERT_EQ(plan.status, 0) << plan.err;
  EXPECT_NE(plan.out.find("1 run of " + path_ + ", 0 to execute"), std::string::npos) << plan.out;
  EXPECT_NE(
      plan.out.find("(would be refused without --fresh: runs/" + id_ + "/results.h5 holds the finished"),
      std::string::npos)
      << plan.out;
  for (const std::vector<std::string>& other :
       {std::vector<std::string>{"--catalog", "c.db"}, std::vector<std::string>{"--catalog", "none"}}) {
    std::vector<std::string> args = {"run", path_};
    args.insert(args.end(), other.begin(), other.end());
    const Outcome o = run(args);
    EXPECT_EQ(o.status, 1) << other[1];
    EXPECT_NE(o.err.find("runs/" + id_ + "/results.h5 holds the finished results of run " + id_),
              std::string::npos)
        << o.err;
    EXPECT_NE(o.err.find("nothing was run or overwritten"), std::string::npos) << o.err;
    EXPECT_EQ(slurp(run_dir_ / "results.h5"), finished) << other[1];
  }
  // The catalogue that was interrupted resumes the run's newest checkpoint, to the same bytes.
  const Outcome a = run({"run", path_, "--catalog", "a.db", "--format", "json"});
  ASSERT_EQ(a.status, 0) << a.err;
  expect_same_as_straight(a.out);
}

// A resumed attempt on another thread count: the same bytes, and the results file says which
// thread count finished it, as its metrics do.
TEST_F(CliResumeTest, AResumeOnOtherThreadsRecordsThemInTheResultsFile) {
  const pid_t pid = start({"run", path_}, "first");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("01"); })) << slurp(capture_ / "first.err");
  kill(pid, SIGTERM);
  ASSERT_EQ(wait_exit(pid), 128 + SIGTERM);
  const Outcome o = run({"run", path_, "--format", "json", "--set", "numerics.threads=2"});
  ASSERT_EQ(o.status, 0) << o.err;
  auto resumed = testing::h5_results((run_dir_ / "results.h5").string());
  auto straight = testing::h5_results((dir_ / "straight" / "results.h5").string());
  ASSERT_EQ(resumed.erase("metrics/threads"), 1u);
  ASSERT_EQ(straight.erase("metrics/threads"), 1u);
  EXPECT_EQ(resumed, straight);
  EXPECT_EQ(json::parse(o.out)["metrics"]["threads"].get<double>(), 2.0);
  std::int64_t threads = 0;
  for (const auto& [key, value] : io::read_parameters((run_dir_ / "results.h5").string()))
    if (key == "numerics.threads") threads = std::get<std::int64_t>(value);
  EXPECT_EQ(threads, 2);
}

// A folder that holds another run's results is not written over, with a catalogue or without.
TEST_F(CliResumeTest, AnotherRunsResultsAreNotRunOver) {
  const std::string finished = slurp(dir_ / "straight" / "results.h5");
  for (const char* catalogue : {"none", "c.db"}) {
    const Outcome o = run({"run", path_, "--catalog", catalogue, "--output", "straight", "--set",
                           "stages.lowering.delta_max=0.002"});
    EXPECT_EQ(o.status, 1) << catalogue;
    EXPECT_NE(
        o.err.find("straight/results.h5 holds the results of another run, " + id_ + " (done), not of run "),
        std::string::npos)
        << o.err;
    EXPECT_EQ(slurp(dir_ / "straight" / "results.h5"), finished) << catalogue;
  }
}

// A folder another process is running another run in (two studies given one --output DIR):
// this run is refused with the reason, not skipped as if it were running there itself.
// The holder says whose run it is in the lock file; one of an earlier build names none, and
// the results file there says it instead.
TEST_F(CliResumeTest, AFolderInUseByAnotherRunIsRefused) {
  const std::string finished = slurp(dir_ / "straight" / "results.h5");
  for (const std::string named : {"", "0123456789abcdef"}) {
    DirectoryLock holder;  // stands for the process running a run in straight/
    ASSERT_TRUE(holder.take((dir_ / "straight").string(), named));
    const Outcome o = run({"run", path_, "--catalog", "c.db", "--output", "straight", "--set",
                           "stages.lowering.delta_max=0.002"});
    EXPECT_EQ(o.status, 1) << named;
    EXPECT_NE(o.err.find("straight is the run directory of another run, " + (named.empty() ? id_ : named) +
                         ", which another process is running there; nothing was run"),
              std::string::npos)
        << o.err << o.out;
    EXPECT_EQ(slurp(dir_ / "straight" / "results.h5"), finished);
  }
  // Just started: the holder has named its run, and written nothing else yet. Without a
  // catalogue the lock is all there is to go by, and it says the same.
  fs::create_directories(dir_ / "fresh");
  DirectoryLock holder;
  ASSERT_TRUE(holder.take((dir_ / "fresh").string(), id_));
  for (const char* catalogue : {"c.db", "none"}) {
    const Outcome o = run({"run", path_, "--catalog", catalogue, "--output", "fresh", "--set",
                           "stages.lowering.delta_max=0.002"});
    EXPECT_EQ(o.status, 1) << catalogue;
    EXPECT_NE(o.err.find("fresh is the run directory of another run, " + id_), std::string::npos)
        << o.err << o.out;
    EXPECT_EQ(listing(dir_ / "fresh"), std::vector<fs::path>{dir_ / "fresh" / ".lock"})
        << "it wrote into the folder";
  }
}

// A process that locks a folder for a moment to look at it (here for another run) is waited
// for: the run then takes the folder and runs.
TEST_F(CliResumeTest, AFolderLockedForAMomentIsWaitedFor) {
  fs::create_directories(dir_ / "peeked");
  auto peek = std::make_unique<DirectoryLock>();
  ASSERT_TRUE(peek->take((dir_ / "peeked").string(), "0123456789abcdef"));
  std::thread let_go([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    peek.reset();
  });
  const Outcome o = run(
      {"run", path_, "--catalog", "c.db", "--output", "peeked", "--set", "stages.lowering.delta_max=0.002"});
  let_go.join();
  EXPECT_EQ(o.status, 0) << o.err;
  EXPECT_TRUE(fs::exists(dir_ / "peeked" / "results.h5"));
  EXPECT_EQ(DirectoryLock::holder((dir_ / "peeked").string()), "") << "the run kept its name there";
}

// A Slurm task (here run by hand) in a directory where a `caldera run` was interrupted resumes
// its checkpoints, to the same bytes, rather than starting over.
TEST_F(CliResumeTest, ATaskResumesWhatAnInterruptedRunLeft) {
  const pid_t pid = start({"run", path_}, "first");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("01"); })) << slurp(capture_ / "first.err");
  kill(pid, SIGTERM);
  ASSERT_EQ(wait_exit(pid), 128 + SIGTERM);
  const Outcome task = run({"task", "runs/" + id_});
  ASSERT_EQ(task.status, 0) << task.err;
  EXPECT_NE(task.err.find("caldera: " + id_ + ": resuming from runs/" + id_ + "/checkpoints/ckpt_"),
            std::string::npos)
      << task.err;
  EXPECT_EQ(testing::h5_results((run_dir_ / "results.h5").string()),
            testing::h5_results((dir_ / "straight" / "results.h5").string()));
}

TEST_F(CliResumeTest, ResumeContinuesOneRunByItsId) {
  const pid_t pid = start({"run", path_, "--format", "json"}, "first");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("01"); }));
  kill(pid, SIGINT);
  EXPECT_EQ(wait_exit(pid), 128 + SIGINT);
  EXPECT_EQ(catalogued("status"), "interrupted");
  // An id is hex: a pattern is no prefix of one.
  for (const std::string& pattern :
       {std::string("%"), id_.substr(0, 2) + "_" + id_.substr(3, 2), std::string()}) {
    const Outcome wrong = run({"resume", pattern});
    EXPECT_EQ(wrong.status, 2) << pattern;
    EXPECT_EQ(wrong.err, "caldera: error: '" + pattern + "': expected a run id, or its first hex digits\n");
  }
  // The run's study file, changed after the run began, would start another run: refused, and
  // nothing is catalogued.
  const fs::path study = run_dir_ / "run.toml";
  const std::string kept = edit_run_study();
  const Outcome edited = run({"resume", id_.substr(0, 6)});
  EXPECT_EQ(edited.status, 2);
  EXPECT_NE(edited.err.find("run.toml: its parameters are now those of run "), std::string::npos)
      << edited.err;
  EXPECT_NE(edited.err.find(", not of run " + id_ + " (the file was changed after the run began)"),
            std::string::npos)
      << edited.err;
  {
    catalog::Database db((dir_ / "caldera.db").string());
    catalog::Statement n = db.prepare("SELECT count(*) FROM runs");
    ASSERT_TRUE(n.step());
    EXPECT_EQ(n.integer(0), 1);
  }
  std::ofstream(study, std::ios::trunc) << kept;
  const Outcome o = run({"resume", id_.substr(0, 6), "--format", "json"});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.err.find("resuming from"), std::string::npos) << o.err;
  expect_same_as_straight(o.out);
  EXPECT_EQ(catalogued("status"), "done");
  const Outcome again = run({"resume", id_});
  EXPECT_EQ(again.status, 2);
  EXPECT_EQ(again.err, "caldera: error: caldera.db: run " + id_ + " is done; nothing to resume\n");
}

TEST_F(CliResumeTest, ARunGivenAnotherOutputGoesOnWhereItsCheckpointsAre) {
  const pid_t pid = start({"run", path_, "--format", "json"}, "first");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("01"); }));
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 128 + SIGTERM);
  // The same study again, with its results asked for elsewhere: the last attempt's work is not
  // left behind, and the catalogue names where the run is, from anywhere.
  const Outcome o = run({"run", path_, "--output", "elsewhere", "--format", "json"});
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string there = (fs::absolute(run_dir_)).lexically_normal().string();
  EXPECT_NE(o.err.find("caldera: " + id_ + ": its last attempt left its checkpoints in " + there +
                       "; it goes on there, not in elsewhere"),
            std::string::npos)
      << o.err;
  EXPECT_NE(o.err.find(id_ + ": resuming from " + there + "/checkpoints/ckpt_"), std::string::npos) << o.err;
  expect_same_as_straight(o.out);
  EXPECT_FALSE(fs::exists(dir_ / "elsewhere"));
  EXPECT_EQ(catalogued("run_dir"), there);
  EXPECT_EQ(catalogued("results_file"), there + "/results.h5");
  catalog::Database db((dir_ / "caldera.db").string());
  catalog::Statement q = db.prepare("SELECT path FROM checkpoints WHERE run_id = ?1 ORDER BY path");
  q.bind(1, id_);
  std::vector<std::string> recorded;
  while (q.step()) recorded.push_back(q.text(0));
  EXPECT_EQ(recorded, checkpoints());  // the files on disk, each recorded once, by the new name
}

TEST_F(CliResumeTest, AnotherOutputStartsOverWhereTheLastAttemptLeftNothingAndTheRowSaysSo) {
  const pid_t pid = start({"run", path_, "--format", "json"}, "first");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("01"); }));
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 128 + SIGTERM);
  fs::remove_all(run_dir_);  // its folder gone (deleted, or on a disk not mounted now)
  const Outcome o = run({"run", path_, "--output", "elsewhere", "--format", "json"});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.err.find(id_ + ": no usable checkpoint; starting from the first stage"), std::string::npos)
      << o.err;
  EXPECT_EQ(catalogued("run_dir"), "elsewhere");
  EXPECT_EQ(catalogued("results_file"), "elsewhere/results.h5");
  catalog::Database db((dir_ / "caldera.db").string());
  catalog::Statement q = db.prepare("SELECT path FROM checkpoints WHERE run_id = ?1");
  q.bind(1, id_);
  while (q.step()) EXPECT_EQ(q.text(0).rfind("elsewhere/checkpoints/", 0), 0u) << q.text(0);
}

TEST_F(CliResumeTest, ResumeFromAnotherFolderFindsTheRunBesideTheCatalogue) {
  const pid_t pid = start({"run", path_, "--format", "json"}, "first");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("01"); }));
  kill(pid, SIGINT);
  EXPECT_EQ(wait_exit(pid), 128 + SIGINT);
  const fs::path home = dir_;
  fs::create_directories(home / "sub");
  dir_ = home / "sub";  // where the next command runs
  const Outcome o = run({"resume", id_.substr(0, 6), "--catalog", "../caldera.db", "--format", "json"});
  dir_ = home;
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(
      o.err.find("resuming from " + fs::absolute(run_dir_).lexically_normal().string() + "/checkpoints/"),
      std::string::npos)
      << o.err;
  expect_same_as_straight(o.out);
  EXPECT_TRUE(fs::is_empty(home / "sub"));
  EXPECT_EQ(catalogued("status"), "done");
}

// A task's study file edited after the run was submitted would run another run in this one's
// folder: refused, and the folder's record left as it was.
// HDF5 does not give back the space of what a change deletes, so a results file edited at each
// resume (the snapshots past the checkpoint, the load curve written at the stop) grew with every
// stop; under Slurm's requeues without bound. A resume builds it anew.
TEST_F(CliResumeTest, StopsAndResumesDoNotGrowTheResultsFile) {
  for (int k = 0; k < 5; ++k) {
    const std::vector<std::string> before = checkpoints();
    const pid_t pid = start({"run", path_}, "attempt");
    // Stopped once it has written a checkpoint of its own, so that each attempt gets further.
    const bool saved = wait_for(pid, [&] {
      const std::vector<std::string> now = checkpoints();
      return !now.empty() && (before.empty() || now.back() != before.back());
    });
    if (!saved) break;  // it finished first
    kill(pid, SIGTERM);
    wait_exit(pid);
  }
  const Outcome o = run({"run", path_, "--format", "json"});
  ASSERT_EQ(o.status, 0) << o.err;
  expect_same_as_straight(o.out);
  EXPECT_GE(std::stoi(catalogued("attempts")), 3);
  const auto resumed = fs::file_size(run_dir_ / "results.h5");
  const auto straight = fs::file_size(dir_ / "straight" / "results.h5");
  EXPECT_LE(resumed, straight + straight / 100)
      << "resumed " << resumed << " B, straight " << straight << " B";
}

TEST_F(CliResumeTest, ATaskWhoseStudyFileWasEditedIsRefused) {
  const pid_t first = start({"run", path_}, "first");
  ASSERT_TRUE(wait_for(first, [&] { return has_checkpoint_of_stage("01"); }));
  kill(first, SIGTERM);
  ASSERT_EQ(wait_exit(first), 128 + SIGTERM);
  const pid_t task = start({"task", "runs/" + id_}, "task");
  wait_for(task, [&] { return fs::exists(run_dir_ / "state.json"); });
  kill(task, SIGTERM);
  wait_exit(task);
  ASSERT_TRUE(fs::exists(run_dir_ / "state.json"));
  edit_run_study();
  const std::string record = slurp(run_dir_ / "state.json");
  const Outcome o = run({"task", "runs/" + id_});
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find("caldera: error: runs/" + id_ + "/run.toml: its parameters are now those of run "),
            std::string::npos)
      << o.err;
  EXPECT_NE(o.err.find(", not of run " + id_ + " (the file was changed after the run was submitted)"),
            std::string::npos)
      << o.err;
  EXPECT_EQ(slurp(run_dir_ / "state.json"), record);
}

TEST_F(CliResumeTest, WithoutAUsableCheckpointTheRunStartsOverAndSaysSo) {
  const pid_t pid = start({"run", path_, "--format", "json"}, "first");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("01"); }));
  kill(pid, SIGTERM);
  wait_exit(pid);
  for (const std::string& c : checkpoints()) fs::resize_file(c, 1000);
  const Outcome o = run({"run", path_, "--format", "json"});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.err.find("skipping a damaged checkpoint: runs/" + id_), std::string::npos) << o.err;
  EXPECT_NE(o.err.find(id_ + ": no usable checkpoint; starting from the first stage"), std::string::npos) << o.err;
  expect_same_as_straight(o.out);
}

TEST_F(CliResumeTest, AnIncompatibleCheckpointIsRefusedAndTheRunStaysResumable) {
  const pid_t pid = start({"run", path_, "--format", "json"}, "first");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("01"); }));
  kill(pid, SIGTERM);
  wait_exit(pid);
  const std::string newest = checkpoints().back();
  io::Checkpoint c = io::read_checkpoint(newest);
  c.code_version = "0.0.1";
  io::write_checkpoint(newest, c);
  const Outcome o = run({"run", path_});
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("checkpoint written by caldera 0.0.1"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("rerun with --fresh"), std::string::npos) << o.err;
  EXPECT_EQ(catalogued("status"), "interrupted");
  EXPECT_TRUE(fs::exists(newest));
  // --fresh discards the checkpoints and runs it over, to the same result.
  const Outcome fresh = run({"run", path_, "--fresh", "--format", "json"});
  ASSERT_EQ(fresh.status, 0) << fresh.err;
  expect_same_as_straight(fresh.out);
}

TEST_F(CliResumeTest, AFullDiskFailsClearlyAndKeepsTheLastCheckpointAndTheCatalogue) {
  // Files may not grow past 350 kB: the checkpoints (about 220 kB) fit, the results file
  // (160 kB per snapshot) does not hold all three snapshots.
  const pid_t pid = start({"run", path_, "--set", "output.checkpoint_steps=0"}, "full", 350'000);
  EXPECT_EQ(wait_exit(pid), 1);
  const std::string err = slurp(capture_ / "full.err");
  EXPECT_NE(err.find("caldera: run failed: runs/" + id_ + "/results.h5"), std::string::npos) << err;
  EXPECT_EQ(catalogued("status"), "failed");
  EXPECT_NE(catalogued("error").find("results.h5"), std::string::npos);
  // The checkpoints written before the disk filled are whole.
  const std::vector<std::string> kept = checkpoints();
  ASSERT_FALSE(kept.empty());
  EXPECT_NO_THROW(io::read_checkpoint(kept.back()));
  // The results file is as its last complete write left it, and readable.
  EXPECT_NO_THROW(results_status());
  EXPECT_FALSE(fs::exists(run_dir_ / "results.h5.tmp"));
}

TEST_F(CliResumeTest, AnUnwritableCheckpointDirectoryFailsClearlyAndKeepsWhatWasWritten) {
  // Root writes through permissions; an immutable directory (chattr +i) it cannot write.
  const pid_t pid = start({"run", path_}, "ro");
  ASSERT_TRUE(wait_for(pid, [&] { return has_checkpoint_of_stage("01"); }));
  const std::string ckdir = (run_dir_ / "checkpoints").string();
  const bool immutable = std::system(("chattr +i '" + ckdir + "' 2>/dev/null").c_str()) == 0;
  if (!immutable) {
    kill(pid, SIGKILL);
    wait_exit(pid);
    GTEST_SKIP() << "chattr +i does not work here, so no directory is read-only to root";
  }
  const int status = wait_exit(pid);
  const std::vector<std::string> kept = checkpoints();
  std::system(("chattr -i '" + ckdir + "'").c_str());
  EXPECT_EQ(status, 1);
  const std::string err = slurp(capture_ / "ro.err");
  EXPECT_NE(err.find("caldera: run failed: runs/" + id_ + "/checkpoints/ckpt_"), std::string::npos) << err;
  EXPECT_NE(err.find("Operation not permitted"), std::string::npos) << err;
  EXPECT_EQ(catalogued("status"), "failed");
  ASSERT_FALSE(kept.empty());
  for (const std::string& c : kept) EXPECT_NO_THROW(io::read_checkpoint(c)) << c;
  EXPECT_EQ(results_status(), "failed");
}

}  // namespace
}  // namespace caldera
