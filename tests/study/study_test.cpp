#include "study/study.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include "core/error.hpp"
#include "study/runner.hpp"

namespace caldera {
namespace {

namespace fs = std::filesystem;

const char* const kSee = "; see 'caldera params' for the declared keys";

// Each test gets its own directory so that the paths in the messages are predictable.
class StudyTest : public ::testing::Test {
 public:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("caldera_") + info->test_suite_name() + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "s.toml").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write_file(const std::string& name, const std::string& text) { return write(name, text); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

  /// The message of the InputError that loading `text` (plus `overrides`) throws.
  std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
    write("s.toml", text);
    try {
      load_study(path_, overrides);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }

  fs::path dir_;
  std::string path_;  ///< the file error_of writes, for the expected messages
};

const char* const kValid = R"(# a small valid study
[study]
name = "quick"

[scene]
L = 0.6
H = 0.2
B = 0.2
dx = 0.004
wall = "free-slip"

[material]
phi0 = 30
nu = 0.25

[numerics]
sort_every = 10
kernel_correction = false

[stages.geostatic]
init = "gravity"
K0 = 0.5
)";

TEST_F(StudyTest, ValidStudyLoadsTypedValuesWithOrigins) {
  const std::string path = write("quick_study.toml", kValid);
  const Study s = load_study(path);
  EXPECT_EQ(s.path, path);
  EXPECT_EQ(s.name, "quick");
  EXPECT_EQ(s.params.real("scene.dx"), 0.004);
  EXPECT_EQ(s.params.text("scene.wall"), "free-slip");
  EXPECT_EQ(s.params.real("material.phi0"), 30.0);
  EXPECT_EQ(s.params.integer("numerics.sort_every"), 10);
  EXPECT_FALSE(s.params.boolean("numerics.kernel_correction"));
  EXPECT_EQ(s.params.text("stages.geostatic.init"), "gravity");
  EXPECT_EQ(s.params.real("stages.geostatic.K0"), 0.5);
  EXPECT_EQ(s.params.real("material.E"), 1.0e7);  // a default
  EXPECT_FALSE(s.params.is_set("material.E"));

  EXPECT_EQ(s.params.origin("scene.dx").where(), path + ":9");
  EXPECT_EQ(s.params.origin("material.phi0").where(), path + ":13");
  EXPECT_EQ(s.params.origin("stages.geostatic.K0").where(), path + ":22");
  EXPECT_EQ(s.params.origin("material.E").where(), "default");

  // `phi0 = 30` is a TOML integer given for a Real: it is stored as the double 30.0.
  for (const auto& [key, value] : s.params.resolved()) {
    if (key == "material.phi0") {
      EXPECT_EQ(value, ParamValue{30.0});
    }
  }
}

TEST_F(StudyTest, NameFallsBackToTheFileStem) {
  EXPECT_EQ(load_study(write("wide_box.toml", "[scene]\nL = 0.8\n")).name, "wide_box");
  EXPECT_EQ(load_study(write("unnamed.toml", "[study]\nname = \"\"\n")).name, "unnamed");
  EXPECT_EQ(load_study(write("empty.toml", "")).name, "empty");
}

TEST_F(StudyTest, LoadingTwiceGivesTheSameValues) {
  const std::string path = write("quick.toml", kValid);
  EXPECT_EQ(load_study(path).params.resolved(), load_study(path).params.resolved());
}

TEST_F(StudyTest, LoadingWritesNothing) {
  const std::string path = write("quick.toml", kValid);
  load_study(path, {"scene.dx=0.002"});
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir_)) files.push_back(entry.path());
  EXPECT_EQ(files, std::vector<fs::path>{fs::path(path)});
}

TEST_F(StudyTest, OverridesParseLikeTomlAndWinOverTheFile) {
  const std::string path = write("quick.toml", kValid);
  const Study s =
      load_study(path, {"scene.dx=0.002", " material.phi0 = 35 ", "numerics.sort_every=7",
                        "scene.wall=no-slip", "stages.geostatic.init=\"k0\"",
                        "numerics.kernel_correction=true", "study.description=two words", "scene.dx=0.005"});
  EXPECT_EQ(s.params.real("scene.dx"), 0.005);  // the last override of a key wins
  EXPECT_EQ(s.params.real("material.phi0"), 35.0);
  EXPECT_EQ(s.params.integer("numerics.sort_every"), 7);
  EXPECT_EQ(s.params.text("scene.wall"), "no-slip");
  EXPECT_EQ(s.params.text("stages.geostatic.init"), "k0");
  EXPECT_TRUE(s.params.boolean("numerics.kernel_correction"));
  EXPECT_EQ(s.params.text("study.description"), "two words");
  EXPECT_EQ(s.params.origin("scene.dx").where(), "--set");
  EXPECT_EQ(s.params.origin("scene.H").where(), path + ":7");
}

