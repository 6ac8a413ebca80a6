// The motion command: limits, ramps, the command timeout and the first-command window.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "app_test_names.hpp"
#include "eigen_checks.hpp"

TEST_GROUP(MotionCommand) {
  AppHarness<> h;

  void reach_full_speed() {
    h.enable();
    h.hold_twist(1.0F, 0.0F, 0.0F, kFullRampTicks);
    DOUBLES_EQUAL(1.0, h.controller.last_twist(0), 1e-6);
  }
};

TEST(MotionCommand, NothingMovesAfterEnableUntilACommandArrives) {
  constexpr int kWaitingTicks = 50;  // well inside the first-command window
  h.enable();
  h.tick(kWaitingTicks);
  CHECK_MATRIX_NEAR(Vector3f::Zero(), h.controller.last_twist, 0.0);
  LONGS_EQUAL(1, h.controller.resets);
  CHECK(h.fake.pwm.mode() == BridgeMode::drive);
  CHECK_TRUE(h.fake.driver.enabled());
}

TEST(MotionCommand, TwistAboveTheSpeedLimitIsLimitedAndFlagged) {
  constexpr int kRampToTheLimitTicks = 1000;  // 1.5 m/s at 2 m/s^2 takes 750
  h.enable();
  h.hold_twist(0.0F, 3.0F, 0.0F, kRampToTheLimitTicks);
  DOUBLES_EQUAL(1.5, h.controller.last_twist(1), 1e-5);
  protocol::Heartbeat heartbeat;
  CHECK_TRUE(h.last_sent(heartbeat));
  CHECK_TRUE(heartbeat.command_limited);
}

TEST(MotionCommand, TwistIsRampedAtTheAccelerationLimit) {
  constexpr int kSecondHalfTicks = 300;  // the ramp's other 250 ticks, with a margin
  h.enable();
  h.twist(1.0F, 0.0F, 0.0F);
  h.tick(1);
  DOUBLES_EQUAL(2.0 * kTickS, h.controller.last_twist(0), 1e-6);    // 2 m/s^2 default
  h.hold_twist(1.0F, 0.0F, 0.0F, kRampFromFullSpeedTicks / 2 - 1);  // with the tick above, half the ramp
  DOUBLES_EQUAL(0.5, h.controller.last_twist(0), 1e-4);
  h.hold_twist(1.0F, 0.0F, 0.0F, kSecondHalfTicks);
  DOUBLES_EQUAL(1.0, h.controller.last_twist(0), 1e-6);
}

TEST(MotionCommand, TimeoutAlsoTripsWhenNoCommandEverCame) {
  h.enable();
  h.tick(kFirstCommandTimeoutTicks);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::command_timeout, h.app().faults());
}

TEST(MotionCommand, UntilTheFirstMotionFrameTheDriveHoldsZeroForTheFirstCommandWindow) {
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

TEST(MotionCommand, TheFirstCommandWindowStartsAgainWithEachEnable) {
  constexpr int kDrivingTicks = 50;
  h.enable();
  h.hold_twist(0.2F, 0.0F, 0.0F, kDrivingTicks);
  h.command(StateCommandCode::disable_operation);
  h.command(StateCommandCode::enable_operation);
  h.tick(kFirstCommandTimeoutTicks);
  LONGS_EQUAL(0, h.app().faults());
}

// The sequence docs/protocol.md gives a client: send the state commands,
// wait until the heartbeat shows operation_enabled, react (40 ms here) and
// stream at 50 Hz.
TEST(MotionCommand, ADocumentedClientThatWaitsForTheHeartbeatBeforeStreamingIsNotTimedOut) {
  constexpr int kClientReactionTicks = 40;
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
    h.tick(kClientReactionTicks);
    h.hold_twist(0.2F, 0.0F, 0.0F, kTicksPerSecond);
    LONGS_EQUAL(0, h.app().faults());
    CHECK(h.app().state() == DriveState::operation_enabled);
  }
}
