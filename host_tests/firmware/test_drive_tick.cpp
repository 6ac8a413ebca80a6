// The drive tick: sensors to controller to duties, the safety checks on what a tick saw, tick timing.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "app_test_names.hpp"
#include "eigen_checks.hpp"

TEST_GROUP(DriveTick) {
  AppHarness<> h;

  void reach_full_speed() {
    h.enable();
    h.hold_twist(1.0F, 0.0F, 0.0F, kFullRampTicks);
    DOUBLES_EQUAL(1.0, h.controller.last_twist(0), 1e-6);
  }
};

TEST(DriveTick, NothingMovesBeforeEnable) {
  constexpr int kDisabledTicks = 10;
  h.twist(0.5F, 0.0F, 0.0F);
  h.tick(kDisabledTicks);
  LONGS_EQUAL(0, h.controller.steps);
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
  check_outputs_off(h, BridgeMode::coast);
}

TEST(DriveTick, ControllerSeesEncoderIncrementsCurrentsAndBusVoltage) {
  h.enable();
  h.fake.encoders.advance({100, -50, 0});
  h.fake.analog.sample().motor_current_a = {1.0F, -2.0F, 0.5F};
  h.fake.analog.sample().bus_voltage_v = 23.0F;
  h.tick();
  const float rad_per_count =
      6.2831853F / static_cast<float>(kiwi::test::test_config().encoder_counts_per_wheel_rev);
  CHECK_MATRIX_NEAR(Vector3f(100 * rad_per_count, -50 * rad_per_count, 0.0F),
                    h.controller.last_input.wheel_angle_increment_rad, 1e-6);
  CHECK_MATRIX_NEAR(Vector3f(1.0F, -2.0F, 0.5F), h.controller.last_input.motor_current_a, 0.0);
  CHECK_TRUE(h.controller.last_input.currents_valid);
  DOUBLES_EQUAL(23.0, h.controller.last_input.bus_voltage_v, 0.0);
}

TEST(DriveTick, ChannelWiringIsUndoneAtTheHardwareBoundary) {
  CHECK_EQUAL(
      static_cast<int>(Status::ok),
      static_cast<int>(h.parameter(Operation::write, ParameterIndex::motor_2_polarity, -1000).status));
  CHECK_EQUAL(
      static_cast<int>(Status::ok),
      static_cast<int>(h.parameter(Operation::write, ParameterIndex::encoder_3_direction, -1000).status));
  h.controller.voltage_offset_v = Vector3f(12.0F, -6.0F, 6.0F);
  h.enable();
  h.fake.encoders.advance({100, -50, 40});
  h.fake.analog.sample().motor_current_a = {1.0F, -2.0F, 0.5F};
  h.fake.analog.sample().bus_voltage_v = 24.0F;
  h.tick();
  const float rad_per_count =
      6.2831853F / static_cast<float>(kiwi::test::test_config().encoder_counts_per_wheel_rev);
  // The controller sees the motors' currents and the wheels' increments ...
  CHECK_MATRIX_NEAR(Vector3f(100 * rad_per_count, -50 * rad_per_count, -40 * rad_per_count),
                    h.controller.last_input.wheel_angle_increment_rad, 1e-6);
  CHECK_MATRIX_NEAR(Vector3f(1.0F, 2.0F, 0.5F), h.controller.last_input.motor_current_a, 0.0);
  // ... the bridge of the reversed motor drives the opposite duty, and the
  // telemetry reports the motor's voltage.
  DOUBLES_EQUAL(0.5, h.fake.pwm.duty()[0], 1e-6);
  DOUBLES_EQUAL(0.25, h.fake.pwm.duty()[1], 1e-6);
  DOUBLES_EQUAL(0.25, h.fake.pwm.duty()[2], 1e-6);
  CHECK_MATRIX_NEAR(Vector3f(12.0F, -6.0F, 6.0F), h.app().tick().report().applied_voltage_v, 1e-5);
}

TEST(DriveTick, ChangingAnEncoderDirectionIsNoJumpInTheOdometry) {
  h.fake.encoders.counts_ref() = {30000, 0, 0};
  h.restart();
  h.tick();
  CHECK_EQUAL(
      static_cast<int>(Status::ok),
      static_cast<int>(h.parameter(Operation::write, ParameterIndex::encoder_1_direction, -1000).status));
  h.tick(2 * kOdometryBatchTicks);
  DOUBLES_EQUAL(0.0, h.app().pose().x_m, 0.0);
  DOUBLES_EQUAL(0.0, h.app().pose().heading_rad, 0.0);
}

TEST(DriveTick, DutiesAreTheControllerVoltagesOverTheBusVoltage) {
  h.controller.voltage_offset_v = Vector3f(12.0F, -6.0F, 0.0F);
  h.enable();
  h.tick();
  DOUBLES_EQUAL(0.5, h.fake.pwm.duty()[0], 1e-6);
  DOUBLES_EQUAL(-0.25, h.fake.pwm.duty()[1], 1e-6);
  CHECK_MATRIX_NEAR(Vector3f(12.0F, -6.0F, 0.0F), h.app().tick().report().applied_voltage_v, 1e-5);
}