TEST_F(StudyTest, ApplyOverrideAlone) {
  ParamSet p;
  apply_override(p, "material.nu=0.2");
  EXPECT_EQ(p.real("material.nu"), 0.2);
  EXPECT_EQ(p.origin("material.nu").where(), "--set");
  apply_override(p, "stages.geostatic.K0=1");
  EXPECT_EQ(p.real("stages.geostatic.K0"), 1.0);
}

// --- unknown keys -----------------------------------------------------------------------------

TEST_F(StudyTest, UnknownKeySuggestsTheClosestDeclaredKey) {
  EXPECT_EQ(error_of("[scene]\nL = 0.6\ndz = 0.004\n"),
            path_ + ":3: unknown key 'scene.dz'" + kSee + " (did you mean 'scene.dx'?)");
}

TEST_F(StudyTest, UnknownKeyInTheWrongTableSuggestsTheRightTable) {
  EXPECT_EQ(error_of("[scene]\nnu = 0.3\n"),
            path_ + ":2: unknown key 'scene.nu'" + kSee + " (did you mean 'material.nu'?)");
}

TEST_F(StudyTest, UnknownTableIsReportedByItsFullKey) {
  EXPECT_EQ(error_of("[scen]\ndx = 0.004\n"),
            path_ + ":2: unknown key 'scen.dx'" + kSee + " (did you mean 'scene.dx'?)");
  EXPECT_EQ(error_of("[output]\nformat = \"vtk\"\n"), path_ + ":2: unknown key 'output.format'" + kSee);
  EXPECT_EQ(error_of("[scene.extra]\n"), path_ + ":1: unknown key 'scene.extra'" + kSee);
}

TEST_F(StudyTest, ValueWhereATableBelongs) {
  EXPECT_EQ(error_of("scene = 3\n"),
            path_ +
                ":1: scene: expected a table of parameters such as 'scene.type', got the "
                "integer 3");
}

TEST_F(StudyTest, FirstProblemInTheFileIsReported) {
  // "material" sorts before "scene", but the scene error comes first in the file.
  EXPECT_EQ(error_of("[scene]\nwall = 3\n[material]\nnu = 0.6\n"),
            path_ + ":2: scene.wall: expected one of \"no-slip\", \"free-slip\", got the integer 3");
}

// --- wrong types ------------------------------------------------------------------------------

TEST_F(StudyTest, StringForAReal) {
  EXPECT_EQ(error_of("[scene]\ndx = \"tall\"\n"),
            path_ + ":2: scene.dx: expected a number in (0, 1000] (m), got the string \"tall\"");
}

TEST_F(StudyTest, FloatForAnInteger) {
  EXPECT_EQ(error_of("[numerics]\nsort_every = 30.0\n"),
            path_ +
                ":2: numerics.sort_every: expected an integer in [1, 1000000], got the float "
                "30.0");
}

TEST_F(StudyTest, IntegerForAChoice) {
  EXPECT_EQ(error_of("[scene]\nwall = 3\n"),
            path_ + ":2: scene.wall: expected one of \"no-slip\", \"free-slip\", got the integer 3");
}

TEST_F(StudyTest, OtherWrongTypes) {
  EXPECT_EQ(error_of("[numerics]\nkernel_correction = \"yes\"\n"),
            path_ +
                ":2: numerics.kernel_correction: expected true or false, got the string "
                "\"yes\"");
  EXPECT_EQ(error_of("[study]\nname = true\n"),
            path_ + ":2: study.name: expected a string, got the boolean true");
  EXPECT_EQ(error_of("[scene]\ndx = [0.004]\n"),
            path_ + ":2: scene.dx: expected a number in (0, 1000] (m), got an array");
  EXPECT_EQ(error_of("[scene.dx]\nvalue = 0.004\n"),
            path_ + ":1: scene.dx: expected a number in (0, 1000] (m), got a table");
  EXPECT_EQ(error_of("[study]\nname = 2024-01-01\n"),
            path_ + ":2: study.name: expected a string, got a date");
}

// --- values out of range ----------------------------------------------------------------------

