// Each safety check trips after its condition lasted its trip time, not
// before, and restarts its count when the condition goes away.
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "kiwi/firmware/float_bits.hpp"
#include "kiwi/firmware/safety_monitor.hpp"
#include "kiwi/protocol/frames.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

using kiwi::firmware::SafetyLimits;
using kiwi::firmware::SafetyMonitor;
using kiwi::firmware::SafetySample;
namespace fault = kiwi::protocol::fault;

TEST_GROUP(SafetyMonitor) {
  SafetyMonitor monitor;
  SafetyLimits limits;
  SafetySample healthy;

  void setup() override {
    healthy.bus_voltage_v = 24.0F;
    healthy.power_stage_on = true;
    healthy.innovation_valid = true;
    healthy.wheel_speed_rad_s = {5.0F, 5.0F, 5.0F};
    healthy.motor_voltage_v = {3.0F, 3.0F, 3.0F};
  }

  // Feeds `sample` for `ticks` ticks and returns what tripped on the last one.
  std::uint16_t feed(const SafetySample& sample, std::uint32_t ticks) {
    std::uint16_t tripped = 0;
    for (std::uint32_t i = 0; i < ticks; ++i) {
      tripped = monitor.check(sample, limits);
    }
    return tripped;
  }

  // Trips exactly on tick `trip_ticks`, and the count restarts after one good tick.
  void check_trips_after(const SafetySample& bad, std::uint32_t trip_ticks, std::uint16_t bit) {
    LONGS_EQUAL(0, feed(bad, trip_ticks - 1) & bit);
    LONGS_EQUAL(0, feed(healthy, 1) & bit);
    LONGS_EQUAL(0, feed(bad, trip_ticks - 1) & bit);
    LONGS_EQUAL(bit, feed(bad, 1) & bit);
  }
};

TEST(SafetyMonitor, AHealthySampleTripsNothing) {
  LONGS_EQUAL(0, feed(healthy, 10000));
}

TEST(SafetyMonitor, OverCurrentOnAnyWheel) {
  SafetySample bad = healthy;
  bad.motor_current_a[2] = -15.5F;
  check_trips_after(bad, limits.over_current_ticks, fault::over_current);
}

TEST(SafetyMonitor, StalledWheelNeedsVoltageWithoutSpeed) {
  SafetySample bad = healthy;
  bad.motor_voltage_v[1] = 8.0F;
  bad.wheel_speed_rad_s[1] = 0.1F;
  check_trips_after(bad, limits.stall_ticks, fault::stalled_wheel);

  SafetySample slow_but_unpowered = healthy;
  slow_but_unpowered.wheel_speed_rad_s[1] = 0.0F;  // 3 V < 6 V: holding still is fine
  monitor.reset();
  LONGS_EQUAL(0, feed(slow_but_unpowered, 2 * limits.stall_ticks));
}

TEST(SafetyMonitor, EncoderFaultFromTheInnovation) {
  SafetySample bad = healthy;
  bad.angle_innovation_rad[0] = 0.6F;
  check_trips_after(bad, limits.innovation_ticks, fault::encoder_fault);
}

TEST(SafetyMonitor, InnovationIsIgnoredWithoutAnObserver) {
  SafetySample open_loop = healthy;
  open_loop.angle_innovation_rad[0] = 5.0F;
  open_loop.innovation_valid = false;
  LONGS_EQUAL(0, feed(open_loop, 10 * limits.innovation_ticks));
}

TEST(SafetyMonitor, BusUnderVoltageOnlyWithThePowerStageOn) {
  SafetySample bad = healthy;
  bad.bus_voltage_v = 8.0F;
  check_trips_after(bad, limits.bus_voltage_ticks, fault::bus_under_voltage);
  SafetySample off = bad;
  off.power_stage_on = false;
  monitor.reset();
  LONGS_EQUAL(0, feed(off, 100));
}

TEST(SafetyMonitor, BusOverVoltageInEveryState) {
  SafetySample bad = healthy;
  bad.bus_voltage_v = 31.0F;
  bad.power_stage_on = false;
  check_trips_after(bad, limits.bus_voltage_ticks, fault::bus_over_voltage);
}

TEST(SafetyMonitor, ConsecutiveTickOverruns) {
  SafetySample bad = healthy;
  bad.tick_overran = true;
  check_trips_after(bad, limits.overrun_trip_count, fault::tick_overrun);
}

TEST(SafetyMonitor, DriverFaultLineTripsAtOnce) {
  SafetySample bad = healthy;
  bad.driver_fault = true;
  LONGS_EQUAL(fault::driver_fault, feed(bad, 1));
}