TEST(DriveTick, DutiesSaturateAtOneAndReportIt) {
  h.controller.voltage_offset_v = Vector3f(48.0F, 0.0F, 0.0F);
  h.enable();
  h.tick();
  DOUBLES_EQUAL(1.0, h.fake.pwm.duty()[0], 0.0);
  h.tick(kHeartbeatPeriodTicks);
  protocol::Heartbeat heartbeat;
  CHECK_TRUE(h.last_sent(heartbeat));
  CHECK_TRUE(heartbeat.voltage_saturated);
}

TEST(DriveTick, EncoderCountersWrapWithoutAJump) {
  h.fake.encoders.counts_ref() = {65530, 10, 0};
  h.restart();
  h.enable();
  h.fake.encoders.counts_ref() = {4, 65534, 0};  // +10 and -12 across the wrap
  h.tick();
  const float rad_per_count =
      6.2831853F / static_cast<float>(kiwi::test::test_config().encoder_counts_per_wheel_rev);
  DOUBLES_EQUAL(10 * rad_per_count, h.controller.last_input.wheel_angle_increment_rad(0), 1e-6);
  DOUBLES_EQUAL(-12 * rad_per_count, h.controller.last_input.wheel_angle_increment_rad(1), 1e-6);
}

TEST(DriveTick, AControllerTakingCountsGetsThemWiredAndTheConfiguredScale) {
  AppHarness<kiwi::fakes::FakeCountingController> counting;
  const float rad_per_count =
      6.2831853F / static_cast<float>(kiwi::test::test_config().encoder_counts_per_wheel_rev);
  DOUBLES_EQUAL(rad_per_count, counting.controller.radians_per_count, 1e-9);
  CHECK_EQUAL(static_cast<int>(Status::ok),
              static_cast<int>(
                  counting.parameter(Operation::write, ParameterIndex::encoder_3_direction, -1000).status));
  counting.enable();
  counting.fake.encoders.advance({100, -50, 40});
  counting.tick();
  CHECK_TRUE((std::array<std::int16_t, 3>{100, -50, -40}) ==
             counting.controller.last_input.wheel_increment_counts);
  // Its speeds from the counts are the tick's wheel speeds, as any controller's.
  DOUBLES_EQUAL(-40 * rad_per_count / counting.controller.tick_s,
                counting.app().tick().report().wheel_speed_rad_s(2), 1e-3);
}

TEST(DriveTick, OpenLoopVoltageModeBypassesTheController) {
  h.enable(protocol::DriveMode::open_loop_voltage);
  h.voltages(Vector3f(6.0F, 0.0F, -12.0F));
  h.tick();
  LONGS_EQUAL(0, h.controller.steps);
  DOUBLES_EQUAL(0.25, h.fake.pwm.duty()[0], 1e-6);
  DOUBLES_EQUAL(-0.5, h.fake.pwm.duty()[2], 1e-6);
}

TEST(DriveTick, WheelSpeedModeDrivesTheTwistOfThoseWheelSpeeds) {
  const auto geometry = kiwi::test::test_config().geometry;
  const Vector3f twist(0.2F, -0.1F, 0.3F);
  const Vector3f wheels = kiwi::model::wheel_speeds_from_twist_matrix<float>(geometry) * twist;
  h.enable(protocol::DriveMode::wheel_speed);
  constexpr int kCommandsStreamed = 40;
  for (int i = 0; i < kCommandsStreamed; ++i) {
    h.wheel_speeds(wheels);
    h.tick(kStreamPeriodTicks);
  }
  CHECK_MATRIX_NEAR(twist, h.controller.last_twist, 1e-3);
}

TEST(DriveTick, TickTimeIsMeasuredAndOverrunsCounted) {
  h.fake.clock.set_cycles_per_read(400);  // two reads a tick: 400 us
  h.tick(kBusTimingPeriodTicks);
  DOUBLES_EQUAL(400.0, h.app().tick().report().last_tick_time_us(kiwi::test::test_config().cycles_per_us),
                0.0);
  LONGS_EQUAL(0, h.app().tick().report().overrun_count);
  protocol::BusTiming timing;
  CHECK_TRUE(h.last_sent(timing));
  DOUBLES_EQUAL(400.0, timing.tick_time_us, 0.05);
  DOUBLES_EQUAL(400.0, timing.tick_time_max_us, 0.05);
  DOUBLES_EQUAL(24.0, timing.bus_voltage_v, 0.005);
  h.fake.clock.set_cycles_per_read(1200);
  h.tick(kOverrunTripCount - 1);  // counted, one short of the trip
  LONGS_EQUAL(kOverrunTripCount - 1, h.app().tick().report().overrun_count);
  LONGS_EQUAL(0, h.app().faults());
}