TEST_F(StudyTest, ValueAboveItsRange) {
  EXPECT_EQ(error_of("[material]\nnu = 0.6\n"),
            path_ + ":2: material.nu: expected a number in [0, 0.5), got 0.6");
  EXPECT_EQ(error_of("[material]\nnu = 0.5\n"),
            path_ + ":2: material.nu: expected a number in [0, 0.5), got 0.5");
  EXPECT_EQ(error_of("[material]\nnu = 1\n"),
            path_ + ":2: material.nu: expected a number in [0, 0.5), got 1");
}

TEST_F(StudyTest, ValueBelowItsRange) {
  EXPECT_EQ(error_of("[scene]\ndx = -0.004\n"),
            path_ + ":2: scene.dx: expected a number in (0, 1000] (m), got -0.004");
  EXPECT_EQ(error_of("[numerics]\nsort_every = 0\n"),
            path_ + ":2: numerics.sort_every: expected an integer in [1, 1000000], got 0");
}

TEST_F(StudyTest, NanAndInfAreOutOfRange) {
  EXPECT_EQ(error_of("[material]\nnu = nan\n"),
            path_ + ":2: material.nu: expected a number in [0, 0.5), got nan");
  EXPECT_EQ(error_of("[material]\nE = inf\n"),
            path_ + ":2: material.E: expected a number in (0, 1e+13] (Pa), got inf");
}

TEST_F(StudyTest, ChoiceNotInTheList) {
  EXPECT_EQ(error_of("[scene]\nwall = \"sticky\"\n"),
            path_ + ":2: scene.wall: expected one of \"no-slip\", \"free-slip\", got \"sticky\"");
}

// --- cross-checks -----------------------------------------------------------------------------

TEST_F(StudyTest, DilatancyAboveFriction) {
  EXPECT_EQ(error_of("[material]\nphi0 = 30\npsi0 = 40\n"),
            path_ +
                ":3: material.psi0: expected psi0 <= phi0 = 30.0 degrees (a dilatancy angle "
                "above the friction angle makes the plastic work negative), got 40.0");
}

TEST_F(StudyTest, ResidualFrictionAbovePeak) {
  EXPECT_EQ(error_of("[material]\nphir = 35\n"),
            path_ +
                ":2: material.phir: expected phir <= phi0 = 30.0 degrees (the residual "
                "friction angle cannot exceed the peak), got 35.0");
  // One point of a sweep: the point is named, since the line of phir does not show phi0.
  write("s.toml", "[material]\nphir = 15\n[sweep]\nmaterial.phi0 = [30.0, 10.0]\n");
  std::string swept = "(no error)";
  try {
    expand_study(path_);
  } catch (const InputError& e) {
    swept = e.what();
  }
  EXPECT_EQ(
      swept,
      path_ +
          ":2: material.phir: expected phir <= phi0 = 10.0 degrees (the residual "
          "friction angle cannot exceed the peak), got 15.0 (in the sweep's point material.phi0 = 10.0)");
  // phir left out: it follows phi0, so a lower phi0 alone is fine.
  EXPECT_EQ(error_of("[material]\nphi0 = 25\n"), "(no error)");
}

TEST_F(StudyTest, NeitherFrictionNorCohesion) {
  EXPECT_EQ(error_of("[material]\nc = 0.0\nphi0 = 0\npsi0 = 0\n"),
            path_ +
                ":3: material.phi0: expected phi0 > 0 degrees where material.c = 0 Pa (a soil with "
                "neither friction nor cohesion has no shear strength), got 0.0");
  EXPECT_EQ(error_of("[material]\nphi0 = 30\nphir = 0\npsi0 = 0\nsoftening = true\n"),
            path_ +
                ":3: material.phir: expected phir > 0 degrees where material.c = 0 Pa (a soil with "
                "neither friction nor cohesion has no shear strength once it has softened), got 0.0");
  EXPECT_EQ(error_of("[material]\nphi0 = 30\nphir = 0\npsi0 = 0\n"), "(no error)");  // phir unused
  // Either one alone is a soil.
  EXPECT_EQ(error_of("[material]\nc = 100.0\nphi0 = 0\npsi0 = 0\n"), "(no error)");
  EXPECT_EQ(error_of("[material]\nphi0 = 1\npsi0 = 0\n"), "(no error)");
}

