// The application on fake hardware: the tick, motion modes, telemetry, the
// safety reactions, bad input, parameters over CAN and HIL mode.
#include <cmath>
#include <cstdint>
#include <limits>

#include "app_test_support.hpp"
#include "eigen_checks.hpp"

using kiwi::fakes::FakeController;
using kiwi::fakes::FakeGainSetController;
using kiwi::hal::BridgeMode;
using kiwi::test::AppHarness;
using kiwi::test::DriveState;
using kiwi::test::ParameterIndex;
using kiwi::test::StateCommandCode;
using kiwi::test::Vector3f;
namespace protocol = kiwi::protocol;
namespace fault = kiwi::protocol::fault;
using Operation = kiwi::protocol::ParameterOperation;
using Status = kiwi::protocol::ParameterStatus;

namespace {

constexpr float kTickS = 0.001F;
constexpr int kTicksPerSecond = 1000;
constexpr int kCommandTimeoutTicks = 100;        // command_timeout_ms default
constexpr int kFirstCommandTimeoutTicks = 1000;  // first_command_timeout_ms default
constexpr int kHeartbeatPeriodTicks = 100;       // heartbeat_period_ms default

void check_outputs_off(AppHarness<>& h, BridgeMode expected_mode) {
  CHECK(h.fake.pwm.mode() == expected_mode);
  DOUBLES_EQUAL(0.0, h.fake.pwm.duty()[0], 0.0);
  DOUBLES_EQUAL(0.0, h.fake.pwm.duty()[1], 0.0);
  DOUBLES_EQUAL(0.0, h.fake.pwm.duty()[2], 0.0);
  CHECK_EQUAL(expected_mode == BridgeMode::brake, h.fake.driver.enabled());
}

}  // namespace

// ---------------------------------------------------------------- the tick

TEST_GROUP(Application) {
  AppHarness<> h;
};

TEST(Application, BeginMakesTheOutputsSafeAndProgramsTheFilters) {
  CHECK(h.app().state() == DriveState::switch_on_disabled);
  check_outputs_off(h, BridgeMode::coast);
  LONGS_EQUAL(3, h.fake.can.filters().size());
  CHECK_TRUE(h.app().parameters_from_defaults());
  LONGS_EQUAL(1, h.app().node_id());
}

TEST(Application, NothingMovesBeforeEnable) {
  h.twist(0.5F, 0.0F, 0.0F);
  h.tick(10);
  LONGS_EQUAL(0, h.controller.steps);
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
  check_outputs_off(h, BridgeMode::coast);
}

TEST(Application, NothingMovesAfterEnableUntilACommandArrives) {
  h.enable();
  h.tick(50);
  CHECK_MATRIX_NEAR(Vector3f::Zero(), h.controller.last_twist, 0.0);
  LONGS_EQUAL(1, h.controller.resets);
  CHECK(h.fake.pwm.mode() == BridgeMode::drive);
  CHECK_TRUE(h.fake.driver.enabled());
}

TEST(Application, TwistIsRampedAtTheAccelerationLimit) {
  h.enable();
  h.twist(1.0F, 0.0F, 0.0F);
  h.tick(1);
  DOUBLES_EQUAL(2.0 * kTickS, h.controller.last_twist(0), 1e-6);  // 2 m/s^2 default
  h.hold_twist(1.0F, 0.0F, 0.0F, 249);
  DOUBLES_EQUAL(0.5, h.controller.last_twist(0), 1e-4);
  h.hold_twist(1.0F, 0.0F, 0.0F, 300);
  DOUBLES_EQUAL(1.0, h.controller.last_twist(0), 1e-6);
}

TEST(Application, TwistAboveTheSpeedLimitIsLimitedAndFlagged) {
  h.enable();
  h.hold_twist(0.0F, 3.0F, 0.0F, 1000);
  DOUBLES_EQUAL(1.5, h.controller.last_twist(1), 1e-5);
  protocol::Heartbeat heartbeat;
  CHECK_TRUE(h.last_sent(heartbeat));
  CHECK_TRUE(heartbeat.command_limited);
}

TEST(Application, DutiesAreTheControllerVoltagesOverTheBusVoltage) {
  h.controller.voltage_offset_v = Vector3f(12.0F, -6.0F, 0.0F);
  h.enable();
  h.tick();
  DOUBLES_EQUAL(0.5, h.fake.pwm.duty()[0], 1e-6);
  DOUBLES_EQUAL(-0.25, h.fake.pwm.duty()[1], 1e-6);
  CHECK_MATRIX_NEAR(Vector3f(12.0F, -6.0F, 0.0F), h.app().applied_voltage_v(), 1e-5);
}

TEST(Application, DutiesSaturateAtOneAndReportIt) {
  h.controller.voltage_offset_v = Vector3f(48.0F, 0.0F, 0.0F);
  h.enable();
  h.tick();
  DOUBLES_EQUAL(1.0, h.fake.pwm.duty()[0], 0.0);
  h.tick(100);
  protocol::Heartbeat heartbeat;
  CHECK_TRUE(h.last_sent(heartbeat));
  CHECK_TRUE(heartbeat.voltage_saturated);
}