TEST(DriveTick, BusTimingReportsTheMeanAndTheLongestTickSinceTheLastFrame) {
  // BusTiming every period: the last frame saw a period of ticks, 50 of each.
  constexpr int kTicks = 2 * kBusTimingPeriodTicks + kBusTimingPeriodTicks / 2;
  for (int i = 0; i < kTicks; ++i) {
    h.fake.clock.set_cycles_per_read(i % 2 == 0 ? 300 : 500);
    h.tick();
  }
  protocol::BusTiming timing;
  CHECK_TRUE(h.last_sent(timing));
  DOUBLES_EQUAL(400.0, timing.tick_time_us, 0.05);
  DOUBLES_EQUAL(500.0, timing.tick_time_max_us, 0.05);
}

TEST(DriveTick, BusOverVoltageInAnyState) {
  h.fake.analog.sample().bus_voltage_v = 31.0F;
  h.tick(kBusVoltageTripTicks);
  LONGS_EQUAL(fault::bus_over_voltage, h.app().faults());
  h.tick(1);
  CHECK(h.app().state() == DriveState::fault);
}

TEST(DriveTick, BusUnderVoltageWhileEnabled) {
  h.fake.analog.sample().bus_voltage_v = 8.0F;
  h.tick(10 * kBusVoltageTripTicks);  // disabled: no fault
  LONGS_EQUAL(0, h.app().faults());
  h.enable();
  h.tick(kBusVoltageTripTicks - 1);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::bus_under_voltage, h.app().faults());
}

TEST(DriveTick, ConsecutiveTickOverruns) {
  h.enable();
  h.fake.clock.set_cycles_per_read(1200);  // 1200 us a tick
  h.hold_twist(0.1F, 0.0F, 0.0F, kOverrunTripCount);
  LONGS_EQUAL(0, h.app().faults());  // the last overrun is seen by the next tick
  h.tick(1);
  LONGS_EQUAL(fault::tick_overrun, h.app().faults());
}

TEST(DriveTick, EncoderFaultFromTheObserverInnovation) {
  h.enable();
  h.controller.innovation_rad = Vector3f(0.0F, 0.6F, 0.0F);
  h.hold_twist(0.1F, 0.0F, 0.0F, kInnovationTripTicks - 1);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::encoder_fault, h.app().faults());
}

TEST(DriveTick, GateDriverFaultLine) {
  h.enable();
  h.fake.driver.assert_fault(true);
  h.tick(1);
  LONGS_EQUAL(fault::driver_fault, h.app().faults());
  check_outputs_off(h, BridgeMode::coast);
}

TEST(DriveTick, NonFiniteControllerOutputNeverReachesThePwm) {
  h.enable();
  h.controller.voltage_offset_v = Vector3f(6.0F, 6.0F, 6.0F);
  h.tick(1);
  DOUBLES_EQUAL(0.25, h.fake.pwm.duty()[0], 1e-6);
  h.controller.produce_nan = true;
  h.tick(1);
  LONGS_EQUAL(fault::non_finite, h.app().faults());
  check_outputs_off(h, BridgeMode::coast);
}

TEST(DriveTick, NonFiniteSensorReading) {
  h.enable();
  h.fake.analog.sample().bus_voltage_v = std::numeric_limits<float>::quiet_NaN();
  h.tick(1);
  LONGS_EQUAL(fault::non_finite, h.app().faults());
  check_outputs_off(h, BridgeMode::coast);
}

TEST(DriveTick, OverCurrentCoastsAtOnce) {
  reach_full_speed();
  h.fake.analog.sample().motor_current_a = {0.0F, 15.5F, 0.0F};
  h.hold_twist(1.0F, 0.0F, 0.0F, kOverCurrentTripTicks - 1);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::over_current, h.app().faults());
  check_outputs_off(h, BridgeMode::coast);
  h.tick(1);
  CHECK(h.app().state() == DriveState::fault);
}

TEST(DriveTick, OverCurrentUsesTheEstimateWithoutShunts) {
  h.fake.analog.sample().current_sensing_available = false;
  h.fake.analog.sample().motor_current_a = {50.0F, 50.0F, 50.0F};  // meaningless without shunts
  h.enable();
  h.hold_twist(0.1F, 0.0F, 0.0F, 4 * kOverCurrentTripTicks);  // long past the trip time
  LONGS_EQUAL(0, h.app().faults());
  CHECK_FALSE(h.controller.last_input.currents_valid);
  h.controller.estimated_current_a = Vector3f(0.0F, 0.0F, -16.0F);
  h.hold_twist(0.1F, 0.0F, 0.0F, kOverCurrentTripTicks);
  LONGS_EQUAL(fault::over_current, h.app().faults());
}

TEST(DriveTick, StalledWheel) {
  h.parameter(Operation::write, ParameterIndex::command_timeout_ms, 5000 * 1000);
  h.controller.voltage_offset_v = Vector3f(8.0F, 0.0F, 0.0F);  // the encoders do not move
  h.enable();
  h.tick(kStallTimeTicks - 1);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::stalled_wheel, h.app().faults());
  check_outputs_off(h, BridgeMode::coast);
}