TEST_F(StudyTest, MoreThreadsThanFourACoreAreCutToFourACore) {
  const int most = 4 * std::max(1, omp_get_num_procs());
  write("s.toml", "[numerics]\nthreads = 4096\n");
  EXPECT_EQ(make_numerics(load_study(path_).params).threads, std::min(4096, most));
  write("s.toml", "[numerics]\nthreads = 2\n");  // what the determinism tests ask for, on any machine
  EXPECT_EQ(make_numerics(load_study(path_).params).threads, 2);
}

TEST_F(StudyTest, EllAndEtaCTogether) {
  EXPECT_EQ(error_of("[material]\neta_c = 0.1\nell = 0.0006\n"),
            path_ +
                ":3: material.ell: expected either material.eta_c or material.ell "
                "(eta_c = ell/h, Eq. 35), not both");
}

TEST_F(StudyTest, HeightNotAMultipleOfDx) {
  EXPECT_EQ(error_of("[scene]\ndx = 0.004\nH = 0.201\n"),
            path_ + ":3: scene.H: expected a multiple of scene.dx = 0.004 m, got 0.201 (50.25 dx)");
}

TEST_F(StudyTest, TrapdoorWidthNotAMultipleOfDx) {
  EXPECT_EQ(error_of("[scene]\nB = 0.203\n"),
            path_ + ":2: scene.B: expected a multiple of scene.dx = 0.004 m, got 0.203 (50.75 dx)");
}

TEST_F(StudyTest, BoxWidthNotAMultipleOfDx) {
  EXPECT_EQ(error_of("[scene]\nL = 0.601\n"),
            path_ + ":2: scene.L: expected a multiple of scene.dx = 0.004 m, got 0.601 (150.25 dx)");
}

TEST_F(StudyTest, DxLargerThanTheHeightIsNotAMultiple) {
  // H keeps its default, so the message names the file alone.
  EXPECT_EQ(error_of("[scene]\ndx = 0.5\n"),
            path_ + ": scene.H: expected a multiple of scene.dx = 0.5 m, got 0.2 (0.4 dx)");
}

TEST_F(StudyTest, TrapdoorEdgesMustFallBetweenParticles) {
  EXPECT_EQ(error_of("[scene]\nL = 0.6\nB = 0.196\n"),
            path_ +
                ":3: scene.B: expected (scene.L - scene.B)/2 to be a multiple of scene.dx = "
                "0.004 m so the trapdoor's edges fall between particles, got (L - B)/2 = "
                "(0.6 - 0.196)/2 = 0.202 m (50.5 dx)");
  // B left at its default: the key the file set is named, with its line.
  EXPECT_EQ(error_of("[scene]\nL = 0.3\n"),
            path_ +
                ":2: scene.L: expected (scene.L - scene.B)/2 to be a multiple of scene.dx = "
                "0.004 m so the trapdoor's edges fall between particles, got (L - B)/2 = "
                "(0.3 - 0.2)/2 = 0.05 m (12.5 dx)");
}

TEST_F(StudyTest, TrapdoorWiderThanTheBox) {
  EXPECT_EQ(error_of("[scene]\nB = 0.8\n"),
            path_ + ":2: scene.B: expected less than scene.L = 0.6 m, got 0.8");
  EXPECT_EQ(error_of("[scene]\nB = 0.6\n"),
            path_ + ":2: scene.B: expected less than scene.L = 0.6 m, got 0.6");
}

TEST_F(StudyTest, CrossChecksSeeTheOverrides) {
  EXPECT_EQ(error_of("[material]\nphi0 = 30\n", {"material.psi0=40"}),
            "--set material.psi0=40: material.psi0: expected psi0 <= phi0 = 30.0 degrees (a "
            "dilatancy angle above the friction angle makes the plastic work negative), got 40.0");
  // An override can also repair the file.
  EXPECT_EQ(error_of("[scene]\nB = 0.8\n", {"scene.B=0.2"}), "(no error)");
}

// --- overrides --------------------------------------------------------------------------------

TEST_F(StudyTest, MalformedOverride) {
  EXPECT_EQ(error_of("", {"scene.dx"}), "--set scene.dx: expected key=value");
  EXPECT_EQ(error_of("", {"=0.004"}), "--set =0.004: expected key=value");
  EXPECT_EQ(error_of("", {" = 1"}), "--set  = 1: expected key=value");
}

TEST_F(StudyTest, UnknownOverrideKey) {
  EXPECT_EQ(error_of("", {"scene.dz=0.004"}), std::string("--set scene.dz=0.004: unknown key 'scene.dz'") +
                                                  kSee + " (did you mean 'scene.dx'?)");
  EXPECT_EQ(error_of("", {"scene=3"}), std::string("--set scene=3: unknown key 'scene'") + kSee);
}