TEST(Application, ControllerSeesEncoderIncrementsCurrentsAndBusVoltage) {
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

TEST(Application, EncoderCountersWrapWithoutAJump) {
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

TEST(Application, WheelSpeedModeDrivesTheTwistOfThoseWheelSpeeds) {
  const auto geometry = kiwi::test::test_config().geometry;
  const Vector3f twist(0.2F, -0.1F, 0.3F);
  const Vector3f wheels = kiwi::model::wheel_speeds_from_twist_matrix<float>(geometry) * twist;
  h.enable(protocol::DriveMode::wheel_speed);
  for (int i = 0; i < 40; ++i) {
    h.wheel_speeds(wheels);
    h.tick(20);
  }
  CHECK_MATRIX_NEAR(twist, h.controller.last_twist, 1e-3);
}

TEST(Application, OpenLoopVoltageModeBypassesTheController) {
  h.enable(protocol::DriveMode::open_loop_voltage);
  h.voltages(Vector3f(6.0F, 0.0F, -12.0F));
  h.tick();
  LONGS_EQUAL(0, h.controller.steps);
  DOUBLES_EQUAL(0.25, h.fake.pwm.duty()[0], 1e-6);
  DOUBLES_EQUAL(-0.5, h.fake.pwm.duty()[2], 1e-6);
}

TEST(Application, MotionCommandsOfAnotherModeAreRefused) {
  h.enable(protocol::DriveMode::twist);
  h.voltages(Vector3f(6.0F, 0.0F, 0.0F));
  h.tick();
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
  DOUBLES_EQUAL(0.0, h.fake.pwm.duty()[0], 0.0);
}

TEST(Application, ModeChangesOnlyThroughSwitchedOn) {
  h.enable(protocol::DriveMode::twist);
  h.command(StateCommandCode::enable_operation, protocol::DriveMode::wheel_speed);
  CHECK(h.app().mode() == protocol::DriveMode::twist);
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
  h.command(StateCommandCode::disable_operation);
  h.command(StateCommandCode::enable_operation, protocol::DriveMode::wheel_speed);
  CHECK(h.app().mode() == protocol::DriveMode::wheel_speed);
}

TEST(Application, DisableOperationCoastsAtOnce) {
  h.enable();
  h.hold_twist(0.5F, 0.0F, 0.0F, 100);
  h.command(StateCommandCode::disable_operation);
  h.tick();
  CHECK(h.app().state() == DriveState::switched_on);
  check_outputs_off(h, BridgeMode::coast);
}

TEST(Application, QuickStopRampsDownThenDisablesVoltage) {
  h.enable();
  h.hold_twist(1.0F, 0.0F, 0.0F, 600);
  h.command(StateCommandCode::quick_stop);
  h.tick();
  CHECK(h.app().state() == DriveState::quick_stop_active);
  DOUBLES_EQUAL(1.0 - 4.0 * kTickS, h.controller.last_twist(0), 1e-5);  // 4 m/s^2 quick-stop deceleration
  h.twist(1.0F, 0.0F, 0.0F);                                            // ignored now
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
  h.tick(249);
  DOUBLES_EQUAL(0.0, h.controller.last_twist(0), 1e-5);
  h.tick(2);
  CHECK(h.app().state() == DriveState::switch_on_disabled);
  check_outputs_off(h, BridgeMode::coast);
}

TEST(Application, AStateChangeIsReportedAtOnce) {
  h.tick(5);
  h.fake.can.sent().clear();
  h.command(StateCommandCode::shutdown);
  LONGS_EQUAL(1, h.count_sent<protocol::Heartbeat>());
  protocol::Heartbeat heartbeat;
  CHECK_TRUE(h.last_sent(heartbeat));
  LONGS_EQUAL(static_cast<int>(DriveState::ready_to_switch_on), heartbeat.state);
  h.tick(kHeartbeatPeriodTicks - 1);  // the periodic heartbeat follows a full period later
  LONGS_EQUAL(1, h.count_sent<protocol::Heartbeat>());
  h.tick(1);
  LONGS_EQUAL(2, h.count_sent<protocol::Heartbeat>());
}

TEST(Application, ALatchedFaultIsReportedAtOnce) {
  h.enable();
  h.tick(kFirstCommandTimeoutTicks);
  h.fake.can.sent().clear();
  h.tick(1);
  protocol::Heartbeat heartbeat;
  CHECK_TRUE(h.last_sent(heartbeat));
  LONGS_EQUAL(fault::command_timeout, heartbeat.fault_bits);
}

TEST(Application, HeartbeatAtTenHertzWithStateFaultsAndAliveCounter) {
  h.tick(1000);
  LONGS_EQUAL(10, h.count_sent<protocol::Heartbeat>());
  protocol::Heartbeat heartbeat;
  CHECK_TRUE(h.last_sent(heartbeat));
  LONGS_EQUAL(static_cast<int>(DriveState::switch_on_disabled), heartbeat.state);
  LONGS_EQUAL(0, heartbeat.fault_bits);
  LONGS_EQUAL(9, heartbeat.alive_counter);
  CHECK_TRUE(heartbeat.parameters_from_defaults);
}

TEST(Application, TelemetryAtTheDefaultRates) {
  h.tick(1000);
  LONGS_EQUAL(100, h.count_sent<protocol::WheelSpeeds>());
  LONGS_EQUAL(100, h.count_sent<protocol::MotorCurrents>());
  LONGS_EQUAL(100, h.count_sent<protocol::MotorVoltages>());
  LONGS_EQUAL(100, h.count_sent<protocol::EstimatedTwist>());
  LONGS_EQUAL(50, h.count_sent<protocol::OdometryPose>());
  LONGS_EQUAL(10, h.count_sent<protocol::BusTiming>());
  LONGS_EQUAL(1, h.count_sent<protocol::DiagnosticsInput>());
  LONGS_EQUAL(1, h.count_sent<protocol::DiagnosticsProtocol>());
  LONGS_EQUAL(1, h.count_sent<protocol::DiagnosticsBus>());
}

TEST(Application, PollingTwiceInATickSendsNothingTwice) {
  for (int i = 0; i < 100; ++i) {
    h.tick();
    h.app().poll_can();
  }
  LONGS_EQUAL(10, h.count_sent<protocol::WheelSpeeds>());
}

TEST(Application, EstimatesAndOdometryAreReported) {
  const auto geometry = kiwi::test::test_config().geometry;
  const float counts_per_rad = kiwi::test::test_config().encoder_counts_per_wheel_rev / 6.2831853F;
  // Wheels as for 0.5 m/s along ξ: counts per tick (rounded, carried).
  const Eigen::Vector3f counts_per_tick = kiwi::model::wheel_speeds_from_twist_matrix<float>(geometry) *
                                          Vector3f(0.5F, 0.0F, 0.0F) * kTickS * counts_per_rad;
  Eigen::Vector3f carry = Eigen::Vector3f::Zero();
  h.enable();
  for (int i = 0; i < 1000; ++i) {
    if (i % 20 == 0) {
      h.twist(0.5F, 0.0F, 0.0F);
    }
    const Eigen::Vector3f total = counts_per_tick + carry;
    const Eigen::Vector3f whole = total.array().round();
    carry = total - whole;
    h.fake.encoders.advance(
        {static_cast<int>(whole(0)), static_cast<int>(whole(1)), static_cast<int>(whole(2))});
    h.tick();
  }
  DOUBLES_EQUAL(0.5, h.app().pose().x_m, 0.001);
  DOUBLES_EQUAL(0.0, h.app().pose().y_m, 0.001);
  protocol::OdometryPose pose;  // the last one went out at tick 985 (every 20 ms from tick 5)
  CHECK_TRUE(h.last_sent(pose));
  DOUBLES_EQUAL(0.4925, pose.x_m, 0.0015);
  DOUBLES_EQUAL(0.0, pose.y_m, 0.0015);
  protocol::EstimatedTwist twist;
  CHECK_TRUE(h.last_sent(twist));
  DOUBLES_EQUAL(0.5, twist.xi_dot_m_s, 0.05);  // one tick of quantised counts
  protocol::WheelSpeeds speeds;
  CHECK_TRUE(h.last_sent(speeds));
  DOUBLES_EQUAL(counts_per_tick(0) / counts_per_rad / kTickS, speeds.wheel_speed_1_rad_s, 0.5);
}

TEST(Application, TickTimeIsMeasuredAndOverrunsCounted) {
  h.fake.clock.set_cycles_per_read(400);  // two reads a tick: 400 us
  h.tick(100);
  DOUBLES_EQUAL(400.0, h.app().last_tick_time_us(), 0.0);
  LONGS_EQUAL(0, h.app().overrun_count());
  protocol::BusTiming timing;
  CHECK_TRUE(h.last_sent(timing));
  DOUBLES_EQUAL(400.0, timing.tick_time_us, 0.05);
  DOUBLES_EQUAL(400.0, timing.tick_time_max_us, 0.05);
  DOUBLES_EQUAL(24.0, timing.bus_voltage_v, 0.005);
  h.fake.clock.set_cycles_per_read(1200);
  h.tick(2);
  LONGS_EQUAL(2, h.app().overrun_count());
  LONGS_EQUAL(0, h.app().faults());
}

TEST(Application, WatchdogIsStartedAndKickedEveryTick) {
  auto config = kiwi::test::test_config();
  config.watchdog_timeout_ms = 20;
  AppHarness<> with_watchdog(config);
  LONGS_EQUAL(20, with_watchdog.fake.watchdog.timeout_ms());
  with_watchdog.tick(7);
  LONGS_EQUAL(7, with_watchdog.fake.watchdog.kicks());
}

TEST(Application, StartRunsTheTickSource) {
  h.app().start();
  CHECK_TRUE(h.fake.tick.running());
  LONGS_EQUAL(1000, h.fake.tick.period_us());
  h.fake.tick.fire();
  LONGS_EQUAL(1, h.app().tick_count());
}

TEST(Application, BusOffStartsRecoveryOnceAndIsCounted) {
  h.fake.can.set_state(kiwi::hal::CanBusState::bus_off);
  h.tick(5);
  LONGS_EQUAL(1, h.fake.can.recovery_requests());
  h.fake.can.set_state(kiwi::hal::CanBusState::error_active);
  h.tick(995);
  protocol::DiagnosticsBus bus;
  CHECK_TRUE(h.last_sent(bus));
  LONGS_EQUAL(1, bus.bus_off_count);
}

TEST(Application, FramesThatCannotBeQueuedAreCounted) {
  h.fake.can.refuse_sends(true);
  h.tick(100);
  CHECK(h.app().bad_input().tx_dropped > 0);
}

// ---------------------------------------------------------------- safety

TEST_GROUP(ApplicationSafety) {
  AppHarness<> h;

  void reach_full_speed() {
    h.enable();
    h.hold_twist(1.0F, 0.0F, 0.0F, 600);
    DOUBLES_EQUAL(1.0, h.controller.last_twist(0), 1e-6);
  }
};

TEST(ApplicationSafety, CommandTimeoutDeceleratesAtTheLimitThenHolds) {
  reach_full_speed();
  // The last command came at tick 580 of hold_twist; 100 ms default timeout.
  h.tick(80);
  CHECK(h.app().state() == DriveState::operation_enabled);
  h.tick(1);
  CHECK(h.app().state() == DriveState::fault_reaction_active);
  LONGS_EQUAL(fault::command_timeout, h.app().faults());
  DOUBLES_EQUAL(1.0 - 2.0 * kTickS, h.controller.last_twist(0), 1e-5);  // 2 m/s^2 configured limit
  CHECK(h.fake.pwm.mode() == BridgeMode::drive);                        // still driving the ramp
  h.tick(250);
  DOUBLES_EQUAL(0.5 - 2.0 * kTickS, h.controller.last_twist(0), 1e-4);
  h.tick(260);
  CHECK(h.app().state() == DriveState::fault);
  check_outputs_off(h, BridgeMode::brake);  // hold
}

TEST(ApplicationSafety, TimeoutAlsoTripsWhenNoCommandEverCame) {
  h.enable();
  h.tick(kFirstCommandTimeoutTicks);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::command_timeout, h.app().faults());
}

TEST(ApplicationSafety, UntilTheFirstMotionFrameTheDriveHoldsZeroForTheFirstCommandWindow) {
  h.enable();
  h.tick(kFirstCommandTimeoutTicks - 1);
  DOUBLES_EQUAL(0.0, h.controller.last_twist.norm(), 0.0);
  LONGS_EQUAL(0, h.app().faults());
  h.twist(0.2F, 0.0F, 0.0F);
  h.tick(kCommandTimeoutTicks);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);  // from the first motion frame on, the commander has command_timeout_ms
  LONGS_EQUAL(fault::command_timeout, h.app().faults());
}

