#include "fleetrhc/discretization/time_grid.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>

#include "test_util.h"

namespace fleetrhc {
namespace {

using test::Contains;

// The message of the std::invalid_argument thrown by the constructor ("" if none).
std::string ConstructorError(double horizon, int steps, double sample_time) {
  try {
    const TimeGrid grid(horizon, steps, sample_time);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(TimeGridTest, PaperGrid) {
  const TimeGrid grid(7.0, 35, 7.0);  // Sect. 5
  EXPECT_EQ(grid.horizon(), 7.0);
  EXPECT_EQ(grid.steps(), 35);
  EXPECT_DOUBLE_EQ(grid.step(), 0.2);
  EXPECT_EQ(grid.sample_time(), 7.0);
  EXPECT_EQ(grid.sample_steps(), 35);
}

TEST(TimeGridTest, HorizonLongerThanSampleTime) {
  const TimeGrid grid(14.0, 70, 7.0);
  EXPECT_DOUBLE_EQ(grid.step(), 0.2);
  EXPECT_EQ(grid.steps(), 70);
  EXPECT_EQ(grid.sample_steps(), 35);
}

// 1.4 / 0.2 is 6.999999999999999 in floating point: still 7 steps.
TEST(TimeGridTest, ToleratesRoundingInTheRatio) {
  const TimeGrid grid(7.0, 35, 1.4);
  EXPECT_EQ(grid.sample_steps(), 7);
  EXPECT_EQ(TimeGrid(7.0, 35, 0.2).sample_steps(), 1);
  EXPECT_EQ(TimeGrid(1.0, 1, 1.0).sample_steps(), 1);
}

TEST(TimeGridTest, RejectsSampleTimeNotAMultipleOfTheStep) {
  // sigma = 0.2, Delta / sigma = 35.5.
  const std::string error = ConstructorError(14.0, 70, 7.1);
  EXPECT_TRUE(Contains(error, "sample_time = 7.1"));
  EXPECT_TRUE(Contains(error, "not a multiple"));
  // Less than one step: Delta / sigma = 0.25 and 0.5.
  EXPECT_TRUE(Contains(ConstructorError(7.0, 35, 0.05), "not a multiple"));
  EXPECT_TRUE(Contains(ConstructorError(7.0, 35, 0.1), "not a multiple"));
  EXPECT_TRUE(Contains(ConstructorError(7.0, 35, 6.9), "not a multiple"));
}

TEST(TimeGridTest, RejectsSampleTimeBeyondHorizon) {
  // The paper grid with Delta = 7.1 > T = 7 (also not a multiple of sigma; the horizon check
  // comes first).
  const std::string error = ConstructorError(7.0, 35, 7.1);
  EXPECT_TRUE(Contains(error, "sample_time = 7.1"));
  EXPECT_TRUE(Contains(error, "exceeds horizon = 7"));
  EXPECT_TRUE(Contains(ConstructorError(7.0, 35, 14.0), "exceeds horizon"));
}

TEST(TimeGridTest, RejectsBadHorizon) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(Contains(ConstructorError(-7.0, 35, 7.0), "horizon = -7"));
  EXPECT_TRUE(Contains(ConstructorError(0.0, 35, 7.0), "horizon = 0"));
  EXPECT_TRUE(Contains(ConstructorError(nan, 35, 7.0), "horizon = nan"));
  EXPECT_TRUE(Contains(ConstructorError(inf, 35, 7.0), "horizon = inf"));
}

TEST(TimeGridTest, RejectsBadSteps) {
  EXPECT_TRUE(Contains(ConstructorError(7.0, 0, 7.0), "steps = 0"));
  EXPECT_TRUE(Contains(ConstructorError(7.0, -3, 7.0), "steps = -3"));
}

TEST(TimeGridTest, RejectsBadSampleTime) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(Contains(ConstructorError(7.0, 35, 0.0), "sample_time = 0"));
  EXPECT_TRUE(Contains(ConstructorError(7.0, 35, -7.0), "sample_time = -7"));
  EXPECT_TRUE(Contains(ConstructorError(7.0, 35, nan), "sample_time = nan"));
}

TEST(TimeGridTest, CreateReportsWithoutThrowingAndLeavesGridUnchanged) {
  TimeGrid grid(1.0, 1, 1.0);
  std::string error;
  EXPECT_FALSE(TimeGrid::Create(14.0, 70, 7.1, &grid, &error));
  EXPECT_TRUE(Contains(error, "not a multiple"));
  EXPECT_EQ(grid.horizon(), 1.0);
  EXPECT_EQ(grid.steps(), 1);
  EXPECT_EQ(grid.sample_steps(), 1);
  EXPECT_FALSE(TimeGrid::Create(7.0, 0, 7.0, &grid, nullptr));  // null error is allowed

  ASSERT_TRUE(TimeGrid::Create(14.0, 70, 7.0, &grid, &error)) << error;
  EXPECT_EQ(grid.horizon(), 14.0);
  EXPECT_EQ(grid.steps(), 70);
  EXPECT_DOUBLE_EQ(grid.step(), 0.2);
  EXPECT_EQ(grid.sample_steps(), 35);
}

}  // namespace
}  // namespace fleetrhc