TEST_F(StudyTest, OverrideOutOfRangeOrOfTheWrongType) {
  EXPECT_EQ(error_of("", {"material.nu=0.6"}),
            "--set material.nu=0.6: material.nu: expected a number in [0, 0.5), got 0.6");
  EXPECT_EQ(error_of("", {"scene.dx=abc"}),
            "--set scene.dx=abc: scene.dx: expected a number in (0, 1000] (m), got 'abc'");
  EXPECT_EQ(error_of("", {"numerics.sort_every=2.5"}),
            "--set numerics.sort_every=2.5: numerics.sort_every: expected an integer in [1, "
            "1000000], got the float 2.5");
  EXPECT_EQ(error_of("", {"scene.wall=sticky"}),
            "--set scene.wall=sticky: scene.wall: expected one of \"no-slip\", \"free-slip\", got "
            "\"sticky\"");
  EXPECT_EQ(error_of("", {"numerics.kernel_correction=yes"}),
            "--set numerics.kernel_correction=yes: numerics.kernel_correction: expected true or "
            "false, got 'yes'");
  EXPECT_EQ(error_of("", {"scene.dx=1\ny = 2"}),
            "--set scene.dx=1\ny = 2: scene.dx: expected a number in (0, 1000] (m), got '1\ny = "
            "2'");
}

// --- the file itself --------------------------------------------------------------------------

TEST_F(StudyTest, InvalidTomlSyntax) {
  EXPECT_EQ(error_of("[scene]\ndx = 0.004\nL = \n"),
            path_ +
                ":3:5: invalid TOML: Error while parsing key-value pair: expected value, saw "
                "'\\n' (in [scene])");
}

// toml++ names the key's last part; the error adds the table the line is in.
TEST_F(StudyTest, DuplicateKeyIsInvalidToml) {
  EXPECT_EQ(error_of("[scene]\ndx = 0.004\ndx = 0.002\n"),
            path_ +
                ":3:6: invalid TOML: Error while parsing key-value pair: cannot redefine "
                "existing floating-point 'dx' (in [scene])");
  EXPECT_EQ(error_of("[study]\nname = \"a\"\n[ material ] # the soil\nE = 1.0e6\n\nE = 2.0e6\n"),
            path_ +
                ":6:5: invalid TOML: Error while parsing key-value pair: cannot redefine "
                "existing floating-point 'E' (in [material])");
  // Above every header, and on a header itself, there is no table to name.
  EXPECT_EQ(
      error_of("a = 1\na = 2\n[scene]\n"),
      path_ + ":2:5: invalid TOML: Error while parsing key-value pair: cannot redefine existing integer 'a'");
  // A multi-line array's line is not a header; an array of tables is.
  EXPECT_EQ(error_of("[sweep]\nmaterial.psi0 = [\n  [1.0, 2.0],\n]\nmaterial.psi0 = [3.0]\n"),
            path_ +
                ":5:17: invalid TOML: Error while parsing key-value pair: cannot redefine existing "
                "array 'material.psi0' (in [sweep])");
  EXPECT_NE(
      error_of("[[sweep.zip]]\nmaterial.psi0 = [1.0]\nmaterial.psi0 = [2.0]\n").find("(in [sweep.zip])"),
      std::string::npos);
  const std::string twice = error_of("[scene]\ndx = 0.004\n[scene]\n");
  EXPECT_EQ(twice.find("(in ["), std::string::npos) << twice;
  EXPECT_NE(twice.find(path_ + ":3:"), std::string::npos) << twice;
}