TEST(ApplicationSafety, TheFirstCommandWindowStartsAgainWithEachEnable) {
  h.enable();
  h.hold_twist(0.2F, 0.0F, 0.0F, 50);
  h.command(StateCommandCode::disable_operation);
  h.command(StateCommandCode::enable_operation);
  h.tick(kFirstCommandTimeoutTicks);
  LONGS_EQUAL(0, h.app().faults());
}

// The sequence docs/protocol.md gives a client: send the state commands,
// wait until the heartbeat shows operation_enabled, react (40 ms here) and
// stream at 50 Hz.
TEST(ApplicationSafety, ADocumentedClientThatWaitsForTheHeartbeatBeforeStreamingIsNotTimedOut) {
  for (int phase_ticks = 0; phase_ticks < kHeartbeatPeriodTicks; phase_ticks += 7) {
    h.restart();
    h.tick(phase_ticks);  // the enable lands anywhere in the heartbeat period
    h.command(StateCommandCode::shutdown);
    h.command(StateCommandCode::switch_on);
    h.fake.can.sent().clear();
    h.command(StateCommandCode::enable_operation);
    int ticks_until_state_seen = 0;
    protocol::Heartbeat heartbeat{};
    while (!(h.last_sent(heartbeat) &&
             heartbeat.state == static_cast<std::uint8_t>(DriveState::operation_enabled))) {
      h.tick();
      ++ticks_until_state_seen;
      CHECK(ticks_until_state_seen <= kHeartbeatPeriodTicks);
    }
    LONGS_EQUAL(0, ticks_until_state_seen);  // reported at once, not at the next period
    h.tick(40);
    h.hold_twist(0.2F, 0.0F, 0.0F, kTicksPerSecond);
    LONGS_EQUAL(0, h.app().faults());
    CHECK(h.app().state() == DriveState::operation_enabled);
  }
}

