#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "kiwi/control/current_offset.hpp"

// After the standard and project headers: CppUTest redefines new.
#include <CppUTest/TestHarness.h>

using Estimator = kiwi::control::CurrentOffsetEstimator<double>;

namespace {

constexpr auto kBlock = Estimator::kSamplesPerEstimate;

// Feeds `count` samples alternating offset ± noise on one wheel.
void feed(Estimator& estimator, std::size_t wheel, double offset_a, double noise_a, std::uint32_t count) {
  for (std::uint32_t k = 0; k < count; ++k) {
    estimator.add_currentless_sample(wheel, offset_a + ((k % 2 == 0) ? noise_a : -noise_a));
  }
}

}  // namespace

TEST_GROUP(CurrentOffset) {
  Estimator estimator;
};

TEST(CurrentOffset, ReadingsPassUnchangedUntilTheFirstBlockIsComplete) {
  feed(estimator, 0, 0.05, 0.02, kBlock - 1);
  CHECK_FALSE(estimator.calibrated(0));
  DOUBLES_EQUAL(1.25, estimator.corrected_a(0, 1.25), 0.0);
}

TEST(CurrentOffset, AFullBlockIsAveragedAndSubtracted) {
  feed(estimator, 2, 0.05, 0.02, kBlock);
  CHECK_TRUE(estimator.calibrated(2));
  DOUBLES_EQUAL(0.05, estimator.offset_a(2), 1e-12);
  DOUBLES_EQUAL(1.2, estimator.corrected_a(2, 1.25), 1e-12);
  CHECK_FALSE(estimator.calibrated(0));  // each wheel on its own
  DOUBLES_EQUAL(1.25, estimator.corrected_a(0, 1.25), 0.0);
}

TEST(CurrentOffset, AVectorOfReadingsIsCorrectedPerWheel) {
  feed(estimator, 0, 0.05, 0.0, kBlock);
  feed(estimator, 2, -0.03, 0.0, kBlock);
  Eigen::Vector3d readings(1.0, 2.0, 3.0);
  estimator.correct(readings);
  DOUBLES_EQUAL(0.95, readings(0), 1e-12);
  DOUBLES_EQUAL(2.0, readings(1), 0.0);
  DOUBLES_EQUAL(3.03, readings(2), 1e-12);
}

TEST(CurrentOffset, ARestartedBlockDropsItsPartialSamples) {
  feed(estimator, 1, 0.5, 0.0, kBlock / 2);  // then the motor carried current
  estimator.restart_block(1);
  feed(estimator, 1, 0.02, 0.0, kBlock);
  DOUBLES_EQUAL(0.02, estimator.offset_a(1), 1e-12);
}

TEST(CurrentOffset, EachBlockReplacesTheEstimateSoADriftIsFollowed) {
  feed(estimator, 0, 0.02, 0.01, kBlock);
  feed(estimator, 0, 0.04, 0.01, kBlock);
  DOUBLES_EQUAL(0.04, estimator.offset_a(0), 1e-12);
}

TEST(CurrentOffset, ResetForgetsTheEstimate) {
  feed(estimator, 0, 0.02, 0.0, kBlock);
  estimator.reset();
  CHECK_FALSE(estimator.calibrated(0));
  DOUBLES_EQUAL(0.0, estimator.offset_a(0), 0.0);
}
