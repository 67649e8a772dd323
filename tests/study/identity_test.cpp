// Run identity: the same physics written another way has the same id; changed physics has a
// new one; output cadence and thread count are not part of it.

#include "study/identity.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "study/study.hpp"

namespace caldera {
namespace {

namespace fs = std::filesystem;

/// A study file of this test's own (ctest runs the tests of this file in parallel processes).
fs::path study_path() {
  return fs::path(::testing::TempDir()) /
         (std::string("caldera_identity_") + ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".toml");
}

std::string id_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  const fs::path path = study_path();
  std::ofstream(path) << text;
  const std::string id = run_id(load_study(path.string(), overrides).params);
  fs::remove(path);
  return id;
}

const char* const kBase = R"([scene]
L = 0.3
H = 0.1
B = 0.1
dx = 0.005
[material]
model = "drucker-prager"
phi0 = 30.0
psi0 = 10.0
)";

TEST(RunIdentity, OrderAndNumberSpellingDoNotMatter) {
  const std::string id = id_of(kBase);
  EXPECT_EQ(id.size(), 16u);
  EXPECT_EQ(id_of(R"([material]
psi0 = 10
model = "drucker-prager"
phi0 = 30
[scene]
dx = 0.005
B = 0.1
H = 0.1
L = 0.3
)"),
            id);
  // Naming a declared default explicitly is the same physics.
  EXPECT_EQ(id_of(std::string(kBase) + "rho = 1800.0\n"), id);
}

TEST(RunIdentity, PhysicsChangesTheId) {
  const std::string id = id_of(kBase);
  EXPECT_NE(id_of(kBase, {"material.psi0=20"}), id);
  EXPECT_NE(id_of(kBase, {"scene.dx=0.0025"}), id);
  EXPECT_NE(id_of(kBase, {"stages.lowering.speed=0.02"}), id);
  EXPECT_NE(id_of(kBase, {"numerics.sort_every=10"}), id);  // changes the round-off
}

TEST(RunIdentity, NamesCadenceAndThreadsDoNot) {
  const std::string id = id_of(kBase);
  EXPECT_EQ(id_of(kBase, {"numerics.threads=1"}), id);
  EXPECT_EQ(id_of(kBase, {"output.snapshots=[0.01, 0.02]"}), id);
  EXPECT_EQ(id_of(kBase, {"output.guard_every=5"}), id);
  EXPECT_EQ(id_of(std::string("[study]\nname = \"other\"\ndescription = \"x\"\n") + kBase), id);
}

TEST(RunIdentity, AnOffLatticeStartCountsOnlyWhereItIsSet) {
  const std::string id = id_of(kBase);  // the runs made before scene.jitter keep their ids
  EXPECT_EQ(id_of(kBase, {"scene.jitter=0"}), id);
  EXPECT_EQ(id_of(kBase, {"scene.jitter_seed=1"}), id);
  const std::string off = id_of(kBase, {"scene.jitter=0.1"});
  EXPECT_NE(off, id);
  EXPECT_EQ(id_of(kBase, {"scene.jitter=0.1", "scene.jitter_seed=1"}), off);
  EXPECT_NE(id_of(kBase, {"scene.jitter=0.1", "scene.jitter_seed=2"}), off);
  EXPECT_NE(id_of(kBase, {"scene.jitter=0.02"}), off);
  // A seed without a start off the lattice would be the same box under a new id.
  try {
    id_of(kBase, {"scene.jitter_seed=2"});
    ADD_FAILURE() << "a seed without scene.jitter was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.jitter_seed: expected scene.jitter > 0"), std::string::npos)
        << e.what();
  }
}

TEST(RunIdentity, CanonicalTextIsSortedAndTyped) {
  const fs::path path = study_path();
  std::ofstream(path) << kBase;
  const std::string text = canonical_physics(load_study(path.string(), {}).params);
  fs::remove(path);
  EXPECT_NE(text.find("material.phi0 = 30.0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("numerics.sort_every = 20\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("numerics.threads"), std::string::npos) << text;
  EXPECT_LT(text.find("material.phi0"), text.find("scene.L"));
}

}  // namespace
}  // namespace caldera
