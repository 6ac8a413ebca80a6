// Odometry from encoder counts: the pose in F5 for motions whose end pose is
// known in closed form, with counts quantised as a real encoder would, summed
// into the totals the tick publishes.
#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdint>

#include "eigen_checks.hpp"
#include "kiwi/firmware/odometry.hpp"
#include "kiwi/model/builtin_parameters.hpp"
#include "kiwi/model/kinematics.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;

// Turns a body twist into the integer counts an encoder delivers per tick,
// carrying the fractions so nothing is lost over many ticks.
class QuantisedEncoders {
 public:
  QuantisedEncoders(const kiwi::model::Geometry& geometry, double counts_per_rev)
      : wheel_from_twist_(kiwi::model::wheel_speeds_from_twist_matrix<double>(geometry)),
        counts_per_rad_(counts_per_rev / (2.0 * kPi)) {}

  std::array<std::int16_t, 3> tick(const Eigen::Vector3d& twist, double dt_s) {
    const Eigen::Vector3d counts = wheel_from_twist_ * twist * dt_s * counts_per_rad_ + carry_;
    std::array<std::int16_t, 3> whole{};
    for (int w = 0; w < 3; ++w) {
      const double rounded = std::round(counts(w));
      whole[static_cast<std::size_t>(w)] = static_cast<std::int16_t>(rounded);
      carry_(w) = counts(w) - rounded;
    }
    return whole;
  }

 private:
  Eigen::Matrix3d wheel_from_twist_;
  double counts_per_rad_;
  Eigen::Vector3d carry_ = Eigen::Vector3d::Zero();
};

}  // namespace

TEST_GROUP(Odometry) {
  kiwi::model::Parameters parameters = kiwi::model::ethon_paper_parameters();
  double counts_per_rev = parameters.encoder_counts_per_wheel_rev();
  double rad_per_count = 2.0 * kPi / counts_per_rev;
  // The largest position error one count of quantisation can cause.
  double count_m = parameters.geometry.wheel_radius_m * rad_per_count * 3.0;

  kiwi::firmware::EncoderTotals totals;  // the tick's

  // Ticks at 1 kHz; the main loop looks every update_every ticks.
  void drive(kiwi::firmware::Odometry & odometry, const Eigen::Vector3d& twist, double seconds,
             kiwi::firmware::EncoderTotals& tick_totals, int update_every = 1) {
    QuantisedEncoders encoders(parameters.geometry, counts_per_rev);
    const int ticks = static_cast<int>(std::lround(seconds / 0.001));
    for (int i = 0; i < ticks; ++i) {
      const std::array<std::int16_t, 3> counts = encoders.tick(twist, 0.001);
      for (std::size_t w = 0; w < 3; ++w) {
        tick_totals.counts[w] += static_cast<std::uint32_t>(static_cast<std::int32_t>(counts[w]));
      }
      ++tick_totals.ticks;
      if ((i + 1) % update_every == 0 || i + 1 == ticks) {
        odometry.update(tick_totals);
      }
    }
  }
  void drive(kiwi::firmware::Odometry & odometry, const Eigen::Vector3d& twist, double seconds) {
    drive(odometry, twist, seconds, totals);
  }
};

TEST(Odometry, StartsAtTheOrigin) {
  const kiwi::firmware::Odometry odometry(parameters.geometry, rad_per_count, 10);
  DOUBLES_EQUAL(0.0, odometry.pose().x_m, 0.0);
  DOUBLES_EQUAL(0.0, odometry.pose().y_m, 0.0);
  DOUBLES_EQUAL(0.0, odometry.pose().heading_rad, 0.0);
}

TEST(Odometry, StraightAlongXiThenAlongEta) {
  kiwi::firmware::Odometry odometry(parameters.geometry, rad_per_count, 10);
  drive(odometry, Eigen::Vector3d(0.5, 0.0, 0.0), 2.0);
  DOUBLES_EQUAL(1.0, odometry.pose().x_m, count_m);
  DOUBLES_EQUAL(0.0, odometry.pose().y_m, count_m);
  drive(odometry, Eigen::Vector3d(0.0, -0.25, 0.0), 2.0);
  DOUBLES_EQUAL(1.0, odometry.pose().x_m, 2 * count_m);
  DOUBLES_EQUAL(-0.5, odometry.pose().y_m, 2 * count_m);
  DOUBLES_EQUAL(0.0, odometry.pose().heading_rad, 1e-3);
}

TEST(Odometry, RotationInPlaceTurnsTheHeadingOnly) {
  kiwi::firmware::Odometry odometry(parameters.geometry, rad_per_count, 10);
  drive(odometry, Eigen::Vector3d(0.0, 0.0, kPi / 2), 1.0);  // a quarter turn
  DOUBLES_EQUAL(kPi / 2, odometry.pose().heading_rad, 1e-3);
  DOUBLES_EQUAL(0.0, odometry.pose().x_m, count_m);
  DOUBLES_EQUAL(0.0, odometry.pose().y_m, count_m);
}

TEST(Odometry, HeadingWrapsToPlusMinusPi) {
  kiwi::firmware::Odometry odometry(parameters.geometry, rad_per_count, 10);
  drive(odometry, Eigen::Vector3d(0.0, 0.0, kPi / 2), 3.0);  // 270 degrees = -90
  DOUBLES_EQUAL(-kPi / 2, odometry.pose().heading_rad, 1e-3);
}