TEST(ApplicationSafety, OverCurrentCoastsAtOnce) {
  reach_full_speed();
  h.fake.analog.sample().motor_current_a = {0.0F, 15.5F, 0.0F};
  h.hold_twist(1.0F, 0.0F, 0.0F, 4);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::over_current, h.app().faults());
  check_outputs_off(h, BridgeMode::coast);
  h.tick(1);
  CHECK(h.app().state() == DriveState::fault);
}

TEST(ApplicationSafety, OverCurrentUsesTheEstimateWithoutShunts) {
  h.fake.analog.sample().current_sensing_available = false;
  h.fake.analog.sample().motor_current_a = {50.0F, 50.0F, 50.0F};  // meaningless without shunts
  h.enable();
  h.hold_twist(0.1F, 0.0F, 0.0F, 20);
  LONGS_EQUAL(0, h.app().faults());
  CHECK_FALSE(h.controller.last_input.currents_valid);
  h.controller.estimated_current_a = Vector3f(0.0F, 0.0F, -16.0F);
  h.hold_twist(0.1F, 0.0F, 0.0F, 5);
  LONGS_EQUAL(fault::over_current, h.app().faults());
}

TEST(ApplicationSafety, StalledWheel) {
  h.parameter(Operation::write, ParameterIndex::command_timeout_ms, 5000 * 1000);
  h.controller.voltage_offset_v = Vector3f(8.0F, 0.0F, 0.0F);  // the encoders do not move
  h.enable();
  h.tick(499);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::stalled_wheel, h.app().faults());
  check_outputs_off(h, BridgeMode::coast);
}

TEST(ApplicationSafety, EncoderFaultFromTheObserverInnovation) {
  h.enable();
  h.controller.innovation_rad = Vector3f(0.0F, 0.6F, 0.0F);
  h.hold_twist(0.1F, 0.0F, 0.0F, 19);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::encoder_fault, h.app().faults());
}

TEST(ApplicationSafety, BusUnderVoltageWhileEnabled) {
  h.fake.analog.sample().bus_voltage_v = 8.0F;
  h.tick(100);  // disabled: no fault
  LONGS_EQUAL(0, h.app().faults());
  h.enable();
  h.tick(9);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::bus_under_voltage, h.app().faults());
}

TEST(ApplicationSafety, BusOverVoltageInAnyState) {
  h.fake.analog.sample().bus_voltage_v = 31.0F;
  h.tick(10);
  LONGS_EQUAL(fault::bus_over_voltage, h.app().faults());
  h.tick(1);
  CHECK(h.app().state() == DriveState::fault);
}

TEST(ApplicationSafety, ConsecutiveTickOverruns) {
  h.enable();
  h.fake.clock.set_cycles_per_read(1200);  // 1200 us a tick
  h.hold_twist(0.1F, 0.0F, 0.0F, 3);
  LONGS_EQUAL(0, h.app().faults());  // the third overrun is seen by the next tick
  h.tick(1);
  LONGS_EQUAL(fault::tick_overrun, h.app().faults());
}

