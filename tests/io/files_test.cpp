// The durable-file helpers' folder creation and their judgement of a record whose file is gone.

#include "io/files.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.hpp"
#include "support/error_of.hpp"

namespace caldera::io {
namespace {

namespace fs = std::filesystem;

class FilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("caldera_files_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(FilesTest, FoldersAreCreatedWithTheirParentsAndAFileInTheWayIsNamed) {
  const fs::path deep = dir_ / "a" / "b" / "c";
  create_directories_durably(deep.string(), "run directory");
  EXPECT_TRUE(fs::is_directory(deep));
  create_directories_durably(deep.string(), "run directory");  // there already: nothing to do
  std::ofstream(dir_ / "file") << "x";
  const std::string error = testing::error_of(
      [&] { create_directories_durably((dir_ / "file" / "d").string(), "checkpoint directory"); });
  EXPECT_EQ(error.rfind((dir_ / "file" / "d").string() + ": cannot create the checkpoint directory: ", 0), 0u)
      << error;
}

TEST_F(FilesTest, ARecordIsGoneOnlyWhereItsFileIsMissingFromTheSameFolder) {
  const std::string kept = (dir_ / "ckpt_2.h5").string(), old = (dir_ / "ckpt_1.h5").string();
  std::ofstream(kept) << "x";
  EXPECT_TRUE(gone_beside(old, kept));
  EXPECT_FALSE(gone_beside(kept, kept));
  std::ofstream(old) << "x";
  EXPECT_FALSE(gone_beside(old, kept));
  // Another folder's path is never judged: relative, it may have been written from elsewhere.
  EXPECT_FALSE(gone_beside("elsewhere/ckpt_1.h5", kept));
}

}  // namespace
}  // namespace caldera::io