TEST(Odometry, ForwardWhileTurningDrawsACircleBackToTheStart) {
  kiwi::firmware::Odometry odometry(parameters.geometry, rad_per_count, 10);
  // v = 0.4 m/s along ξ with ω = 0.8 rad/s: a circle of radius 0.5 m, centre (0, 0.5).
  const double period_s = 2.0 * kPi / 0.8;
  drive(odometry, Eigen::Vector3d(0.4, 0.0, 0.8), period_s / 4);
  DOUBLES_EQUAL(0.5, odometry.pose().x_m, 5e-3);
  DOUBLES_EQUAL(0.5, odometry.pose().y_m, 5e-3);
  DOUBLES_EQUAL(kPi / 2, odometry.pose().heading_rad, 5e-3);
  drive(odometry, Eigen::Vector3d(0.4, 0.0, 0.8), 3 * period_s / 4);
  DOUBLES_EQUAL(0.0, odometry.pose().x_m, 5e-3);
  DOUBLES_EQUAL(0.0, odometry.pose().y_m, 5e-3);
}

TEST(Odometry, PoseIncludesCountsNotYetIntegrated) {
  kiwi::firmware::Odometry odometry(parameters.geometry, rad_per_count, 10);
  drive(odometry, Eigen::Vector3d(1.0, 0.0, 0.0), 0.003);  // 3 of 10 ticks of a batch
  DOUBLES_EQUAL(0.003, odometry.pose().x_m, count_m);
  CHECK(odometry.pose().x_m > 0.0);
}

TEST(Odometry, BatchingDoesNotChangeTheResult) {
  kiwi::firmware::Odometry every_tick(parameters.geometry, rad_per_count, 1);
  kiwi::firmware::Odometry batched(parameters.geometry, rad_per_count, 10);
  kiwi::firmware::EncoderTotals batched_totals;
  drive(every_tick, Eigen::Vector3d(0.3, 0.2, 1.1), 5.0);
  drive(batched, Eigen::Vector3d(0.3, 0.2, 1.1), 5.0, batched_totals);
  DOUBLES_EQUAL(every_tick.pose().x_m, batched.pose().x_m, 1e-5);
  DOUBLES_EQUAL(every_tick.pose().y_m, batched.pose().y_m, 1e-5);
  DOUBLES_EQUAL(every_tick.pose().heading_rad, batched.pose().heading_rad, 1e-6);
}

TEST(Odometry, ResetReturnsToAGivenPose) {
  kiwi::firmware::Odometry odometry(parameters.geometry, rad_per_count, 10);
  drive(odometry, Eigen::Vector3d(0.5, 0.0, 0.0), 0.105);
  odometry.reset({1.0, 2.0, 0.5});
  DOUBLES_EQUAL(1.0, odometry.pose().x_m, 0.0);
  DOUBLES_EQUAL(2.0, odometry.pose().y_m, 0.0);
  DOUBLES_EQUAL(0.5, odometry.pose().heading_rad, 0.0);
}

TEST(Odometry, AMainLoopThatLooksLateLosesNoCount) {
  kiwi::firmware::Odometry every_tick(parameters.geometry, rad_per_count, 10);
  kiwi::firmware::Odometry late(parameters.geometry, rad_per_count, 10);
  kiwi::firmware::EncoderTotals late_totals;
  drive(every_tick, Eigen::Vector3d(0.3, -0.2, 0.7), 2.0);
  drive(late, Eigen::Vector3d(0.3, -0.2, 0.7), 2.0, late_totals, 37);  // a batch and more between looks
  DOUBLES_EQUAL(every_tick.pose().x_m, late.pose().x_m, 1e-4);
  DOUBLES_EQUAL(every_tick.pose().y_m, late.pose().y_m, 1e-4);
  DOUBLES_EQUAL(every_tick.pose().heading_rad, late.pose().heading_rad, 1e-4);
}

TEST(Odometry, TotalsThatWrapPast32BitsStillGiveTheIncrement) {
  kiwi::firmware::Odometry odometry(parameters.geometry, rad_per_count, 1);
  totals.counts = {0xFFFFFFF0U, 0xFFFFFFF0U, 0xFFFFFFF0U};
  totals.ticks = 0xFFFFFFFFU;
  odometry.update(totals);
  odometry.reset();                                      // these totals are the reference now
  drive(odometry, Eigen::Vector3d(0.5, 0.0, 0.0), 1.0);  // wraps after 16 counts
  DOUBLES_EQUAL(0.5, odometry.pose().x_m, count_m);
  DOUBLES_EQUAL(0.0, odometry.pose().y_m, count_m);
}

TEST(Odometry, TheReportIsTheLastIntegratedBatchInFloat) {
  kiwi::firmware::Odometry odometry(parameters.geometry, rad_per_count, 10);
  drive(odometry, Eigen::Vector3d(1.0, 0.0, 0.0), 0.013);  // one batch and 3 ticks
  DOUBLES_EQUAL(0.010, odometry.report().x_m, count_m);
  DOUBLES_EQUAL(0.013, odometry.pose().x_m, count_m);
}
