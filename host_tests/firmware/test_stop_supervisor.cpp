// The stop supervisor: quick stop, controlled stops (timeout, emergency stop) and immediate stops, fault
// latching and reset.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "app_test_names.hpp"
#include "eigen_checks.hpp"

TEST_GROUP(StopSupervisor) {
  AppHarness<> h;

  void reach_full_speed() {
    h.enable();
    h.hold_twist(1.0F, 0.0F, 0.0F, kFullRampTicks);
    DOUBLES_EQUAL(1.0, h.controller.last_twist(0), 1e-6);
  }
};

TEST(StopSupervisor, QuickStopRampsDownThenDisablesVoltage) {
  h.enable();
  h.hold_twist(1.0F, 0.0F, 0.0F, kFullRampTicks);
  h.command(StateCommandCode::quick_stop);
  h.tick();
  CHECK(h.app().state() == DriveState::quick_stop_active);
  DOUBLES_EQUAL(1.0 - 4.0 * kTickS, h.controller.last_twist(0), 1e-5);  // 4 m/s^2 quick-stop deceleration
  h.twist(1.0F, 0.0F, 0.0F);                                            // ignored now
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
  h.tick(kQuickStopFromFullSpeedTicks - 1);
  DOUBLES_EQUAL(0.0, h.controller.last_twist(0), 1e-5);
  h.tick(2);
  CHECK(h.app().state() == DriveState::switch_on_disabled);
  check_outputs_off(h, BridgeMode::coast);
}

TEST(StopSupervisor, DisableOperationCoastsAtOnce) {
  constexpr int kDrivingTicks = 100;
  h.enable();
  h.hold_twist(0.5F, 0.0F, 0.0F, kDrivingTicks);
  h.command(StateCommandCode::disable_operation);
  h.tick();
  CHECK(h.app().state() == DriveState::switched_on);
  check_outputs_off(h, BridgeMode::coast);
}

TEST(StopSupervisor, AFaultDuringAControlledStopCoastsAtOnce) {
  constexpr int kIntoTheStopTicks = 10;
  reach_full_speed();
  h.deliver(protocol::EmergencyStop{});
  h.tick(kIntoTheStopTicks);
  h.fake.analog.sample().motor_current_a = {20.0F, 0.0F, 0.0F};
  h.tick(kOverCurrentTripTicks);
  LONGS_EQUAL(fault::emergency_stop | fault::over_current, h.app().faults());
  h.tick(1);
  CHECK(h.app().state() == DriveState::fault);
  check_outputs_off(h, BridgeMode::coast);
}

TEST(StopSupervisor, CommandTimeoutDeceleratesAtTheLimitThenHolds) {
  reach_full_speed();
  // The last command came a stream period before the end of hold_twist.
  h.tick(kCommandTimeoutTicks - kStreamPeriodTicks);
  CHECK(h.app().state() == DriveState::operation_enabled);
  h.tick(1);
  CHECK(h.app().state() == DriveState::fault_reaction_active);
  LONGS_EQUAL(fault::command_timeout, h.app().faults());
  DOUBLES_EQUAL(1.0 - 2.0 * kTickS, h.controller.last_twist(0), 1e-5);  // 2 m/s^2 configured limit
  CHECK(h.fake.pwm.mode() == BridgeMode::drive);                        // still driving the ramp
  h.tick(kRampFromFullSpeedTicks / 2);
  DOUBLES_EQUAL(0.5 - 2.0 * kTickS, h.controller.last_twist(0), 1e-4);
  h.tick(kRampFromFullSpeedTicks / 2 + kSettleTicks);
  CHECK(h.app().state() == DriveState::fault);
  check_outputs_off(h, BridgeMode::brake);  // hold
}

TEST(StopSupervisor, EmergencyStopNeedsItsConfirmationCode) {
  constexpr int kStillDrivingTicks = 10;
  reach_full_speed();
  h.deliver_raw(protocol::EmergencyStop::kBaseId + 1, 3, 0x00);
  h.hold_twist(1.0F, 0.0F, 0.0F, kStillDrivingTicks);
  LONGS_EQUAL(0, h.app().faults());
  LONGS_EQUAL(1, h.app().bad_input().out_of_range);
}

TEST(StopSupervisor, EmergencyStopRampsAtTheQuickStopLimitThenHolds) {
  reach_full_speed();
  h.deliver(protocol::EmergencyStop{});
  h.app().poll_can();
  h.tick(1);
  LONGS_EQUAL(fault::emergency_stop, h.app().faults());
  DOUBLES_EQUAL(1.0 - 4.0 * kTickS, h.controller.last_twist(0), 1e-5);
  h.tick(kQuickStopFromFullSpeedTicks + kSettleTicks);
  CHECK(h.app().state() == DriveState::fault);
  check_outputs_off(h, BridgeMode::brake);
}

TEST(StopSupervisor, EnablingAfterAFaultResetStartsFresh) {
  reach_full_speed();
  h.tick(2 * kCommandTimeoutTicks);  // timed out
  h.tick(kFullRampTicks);            // ramped to rest and holding
  CHECK(h.app().state() == DriveState::fault);
  h.command(StateCommandCode::fault_reset);
  h.enable();
  LONGS_EQUAL(2, h.controller.resets);
  h.tick(1);
  CHECK_MATRIX_NEAR(Vector3f::Zero(), h.controller.last_twist, 0.0);
}

TEST(StopSupervisor, FaultsStayLatchedUntilResetAndResetNeedsTheCauseGone) {
  constexpr int kCauseGoneTicks = 100;
  h.fake.analog.sample().bus_voltage_v = 31.0F;
  h.tick(2 * kBusVoltageTripTicks);
  h.fake.analog.sample().bus_voltage_v = 24.0F;
  h.tick(kCauseGoneTicks);  // the cause is gone, the bit stays
  LONGS_EQUAL(fault::bus_over_voltage, h.app().faults());
  h.command(StateCommandCode::fault_reset);
  CHECK(h.app().state() == DriveState::switch_on_disabled);
  LONGS_EQUAL(0, h.app().faults());

  h.fake.analog.sample().bus_voltage_v = 31.0F;
  h.tick(2 * kBusVoltageTripTicks);
  h.command(StateCommandCode::fault_reset);  // the cause is still there: trips again
  h.tick(kBusVoltageTripTicks);
  LONGS_EQUAL(fault::bus_over_voltage, h.app().faults());
}