TEST(SafetyMonitor, ResetRestartsEveryCount) {
  SafetySample bad = healthy;
  bad.motor_current_a[0] = 20.0F;
  feed(bad, limits.over_current_ticks - 1);
  monitor.reset();
  LONGS_EQUAL(0, feed(bad, limits.over_current_ticks - 1));
}

// ------------------------------------------------- current-sense plausibility

namespace {

// A driven winding that obeys u - k_e*w = R*i: 3.4 V across 1.7 ohm, 2 A.
SafetySample measured_winding(const SafetySample& base) {
  SafetySample sample = base;
  sample.currents_measured = true;
  sample.winding_valid = true;
  sample.motor_current_a = {2.0F, 2.0F, 2.0F};
  sample.winding_voltage_v = {3.4F, 3.4F, 3.4F};
  sample.winding_drop_v = {3.4F, 3.4F, 3.4F};
  return sample;
}

}  // namespace

TEST(SafetyMonitor, AConsistentWindingTripsNothing) {
  LONGS_EQUAL(0, feed(measured_winding(healthy), 10000));
  // At standstill with the bridges open, noise-sized readings are fine.
  SafetySample resting = healthy;
  resting.power_stage_on = false;
  resting.currents_measured = true;
  resting.currentless = {true, true, true};
  resting.motor_current_a = {0.05F, -0.04F, 0.0F};
  LONGS_EQUAL(0, feed(resting, 10000));
}

TEST(SafetyMonitor, OpenCircuitIsVoltageAcrossTheWindingWithoutCurrent) {
  SafetySample bad = measured_winding(healthy);
  bad.winding_voltage_v[1] = -6.0F;
  bad.winding_drop_v[1] = 0.1F;
  bad.motor_current_a[1] = 0.06F;
  check_trips_after(bad, limits.open_circuit_ticks, fault::motor_open_circuit);
  LONGS_EQUAL(0, feed(bad, 1) & fault::current_sense);  // named as the open circuit only

  // Little voltage across the winding (cruising near the back-EMF): no current is expected.
  SafetySample cruising = bad;
  cruising.winding_voltage_v[1] = 1.0F;
  monitor.reset();
  LONGS_EQUAL(0, feed(cruising, 10 * limits.open_circuit_ticks));
  // Without measured currents (no shunts) nothing can be said.
  SafetySample unmeasured = bad;
  unmeasured.currents_measured = false;
  monitor.reset();
  LONGS_EQUAL(0, feed(unmeasured, 10 * limits.open_circuit_ticks));
}

TEST(SafetyMonitor, CurrentWithTheBridgesOpenIsASensorOffset) {
  SafetySample bad = healthy;
  bad.power_stage_on = false;
  bad.currents_measured = true;
  bad.currentless = {true, true, true};
  bad.motor_current_a[2] = -0.8F;
  check_trips_after(bad, limits.current_offset_ticks, fault::current_sense);
  SafetySample braked = bad;  // a shorted, rolling motor does carry current
  braked.currentless = {false, false, false};
  monitor.reset();
  LONGS_EQUAL(0, feed(braked, 10 * limits.current_offset_ticks));
}

TEST(SafetyMonitor, AWindingEquationResidualWhileDrivingIsACurrentSenseFault) {
  SafetySample bad = measured_winding(healthy);
  bad.motor_current_a[0] = 4.0F;  // reads 2 A high: R*i = 6.8 V against 3.4 V across the winding
  bad.winding_drop_v[0] = 6.8F;   // |6.8 - 3.4| > 1.5 + 0.3 * 3.4
  check_trips_after(bad, limits.current_residual_ticks, fault::current_sense);
  SafetySample hot_winding = measured_winding(healthy);  // R 30 % high at 10 A: 22.1 V across, R*i 17 V
  hot_winding.winding_voltage_v = {22.1F, 22.1F, 22.1F};
  hot_winding.winding_drop_v = {17.0F, 17.0F, 17.0F};
  hot_winding.motor_current_a = {10.0F, 10.0F, 10.0F};
  monitor.reset();
  LONGS_EQUAL(0, feed(hot_winding, 10 * limits.current_residual_ticks));
  SafetySample not_driven = bad;
  not_driven.winding_valid = false;
  monitor.reset();
  LONGS_EQUAL(0, feed(not_driven, 10 * limits.current_residual_ticks));
}

