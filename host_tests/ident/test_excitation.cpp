// Eigen and the standard headers before CppUTest (its leak checker redefines new).
#include <Eigen/Core>
#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "CppUTest/TestHarness.h"
#include "ident_fixture.hpp"
#include "kiwi/ident/excitation.hpp"

using namespace kiwi::ident;

TEST_GROUP(Excitation){};

TEST(Excitation, PrbsHasMaximumLengthPeriodAndBalance) {
  for (int order = 2; order <= 16; ++order) {
    const std::size_t period = (1U << order) - 1U;
    const std::vector<double> bits = prbs(order, 1.0, 1, 2 * period, 1);
    for (std::size_t k = 0; k < period; ++k) {
      DOUBLES_EQUAL(bits[k], bits[k + period], 0.0);
    }
    // A maximum-length sequence has one more +1 than -1 per period and no shorter period.
    double sum = 0.0;
    for (std::size_t k = 0; k < period; ++k) {
      sum += bits[k];
    }
    DOUBLES_EQUAL(1.0, sum, 0.0);
    for (std::size_t shorter = 1; shorter < period; ++shorter) {
      if (period % shorter != 0) {
        continue;
      }
      bool repeats = true;
      for (std::size_t k = 0; k < period && repeats; ++k) {
        repeats = bits[k] == bits[(k + shorter) % period];
      }
      CHECK_FALSE(repeats);
    }
  }
}

TEST(Excitation, PrbsHoldsEachBitAndKeepsItsAmplitude) {
  const std::vector<double> bits = prbs(7, 2.5, 4, 400, 5);
  CHECK_EQUAL(400U, bits.size());
  for (std::size_t k = 0; k < bits.size(); ++k) {
    DOUBLES_EQUAL(2.5, std::fabs(bits[k]), 0.0);
    DOUBLES_EQUAL(bits[k - k % 4], bits[k], 0.0);
  }
}

TEST(Excitation, StepsHoldEachLevel) {
  const std::vector<double> v = voltage_steps({1.0, -2.0, 3.0}, 5);
  CHECK_EQUAL(15U, v.size());
  DOUBLES_EQUAL(1.0, v[4], 0.0);
  DOUBLES_EQUAL(-2.0, v[5], 0.0);
  DOUBLES_EQUAL(3.0, v[14], 0.0);
}

TEST(Excitation, ChirpSweepsItsFrequencyWithinItsAmplitude) {
  const double period_s = 1e-3;
  const std::vector<double> v = chirp(2.0, 1.0, 21.0, period_s, 2000);
  DOUBLES_EQUAL(0.0, v[0], 1e-12);
  int early_crossings = 0;
  int late_crossings = 0;
  for (std::size_t k = 1; k < v.size(); ++k) {
    CHECK(std::fabs(v[k]) <= 2.0);
    if ((v[k - 1] < 0.0) != (v[k] < 0.0)) {
      (k < 1000 ? early_crossings : late_crossings) += 1;
    }
  }
  // Instantaneous frequency 1 -> 21 Hz over 2 s: 6 Hz mean in the first second, 16 Hz in the second.
  CHECK(early_crossings >= 11 && early_crossings <= 13);
  CHECK(late_crossings >= 31 && late_crossings <= 33);
}

TEST(Excitation, MotionComesBackToItsStartWithinTheLimits) {
  const double period_s = 1e-3;
  const MotionLimits limits;
  const std::vector<Eigen::Vector3d> twists =
      zero_mean_motion({{1, 0, 0}, {0, 1, 0}, {0.3, 0, 1}, {0, 0, -1}}, 1.5, 0.2, period_s, limits, 0.8);
  const PoseExtent extent = pose_extent(twists, period_s);
  DOUBLES_EQUAL(0.8 * limits.max_distance_m, extent.max_distance_m, 1e-3);
  CHECK(extent.max_heading_rad <= 0.8 * limits.max_heading_rad + 1e-6);
  DOUBLES_EQUAL(0.0, extent.final_pose(0), 1e-9);
  DOUBLES_EQUAL(0.0, extent.final_pose(1), 1e-9);
  DOUBLES_EQUAL(0.0, extent.final_pose(2), 1e-9);
  // Zero mean: every twist component integrates to nothing.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& t : twists) {
    sum += t;
  }
  CHECK(sum.cwiseAbs().maxCoeff() * period_s < 1e-9);
}

TEST(Excitation, WheelReferencesIntegrateTheWheelSpeeds) {
  const auto p = ident_test::realistic();
  const double period_s = 1e-3;
  const std::vector<Eigen::Vector3d> twists(100, Eigen::Vector3d(0.2, 0.0, 0.0));
  const auto refs = wheel_references(p, twists, period_s);
  const Eigen::Vector3d speed = kiwi::model::wheel_speeds_from_twist_matrix<double>(p.geometry) * twists[0];
  for (std::size_t w = 0; w < 3; ++w) {
    DOUBLES_EQUAL(speed(static_cast<Eigen::Index>(w)), refs[99].speed_rad_s[w], 1e-12);
    DOUBLES_EQUAL(99 * period_s * speed(static_cast<Eigen::Index>(w)), refs[99].angle_rad[w], 1e-12);
  }
}

TEST(Excitation, FeedforwardOfAConstantSpeedIsBackEmfPlusFriction) {
  const auto p = ident_test::realistic();
  const Eigen::Vector3d twist(0.0, 0.0,
                              1.0);  // pure yaw: every wheel at the same speed, no rotating-frame load
  const std::vector<Eigen::Vector3d> twists(10, twist);
  const auto v = feedforward_voltages(p, 0.0, twists, 1e-3, 24.0);
  const Eigen::Vector3d speed = kiwi::model::wheel_speeds_from_twist_matrix<double>(p.geometry) * twist;
  const auto& m = p.motors[0];
  const double expected =
      m.resistance_ohm * m.resultant_damping_nm_s_per_rad * speed(0) / m.torque_constant_nm_per_a +
      m.speed_constant_v_s_per_rad / p.gear_ratio * speed(0);
  DOUBLES_EQUAL(expected, v[5][0], 1e-9);
}

TEST(Excitation, TrackingCorrectsAngleAndSpeedErrorsAndClips) {
  WheelReference ref;
  ref.angle_rad = {1.0, 0.0, 0.0};
  ref.speed_rad_s = {0.0, 2.0, 0.0};
  const TrackingGains gains{8.0, 0.3};
  const auto v = tracking_voltage({1.0, 1.0, 1.0}, ref, {0.5, 0.0, 0.0}, {0.0, 1.0, 0.0}, gains, 3.0);
  DOUBLES_EQUAL(3.0, v[0], 1e-12);  // 1 + 8·0.5 = 5, clipped to 3
  DOUBLES_EQUAL(1.3, v[1], 1e-12);
  DOUBLES_EQUAL(1.0, v[2], 1e-12);
}