TEST_F(StudyTest, MissingFile) {
  const std::string path = (dir_ / "absent.toml").string();
  try {
    load_study(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot read the study file (No such file or directory)");
  }
}

TEST_F(StudyTest, DirectoryInsteadOfAFile) {
  const std::string path = dir_.string();
  try {
    load_study(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot read the study file (it is a directory)");
  }
}

// --- sweeps -----------------------------------------------------------------------------------

/// The message of the InputError that expanding `text` throws.
std::string sweep_error(StudyTest& t, const std::string& text,
                        const std::vector<std::string>& overrides = {}) {
  const std::string path = t.write_file("s.toml", text);
  try {
    expand_study(path, overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST_F(StudyTest, SweepIsTheProductOfItsAxesWithZippedGroupsMovingTogether) {
  const std::string path = write("s.toml", std::string(kValid) + R"(
[sweep]
material.nu = [0.2, 0.3]
[[sweep.zip]]
material.phi0 = [10, 30, 45]
material.psi0 = [10.0, 30.0, 45.0]
)");
  const std::vector<Study> runs = expand_study(path);
  ASSERT_EQ(runs.size(), 6u);
  const double nu[] = {0.2, 0.2, 0.2, 0.3, 0.3, 0.3};
  const double phi[] = {10, 30, 45, 10, 30, 45};
  for (std::size_t k = 0; k < runs.size(); ++k) {
    EXPECT_EQ(runs[k].params.real("material.nu"), nu[k]) << k;
    EXPECT_EQ(runs[k].params.real("material.phi0"), phi[k]) << k;
    EXPECT_EQ(runs[k].params.real("material.psi0"), phi[k]) << k;
    EXPECT_EQ(runs[k].params.real("scene.dx"), 0.004) << k;  // the rest of the file
    ASSERT_EQ(runs[k].swept.size(), 3u);
    EXPECT_EQ(runs[k].swept[0].first, "material.nu");
    EXPECT_EQ(runs[k].name, "quick");
  }
  // The origin of a swept value is its list in the sweep: kValid's lines, a blank, [sweep], nu,
  // [[sweep.zip]], then phi0.
  const auto lines = std::count(kValid, kValid + std::strlen(kValid), '\n');
  EXPECT_EQ(runs[4].params.origin("material.phi0").where(), path + ":" + std::to_string(lines + 5));
  // Without a sweep a study is one run, and load_study refuses a sweep of several.
  EXPECT_EQ(expand_study(write("one.toml", kValid)).size(), 1u);
  EXPECT_THROW(load_study(path), InputError);
}

TEST_F(StudyTest, SweepErrorsNameTheLineAndTheKey) {
  EXPECT_EQ(sweep_error(*this, "[[sweep.zip]]\nmaterial.phi0 = [10, 40]\nmaterial.psi0 = [10]\n"),
            path_ +
                ":3: sweep.zip: material.psi0: expected 2 values, as many as material.phi0 in the same "
                "group, got 1");
  EXPECT_EQ(sweep_error(*this, "[sweep]\nmaterial.psio = [10, 40]\n"),
            path_ + ":2: unknown key 'material.psio'" + kSee + " (did you mean 'material.psi0'?)");
  EXPECT_EQ(sweep_error(*this, "[sweep]\nmaterial.psi0 = 10\n"),
            path_ +
                ":2: sweep.material.psi0: expected a non-empty array of values for material.psi0, got the "
                "integer 10");
  EXPECT_EQ(sweep_error(*this, "[sweep]\nmaterial.nu = [0.2, 0.7]\n"),
            path_ + ":2: material.nu: expected a number in [0, 0.5), got 0.7");
  // A run of the sweep that fails a cross-check is refused with the sweep's line.
  EXPECT_EQ(sweep_error(*this, "[sweep]\nmaterial.psi0 = [10, 40]\n"),
            path_ +
                ":2: material.psi0: expected psi0 <= phi0 = 30.0 degrees (a dilatancy angle above the "
                "friction angle makes the plastic work negative), got 40.0");
  EXPECT_EQ(sweep_error(*this, "[sweep]\nmaterial.psi0 = [0, 10]\n", {"material.psi0=5"}),
            "--set material.psi0=5: material.psi0: expected a key the study does not sweep (" + path_ +
                ":2 sweeps it)");
  EXPECT_EQ(sweep_error(*this, "[sweep]\nmaterial.nu = [0.2]\n[[sweep.zip]]\nmaterial.nu = [0.3]\n"),
            path_ + ":4: sweep: material.nu: swept twice (first at line 2)");
  EXPECT_EQ(
      sweep_error(*this, "[[sweep.zip]]\nmaterial.nu = [0.2, 0.3]\n[[sweep.zip]]\n"),
      path_ + ":3: sweep.zip: expected a [[sweep.zip]] table of equally long arrays, got an empty table");
  // One bracket short: said as such, not as an unknown key 'zip.material.psi0'.
  EXPECT_EQ(sweep_error(*this, "[sweep.zip]\nmaterial.psi0 = [10, 20]\n"),
            path_ + ":1: sweep.zip: expected [[sweep.zip]] tables of equally long arrays, got a table");
}

}  // namespace
}  // namespace caldera