// What identification is for: on a robot 35 % off its file (k_e and R low),
// a 6 V pulse with the wheel at 5 V of back-EMF leaves 3.2 V of residual.
TEST(SafetyMonitor, AnExcitationRunMeasuresTheConstantsTheWindingEquationNeeds) {
  SafetySample off_its_file = measured_winding(healthy);
  off_its_file.winding_voltage_v = {-1.7F, 3.4F, 3.4F};  // 6 V - 1.54 * 5 V: the file's k_e
  off_its_file.winding_drop_v = {1.54F, 3.4F, 3.4F};     // 1.54 * 1 V: the file's R
  check_trips_after(off_its_file, limits.current_residual_ticks, fault::current_sense);
  SafetySample under_test = off_its_file;
  under_test.motor_constants_under_test = true;
  monitor.reset();
  LONGS_EQUAL(0, feed(under_test, 10 * limits.current_residual_ticks));
  SafetySample open_under_test = under_test;  // needs no constants: still checked
  open_under_test.winding_voltage_v[1] = 6.0F;
  open_under_test.motor_current_a[1] = 0.0F;
  monitor.reset();
  check_trips_after(open_under_test, limits.open_circuit_ticks, fault::motor_open_circuit);
}

TEST(SafetyMonitor, AnEncoderSpeedJumpIsAGlitchAndTripsAtOnce) {
  SafetySample moving = healthy;
  moving.encoders_valid = true;
  moving.encoder_speed_rad_s = {5.0F, -8.0F, 3.0F};
  LONGS_EQUAL(0, feed(moving, 100));
  SafetySample accelerating = moving;  // 20 rad/s in one tick: hard, but within the limit
  accelerating.encoder_speed_rad_s[1] = 12.0F;
  LONGS_EQUAL(0, feed(accelerating, 1));
  SafetySample glitch = accelerating;
  glitch.encoder_speed_rad_s[1] = 12.0F + limits.encoder_jump_rad_s + 1.0F;
  LONGS_EQUAL(fault::encoder_fault, feed(glitch, 1));
  // Never on the first sample after a reset (nothing to compare with), and only while driving.
  monitor.reset();
  LONGS_EQUAL(0, feed(glitch, 1));
  SafetySample parked_glitch = moving;
  parked_glitch.power_stage_on = false;
  parked_glitch.encoder_speed_rad_s[1] = 200.0F;
  LONGS_EQUAL(0, feed(parked_glitch, 1));
}

// The comparisons and the finiteness test on the float's bits that the tick
// uses without an FPU give the float operation's result for every x: special values, every exponent's edges,
// and random bit patterns, against limits from zero up to +inf.
TEST_GROUP(FloatCompare){};

TEST(FloatCompare, OnTheBitsItIsTheFloatComparisonForEveryValue) {
  using kiwi::firmware::on_bits::above;
  using kiwi::firmware::on_bits::below;
  using kiwi::firmware::on_bits::magnitude_above;
  using kiwi::firmware::on_bits::magnitude_below;
  std::mt19937 random(18);
  std::vector<std::uint32_t> patterns = {
      0x00000000U, 0x80000000U, 0x00000001U, 0x80000001U, 0x007FFFFFU, 0x00800000U, 0x3F800000U, 0xBF800000U,
      0x7F7FFFFFU, 0xFF7FFFFFU, 0x7F800000U, 0xFF800000U, 0x7F800001U, 0x7FC00000U, 0xFFC00000U, 0xFFFFFFFFU};
  const std::vector<float> limits = {
      0.0F, -0.0F, 1e-40F, 0.3F, 0.5F, 9.0F, 15.0F, 3.4e38F, std::numeric_limits<float>::infinity()};
  for (const float limit : limits) {  // x at and around each limit
    const auto b = std::bit_cast<std::uint32_t>(limit);
    for (const std::uint32_t near : {b, b + 1U, b - 1U, b | 0x80000000U, (b | 0x80000000U) + 1U}) {
      patterns.push_back(near);
    }
  }
  for (int k = 0; k < 100000; ++k) {
    patterns.push_back(static_cast<std::uint32_t>(random()));
  }
  std::string first_disagreement;
  for (const float limit : limits) {
    for (const std::uint32_t pattern : patterns) {
      const float x = std::bit_cast<float>(pattern);
      const bool agrees = above(x, limit) == (x > limit) && below(x, limit) == (x < limit) &&
                          magnitude_above(x, limit) == (std::fabs(x) > limit) &&
                          magnitude_below(x, limit) == (std::fabs(x) < limit) &&
                          (kiwi::firmware::on_bits::not_finite_bit(x) == 0) == std::isfinite(x) &&
                          kiwi::firmware::on_bits::equal(x, limit) == (x == limit) &&
                          kiwi::firmware::on_bits::equal(x, x) == (x == x);
      if (!agrees && first_disagreement.empty()) {
        first_disagreement = "bits " + std::to_string(pattern) + " against " + std::to_string(limit);
      }
    }
  }
  STRCMP_EQUAL("", first_disagreement.c_str());
}
