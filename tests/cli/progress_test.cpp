// The progress line's time left, for a stage taken up from its start and part way (a resume).

#include "cli/progress.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace caldera::cli {
namespace {

TEST(ProgressEta, FollowsThePaceSinceThisProcessTookTheStageUp) {
  EXPECT_DOUBLE_EQ(eta_seconds(10.0, 0.0, 0.25), 30.0);
  // Resumed at 46 %: 4 % in 1 s leaves 50 % for 12.5 s, not the 1.2 s a pace from 0 would say.
  EXPECT_NEAR(eta_seconds(1.0, 0.46, 0.50), 12.5, 1e-12);
  EXPECT_DOUBLE_EQ(eta_seconds(5.0, 0.2, 1.0), 0.0);
  EXPECT_TRUE(std::isnan(eta_seconds(0.0, 0.0, 0.0)));  // not started
  EXPECT_TRUE(std::isnan(eta_seconds(3.0, 0.5, 0.5)));  // not moved since it was taken up
  EXPECT_TRUE(std::isnan(eta_seconds(3.0, 0.0, 1.5)));  // not a fraction
}

}  // namespace
}  // namespace caldera::cli