TEST(ApplicationSafety, NonFiniteSensorReading) {
  h.enable();
  h.fake.analog.sample().bus_voltage_v = std::numeric_limits<float>::quiet_NaN();
  h.tick(1);
  LONGS_EQUAL(fault::non_finite, h.app().faults());
  check_outputs_off(h, BridgeMode::coast);
}

TEST(ApplicationSafety, NonFiniteControllerOutputNeverReachesThePwm) {
  h.enable();
  h.controller.voltage_offset_v = Vector3f(6.0F, 6.0F, 6.0F);
  h.tick(1);
  DOUBLES_EQUAL(0.25, h.fake.pwm.duty()[0], 1e-6);
  h.controller.produce_nan = true;
  h.tick(1);
  LONGS_EQUAL(fault::non_finite, h.app().faults());
  check_outputs_off(h, BridgeMode::coast);
}

TEST(ApplicationSafety, GateDriverFaultLine) {
  h.enable();
  h.fake.driver.assert_fault(true);
  h.tick(1);
  LONGS_EQUAL(fault::driver_fault, h.app().faults());
  check_outputs_off(h, BridgeMode::coast);
}

TEST(ApplicationSafety, EmergencyStopRampsAtTheQuickStopLimitThenHolds) {
  reach_full_speed();
  h.deliver(protocol::EmergencyStop{});
  h.app().poll_can();
  h.tick(1);
  LONGS_EQUAL(fault::emergency_stop, h.app().faults());
  DOUBLES_EQUAL(1.0 - 4.0 * kTickS, h.controller.last_twist(0), 1e-5);
  h.tick(260);
  CHECK(h.app().state() == DriveState::fault);
  check_outputs_off(h, BridgeMode::brake);
}

TEST(ApplicationSafety, EmergencyStopNeedsItsConfirmationCode) {
  reach_full_speed();
  h.deliver_raw(protocol::EmergencyStop::kBaseId + 1, 3, 0x00);
  h.hold_twist(1.0F, 0.0F, 0.0F, 10);
  LONGS_EQUAL(0, h.app().faults());
  LONGS_EQUAL(1, h.app().bad_input().out_of_range);
}

TEST(ApplicationSafety, AFaultDuringAControlledStopCoastsAtOnce) {
  reach_full_speed();
  h.deliver(protocol::EmergencyStop{});
  h.tick(10);
  h.fake.analog.sample().motor_current_a = {20.0F, 0.0F, 0.0F};
  h.tick(5);
  LONGS_EQUAL(fault::emergency_stop | fault::over_current, h.app().faults());
  h.tick(1);
  CHECK(h.app().state() == DriveState::fault);
  check_outputs_off(h, BridgeMode::coast);
}

TEST(ApplicationSafety, FaultsStayLatchedUntilResetAndResetNeedsTheCauseGone) {
  h.fake.analog.sample().bus_voltage_v = 31.0F;
  h.tick(20);
  h.fake.analog.sample().bus_voltage_v = 24.0F;
  h.tick(100);  // the cause is gone, the bit stays
  LONGS_EQUAL(fault::bus_over_voltage, h.app().faults());
  h.command(StateCommandCode::fault_reset);
  CHECK(h.app().state() == DriveState::switch_on_disabled);
  LONGS_EQUAL(0, h.app().faults());

  h.fake.analog.sample().bus_voltage_v = 31.0F;
  h.tick(20);
  h.command(StateCommandCode::fault_reset);  // the cause is still there: trips again
  h.tick(10);
  LONGS_EQUAL(fault::bus_over_voltage, h.app().faults());
}

TEST(ApplicationSafety, EnablingAfterAFaultResetStartsFresh) {
  reach_full_speed();
  h.tick(200);  // timeout
  h.tick(600);
  CHECK(h.app().state() == DriveState::fault);
  h.command(StateCommandCode::fault_reset);
  h.enable();
  LONGS_EQUAL(2, h.controller.resets);
  h.tick(1);
  CHECK_MATRIX_NEAR(Vector3f::Zero(), h.controller.last_twist, 0.0);
}

// ---------------------------------------------------------------- bad input

TEST_GROUP(ApplicationBadInput) {
  AppHarness<> h;

  void setup() override {
    h.enable();
    h.hold_twist(0.4F, 0.0F, 0.0F, 400);
  }

  // The motion did not change and exactly `expected` was counted once.
  void check_ignored(std::uint16_t kiwi::firmware::BadInputCounters::*counter) {
    h.hold_twist(0.4F, 0.0F, 0.0F, 20);
    CHECK(h.app().state() == DriveState::operation_enabled);
    DOUBLES_EQUAL(0.4, h.controller.last_twist(0), 1e-6);
    LONGS_EQUAL(1, h.app().bad_input().*counter);
    LONGS_EQUAL(1, h.app().bad_input().total());
  }
};

TEST(ApplicationBadInput, WrongLength) {
  h.deliver_raw(protocol::TwistCommand::kBaseId + 1, 8);
  check_ignored(&kiwi::firmware::BadInputCounters::wrong_length);
}

TEST(ApplicationBadInput, UnknownIdentifier) {
  h.deliver_raw(0x0A1, 8);  // inside the filters, in no kiwidrive block
  check_ignored(&kiwi::firmware::BadInputCounters::unknown_id);
}

TEST(ApplicationBadInput, OutOfRangeValue) {
  h.deliver_raw(protocol::TwistCommand::kBaseId + 1, 7, 0x7F);  // 32.639 m/s
  check_ignored(&kiwi::firmware::BadInputCounters::out_of_range);
}

TEST(ApplicationBadInput, FrameForAnotherNode) {
  protocol::TwistCommand other;
  other.xi_dot_m_s = -1.0F;
  other.alive_counter = 0;
  h.deliver(other, 2);
  check_ignored(&kiwi::firmware::BadInputCounters::other_node);
}

