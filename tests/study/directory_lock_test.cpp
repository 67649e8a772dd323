// The run directory's lock: one holder at a time, take_within waits for a holder that lets go
// (a process that locked the directory for a moment to look at it) rather than taking it for a
// process running the run, and the holder names its run.

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>

#include "study/run_directory.hpp"

namespace caldera {
namespace {

namespace fs = std::filesystem;

class DirectoryLockTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One folder per test: ctest runs the tests of this suite side by side.
    dir_ =
        (fs::path(::testing::TempDir()) / (std::string("caldera_directory_lock_") +
                                           ::testing::UnitTest::GetInstance()->current_test_info()->name()))
            .string();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_;
};

TEST_F(DirectoryLockTest, OneHolderAtATime) {
  auto first = std::make_unique<DirectoryLock>();
  DirectoryLock second;
  ASSERT_TRUE(first->take(dir_));
  EXPECT_TRUE(first->take(dir_));  // held already
  EXPECT_FALSE(second.take(dir_));
  EXPECT_FALSE(second.take(dir_));  // a refused try keeps nothing open that would hold it
  first.reset();
  EXPECT_TRUE(second.take(dir_));
}

TEST_F(DirectoryLockTest, TakeWithinWaitsForAHolderThatLetsGo) {
  auto holder = std::make_unique<DirectoryLock>();
  ASSERT_TRUE(holder->take(dir_));
  std::thread release([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    holder.reset();
  });
  DirectoryLock waiting;
  bool taken = false;
  EXPECT_NO_THROW(taken = waiting.take_within(dir_, std::chrono::seconds(30)));
  release.join();
  EXPECT_TRUE(taken);
}

TEST_F(DirectoryLockTest, TakeWithinGivesUpOnAHolderThatKeepsIt) {
  DirectoryLock holder;
  ASSERT_TRUE(holder.take(dir_));
  DirectoryLock waiting;
  EXPECT_FALSE(waiting.take_within(dir_, std::chrono::milliseconds(100)));
  EXPECT_FALSE(waiting.take(dir_));
}

// The holder names the run it runs there, for a process the lock keeps out to say whose it is;
// a refused try writes nothing, and each new holder replaces the last one's run.
TEST_F(DirectoryLockTest, TheHolderNamesItsRun) {
  EXPECT_EQ(DirectoryLock::holder(dir_), "");  // no lock file yet
  auto first = std::make_unique<DirectoryLock>();
  ASSERT_TRUE(first->take(dir_, "0123456789abcdef"));
  EXPECT_EQ(DirectoryLock::holder(dir_), "0123456789abcdef");
  DirectoryLock second;
  EXPECT_FALSE(second.take(dir_, "fedcba9876543210"));
  EXPECT_EQ(DirectoryLock::holder(dir_), "0123456789abcdef");
  first.reset();
  EXPECT_EQ(DirectoryLock::holder(dir_), "");  // a holder that lets go takes its name with it
  ASSERT_TRUE(second.take(dir_, "fedcba9876543210"));
  EXPECT_EQ(DirectoryLock::holder(dir_), "fedcba9876543210");
}

TEST_F(DirectoryLockTest, AHolderThatNamesNoRunLeavesNone) {
  auto first = std::make_unique<DirectoryLock>();
  ASSERT_TRUE(first->take(dir_, "0123456789abcdef"));
  first.reset();
  DirectoryLock second;
  ASSERT_TRUE(second.take(dir_));
  EXPECT_EQ(DirectoryLock::holder(dir_), "");
}

// An id without its newline is a write cut short: it names no run.
TEST_F(DirectoryLockTest, AnIdCutShortNamesNoRun) {
  std::ofstream(fs::path(dir_) / ".lock") << "01234567";
  EXPECT_EQ(DirectoryLock::holder(dir_), "");
  std::ofstream(fs::path(dir_) / ".lock") << "0123456789abcdef\n";
  EXPECT_EQ(DirectoryLock::holder(dir_), "0123456789abcdef");
}

}  // namespace
}  // namespace caldera