TEST(ApplicationBadInput, AFrameOnlyADriveSendsWithOurNodeId) {
  h.deliver(protocol::Heartbeat{});
  check_ignored(&kiwi::firmware::BadInputCounters::other_node);
}

TEST(ApplicationBadInput, RepeatedAliveCounter) {
  protocol::TwistCommand repeat;
  repeat.xi_dot_m_s = -1.0F;
  repeat.alive_counter = 19;  // hold_twist sent 0..19 (20 commands) ... and the last one was 19
  h.deliver(repeat);
  check_ignored(&kiwi::firmware::BadInputCounters::stale_alive);
}

TEST(ApplicationBadInput, AliveCounterGoingBackwards) {
  protocol::TwistCommand stale;
  stale.xi_dot_m_s = -1.0F;
  stale.alive_counter = 10;
  h.deliver(stale);
  check_ignored(&kiwi::firmware::BadInputCounters::stale_alive);
}

TEST(ApplicationBadInput, IllegalStateCommand) {
  h.command(StateCommandCode::fault_reset);  // not in fault
  check_ignored(&kiwi::firmware::BadInputCounters::wrong_state);
}

TEST(ApplicationBadInput, ParameterWriteWhileEnabled) {
  const auto response = h.parameter(Operation::write, ParameterIndex::max_linear_speed_m_s, 100);
  LONGS_EQUAL(static_cast<int>(Status::not_while_enabled), response.status);
  DOUBLES_EQUAL(1.5, h.app().parameters().value(ParameterIndex::max_linear_speed_m_s), 1e-6);
  check_ignored(&kiwi::firmware::BadInputCounters::wrong_state);
}

TEST(ApplicationBadInput, HilFramesOutsideHilMode) {
  h.deliver(protocol::HilSensorEncoders{});
  check_ignored(&kiwi::firmware::BadInputCounters::wrong_state);
}

TEST(ApplicationBadInput, CountersAreReportedInTheDiagnosticsFrames) {
  h.deliver_raw(protocol::TwistCommand::kBaseId + 1, 2);
  h.deliver_raw(0x0A1, 8);
  h.deliver_raw(0x0A2, 8);
  h.hold_twist(0.4F, 0.0F, 0.0F, 1000);
  protocol::DiagnosticsInput input;
  CHECK_TRUE(h.last_sent(input));
  LONGS_EQUAL(1, input.wrong_length_count);
  LONGS_EQUAL(2, input.unknown_id_count);
  protocol::Heartbeat heartbeat;
  CHECK_TRUE(h.last_sent(heartbeat));
  LONGS_EQUAL(3, heartbeat.bad_input_total);
}

// Random frames (as cangen sends them) while a twist is held: the motion does
// not change, and every one of them is counted.
TEST(ApplicationBadInput, AFloodOfRandomFramesChangesNothing) {
  std::uint32_t random = 12345;
  const auto next = [&random]() {
    random = random * 1664525U + 1013904223U;
    return random >> 8U;
  };
  int delivered = 0;
  for (int tick = 0; tick < 2000; ++tick) {
    if (tick % 20 == 0) {
      h.twist(0.4F, 0.0F, 0.0F);
    }
    for (int k = 0; k < 5; ++k) {
      kiwi::hal::CanFrame frame;
      frame.id = static_cast<std::uint16_t>(next() & 0x7FFU);
      frame.length = static_cast<std::uint8_t>(next() % 9U);
      for (auto& byte : frame.data) {
        byte = static_cast<std::uint8_t>(next());
      }
      h.fake.can.deliver(frame);
      ++delivered;
    }
    h.tick();
  }
  CHECK(h.app().state() == DriveState::operation_enabled);
  DOUBLES_EQUAL(0.4, h.controller.last_twist(0), 1e-6);
  LONGS_EQUAL(delivered, h.app().bad_input().total());
}

// ---------------------------------------------------------------- parameters

TEST_GROUP(ApplicationParameters) {
  AppHarness<> h;
};

TEST(ApplicationParameters, ReadAnswersWithTheValue) {
  const auto response = h.parameter(Operation::read, ParameterIndex::command_timeout_ms);
  LONGS_EQUAL(static_cast<int>(Status::ok), response.status);
  LONGS_EQUAL(100000, response.value_milli);
  LONGS_EQUAL(static_cast<int>(ParameterIndex::command_timeout_ms), response.index);
}

TEST(ApplicationParameters, WriteChangesTheBehaviour) {
  CHECK_EQUAL(static_cast<int>(Status::ok),
              h.parameter(Operation::write, ParameterIndex::command_timeout_ms, 50000).status);
  h.enable();
  h.twist(0.0F, 0.0F, 0.0F);
  h.tick(50);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::command_timeout, h.app().faults());
}

TEST(ApplicationParameters, OutOfRangeWritesAreRefusedAndCounted) {
  const auto response = h.parameter(Operation::write, ParameterIndex::node_id, 16000);
  LONGS_EQUAL(static_cast<int>(Status::out_of_range), response.status);
  LONGS_EQUAL(1000, response.value_milli);  // unchanged
  LONGS_EQUAL(1, h.app().bad_input().out_of_range);
}

TEST(ApplicationParameters, UnknownIndexIsRefusedAndCounted) {
  const auto response = h.parameter(Operation::read, static_cast<std::uint8_t>(200));
  LONGS_EQUAL(static_cast<int>(Status::unknown_index), response.status);
  LONGS_EQUAL(1, h.app().bad_input().out_of_range);
}

TEST(ApplicationParameters, ReadWorksWhileEnabled) {
  h.enable();
  LONGS_EQUAL(static_cast<int>(Status::ok), h.parameter(Operation::read, ParameterIndex::gain_set).status);
}

TEST(ApplicationParameters, SaveAndRestartKeepsTheValues) {
  h.parameter(Operation::write, ParameterIndex::max_linear_speed_m_s, 800);
  CHECK_EQUAL(static_cast<int>(Status::ok), h.parameter(Operation::save, 0).status);
  h.restart();
  CHECK_FALSE(h.app().parameters_from_defaults());
  DOUBLES_EQUAL(0.8, h.app().parameters().value(ParameterIndex::max_linear_speed_m_s), 1e-6);
}

TEST(ApplicationParameters, SaveWhileEnabledIsRefused) {
  h.enable();
  LONGS_EQUAL(static_cast<int>(Status::not_while_enabled), h.parameter(Operation::save, 0).status);
  LONGS_EQUAL(0, h.fake.flash.erase_count());
}

TEST(ApplicationParameters, FailingFlashIsReported) {
  h.fake.flash.cut_power_after(10);
  LONGS_EQUAL(static_cast<int>(Status::storage_failed), h.parameter(Operation::save, 0).status);
}

TEST(ApplicationParameters, RestoreDefaults) {
  h.parameter(Operation::write, ParameterIndex::max_linear_speed_m_s, 800);
  h.parameter(Operation::restore_defaults, 0);
  DOUBLES_EQUAL(1.5, h.app().parameters().value(ParameterIndex::max_linear_speed_m_s), 1e-6);
}

TEST(ApplicationParameters, NodeIdChangesAfterTheAnswer) {
  const auto response = h.parameter(Operation::write, ParameterIndex::node_id, 5000);
  LONGS_EQUAL(static_cast<int>(Status::ok), response.status);  // answered from node 1
  LONGS_EQUAL(5, h.app().node_id());
  h.fake.can.sent().clear();
  h.tick(100);
  LONGS_EQUAL(1, h.count_sent<protocol::Heartbeat>(5));
  LONGS_EQUAL(0, h.count_sent<protocol::Heartbeat>(1));
  h.command(StateCommandCode::shutdown);  // node 1 is not us any more
  LONGS_EQUAL(1, h.app().bad_input().other_node);
}

TEST(ApplicationParameters, TelemetryRatesAreParameters) {
  h.parameter(Operation::write, ParameterIndex::wheel_speed_period_ms, 0);
  h.parameter(Operation::write, ParameterIndex::pose_period_ms, 100000);
  h.fake.can.sent().clear();
  h.tick(1000);
  LONGS_EQUAL(0, h.count_sent<protocol::WheelSpeeds>());
  LONGS_EQUAL(10, h.count_sent<protocol::OdometryPose>());
}

TEST(ApplicationParameters, OneGainSetOnlyForControllersWithout) {
  h.parameter(Operation::write, ParameterIndex::gain_set, 1000);
  h.command(StateCommandCode::shutdown);
  h.command(StateCommandCode::switch_on);
  h.command(StateCommandCode::enable_operation);
  CHECK(h.app().state() == DriveState::switched_on);
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
}

TEST(ApplicationParameters, GainSetIsSelectedOnEnable) {
  AppHarness<FakeGainSetController> g;
  g.parameter(Operation::write, ParameterIndex::gain_set, 1000);
  g.enable();
  LONGS_EQUAL(1, g.controller.selected);
  g.command(StateCommandCode::disable_operation);
  g.parameter(Operation::write, ParameterIndex::gain_set, 3000);  // in range, but the controller has two
  g.command(StateCommandCode::enable_operation);
  CHECK(g.app().state() == DriveState::switched_on);
}

// ---------------------------------------------------------------- HIL mode

TEST_GROUP(ApplicationHil) {
  AppHarness<> h{kiwi::test::test_config(true)};
  std::uint8_t sequence = 0;
  std::array<std::uint16_t, 3> counts{};

  void sensors(std::uint8_t seq, float bus_v = 24.0F) {
    protocol::HilSensorEncoders encoders;
    encoders.encoder_count_1 = counts[0];
    encoders.encoder_count_2 = counts[1];
    encoders.encoder_count_3 = counts[2];
    encoders.sequence = seq;
    encoders.currents_valid = true;
    protocol::HilSensorAnalog analog;
    analog.motor_current_1_a = 0.5F;
    analog.bus_voltage_v = bus_v;
    analog.sequence = seq;
    h.deliver(analog);
    h.deliver(encoders);
    h.app().poll_can();
  }

  // One lock-step exchange: sensors in, a tick, the actuator frame out.
  protocol::HilActuator exchange() {
    sensors(sequence);
    CHECK_TRUE(h.app().hil_sample_pending());
    h.app().on_tick();
    protocol::HilActuator actuator{};
    CHECK_TRUE(h.last_sent(actuator));
    ++sequence;
    return actuator;
  }
};

TEST(ApplicationHil, EachSensorSampleGivesOneActuatorFrameWithItsSequence) {
  h.controller.voltage_offset_v = Vector3f(6.0F, 0.0F, -3.0F);
  h.controller.volts_per_twist = 0.0F;
  h.enable();
  for (int i = 0; i < 300; ++i) {
    const auto actuator = exchange();
    LONGS_EQUAL(static_cast<std::uint8_t>(sequence - 1), actuator.sequence);
    if (i % 20 == 0) {
      h.twist(0.1F, 0.0F, 0.0F);
    }
  }
  LONGS_EQUAL(300, h.count_sent<protocol::HilActuator>());
  protocol::HilActuator actuator{};
  h.last_sent(actuator);
  DOUBLES_EQUAL(0.25, actuator.duty_1, 1e-4);
  DOUBLES_EQUAL(-0.125, actuator.duty_3, 1e-4);
  LONGS_EQUAL(static_cast<int>(protocol::BridgeModeCode::drive), actuator.bridge_mode);
  LONGS_EQUAL(0, h.app().bad_input().total());
  // The board's PWM is never touched in HIL mode.
  check_outputs_off(h, BridgeMode::coast);
}

TEST(ApplicationHil, TheControllerSeesTheSensorFrames) {
  h.enable();
  exchange();
  counts = {200, 0, 65436};
  exchange();
  const float rad_per_count =
      6.2831853F / static_cast<float>(kiwi::test::test_config().encoder_counts_per_wheel_rev);
  DOUBLES_EQUAL(200 * rad_per_count, h.controller.last_input.wheel_angle_increment_rad(0), 1e-6);
  DOUBLES_EQUAL(-100 * rad_per_count, h.controller.last_input.wheel_angle_increment_rad(2), 1e-6);
  DOUBLES_EQUAL(0.5, h.controller.last_input.motor_current_a(0), 1e-6);
  CHECK_TRUE(h.controller.last_input.currents_valid);
}

TEST(ApplicationHil, ATickWithoutASampleDoesNothing) {
  h.enable();
  exchange();
  const int steps = h.controller.steps;
  const auto sent = h.count_sent<protocol::HilActuator>();
  h.app().on_tick();
  LONGS_EQUAL(steps, h.controller.steps);
  LONGS_EQUAL(sent, h.count_sent<protocol::HilActuator>());
}

TEST(ApplicationHil, MissingSamplesWhileEnabledLatchAFault) {
  h.parameter(Operation::write, ParameterIndex::command_timeout_ms, 1000000);
  h.enable();
  exchange();
  for (int i = 0; i < 999; ++i) {
    h.app().on_tick();
  }
  LONGS_EQUAL(0, h.app().faults());
  h.app().on_tick();
  LONGS_EQUAL(fault::hil_sensor_lost, h.app().faults());
  const auto actuator = exchange();  // the next sample gets bridges off
  LONGS_EQUAL(static_cast<int>(protocol::BridgeModeCode::coast), actuator.bridge_mode);
  DOUBLES_EQUAL(0.0, actuator.duty_1, 0.0);
}

TEST(ApplicationHil, LostSamplesEndInTheFaultStateAndARetransmitGetsTheBridgesOff) {
  h.controller.voltage_offset_v = Vector3f(6.0F, 0.0F, -3.0F);
  h.enable();
  exchange();
  const auto driven = exchange();
  LONGS_EQUAL(static_cast<int>(protocol::BridgeModeCode::drive), driven.bridge_mode);
  for (int i = 0; i < 100; ++i) {  // command_timeout_ms of ticks without a sample (the plant is gone)
    h.app().on_tick();
  }
  LONGS_EQUAL(fault::hil_sensor_lost, h.app().faults());
  // An immediate reaction completes without waiting for a sample that may never come.
  CHECK(h.app().state() == DriveState::fault);
  // The plant comes back and retransmits the sample it had no answer to: the
  // answer repeats its sequence but no longer the duties of before the fault.
  --sequence;
  sensors(sequence);
  CHECK_FALSE(h.app().hil_sample_pending());
  protocol::HilActuator again{};
  CHECK_TRUE(h.last_sent(again));
  LONGS_EQUAL(driven.sequence, again.sequence);
  LONGS_EQUAL(static_cast<int>(protocol::BridgeModeCode::coast), again.bridge_mode);
  DOUBLES_EQUAL(0.0, again.duty_1, 0.0);
  DOUBLES_EQUAL(0.0, again.duty_3, 0.0);
}

TEST(ApplicationHil, HalvesOfDifferentSamplesAreCounted) {
  protocol::HilSensorAnalog analog;
  analog.sequence = 7;
  h.deliver(analog);
  protocol::HilSensorEncoders encoders;
  encoders.sequence = 8;
  h.deliver(encoders);
  h.app().poll_can();
  CHECK_FALSE(h.app().hil_sample_pending());
  LONGS_EQUAL(1, h.app().bad_input().hil_sequence_error);
}

TEST(ApplicationHil, LostAndRepeatedExchangesAreCounted) {
  exchange();    // 0
  exchange();    // 1
  sequence = 5;  // 2..4 lost
  exchange();    // 5
  LONGS_EQUAL(1, h.app().bad_input().hil_sequence_error);
  sensors(6);
  sensors(7);  // 6 was never ticked: lost
  LONGS_EQUAL(2, h.app().bad_input().hil_sequence_error);
}

TEST(ApplicationHil, ARetransmittedSampleIsAnsweredAgainWithoutATick) {
  h.enable();
  exchange();
  const auto first = exchange();
  const int steps = h.controller.steps;
  const auto answers = h.count_sent<protocol::HilActuator>();
  --sequence;
  sensors(sequence);  // the plant missed our answer and sends the same sample again
  CHECK_FALSE(h.app().hil_sample_pending());
  LONGS_EQUAL(answers + 1, h.count_sent<protocol::HilActuator>());
  protocol::HilActuator again{};
  CHECK_TRUE(h.last_sent(again));
  LONGS_EQUAL(first.sequence, again.sequence);
  DOUBLES_EQUAL(first.duty_1, again.duty_1, 0.0);
  LONGS_EQUAL(steps, h.controller.steps);
  LONGS_EQUAL(0, h.app().bad_input().hil_sequence_error);
  ++sequence;
  exchange();  // and the exchange goes on
  LONGS_EQUAL(0, h.app().bad_input().hil_sequence_error);
}

TEST(ApplicationHil, HilSensorsFeedTheSafetyChecks) {
  h.enable();
  exchange();
  for (int i = 0; i < 10; ++i) {
    sensors(sequence++, 5.0F);
    h.app().on_tick();
  }
  LONGS_EQUAL(fault::bus_under_voltage, h.app().faults());
}
