// The frame dispatcher: CAN in, and every frame it cannot use counted.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "app_test_names.hpp"
#include "eigen_checks.hpp"

TEST_GROUP(FrameDispatcher) {
  AppHarness<> h;

  // 0.4 m/s at the 2 m/s^2 ramp takes 200 ticks.
  static constexpr int kReachSpeedTicks = 400;

  void setup() override {
    h.enable();
    h.hold_twist(0.4F, 0.0F, 0.0F, kReachSpeedTicks);
  }

  // The motion did not change and exactly `expected` was counted once.
  void check_ignored(std::uint16_t kiwi::firmware::BadInputCounters::*counter) {
    h.hold_twist(0.4F, 0.0F, 0.0F, kStreamPeriodTicks);
    CHECK(h.app().state() == DriveState::operation_enabled);
    DOUBLES_EQUAL(0.4, h.controller.last_twist(0), 1e-6);
    LONGS_EQUAL(1, h.app().bad_input().*counter);
    LONGS_EQUAL(1, h.app().bad_input().total());
  }
};

TEST(FrameDispatcher, WrongLength) {
  h.deliver_raw(protocol::TwistCommand::kBaseId + 1, 8);
  check_ignored(&kiwi::firmware::BadInputCounters::wrong_length);
}

TEST(FrameDispatcher, UnknownIdentifier) {
  h.deliver_raw(0x0A1, 8);  // inside the filters, in no kiwidrive block
  check_ignored(&kiwi::firmware::BadInputCounters::unknown_id);
}

TEST(FrameDispatcher, OutOfRangeValue) {
  h.deliver_raw(protocol::TwistCommand::kBaseId + 1, 7, 0x7F);  // 32.639 m/s
  check_ignored(&kiwi::firmware::BadInputCounters::out_of_range);
}

TEST(FrameDispatcher, FrameForAnotherNode) {
  protocol::TwistCommand other;
  other.xi_dot_m_s = -1.0F;
  other.alive_counter = 0;
  h.deliver(other, 2);
  check_ignored(&kiwi::firmware::BadInputCounters::other_node);
}

TEST(FrameDispatcher, AFrameOnlyADriveSendsWithOurNodeId) {
  h.deliver(protocol::Heartbeat{});
  check_ignored(&kiwi::firmware::BadInputCounters::other_node);
}

TEST(FrameDispatcher, RepeatedAliveCounter) {
  protocol::TwistCommand repeat;
  repeat.xi_dot_m_s = -1.0F;
  repeat.alive_counter = 19;  // hold_twist sent 0..19 (20 commands) ... and the last one was 19
  h.deliver(repeat);
  check_ignored(&kiwi::firmware::BadInputCounters::stale_alive);
}

TEST(FrameDispatcher, AliveCounterGoingBackwards) {
  protocol::TwistCommand stale;
  stale.xi_dot_m_s = -1.0F;
  stale.alive_counter = 10;
  h.deliver(stale);
  check_ignored(&kiwi::firmware::BadInputCounters::stale_alive);
}

TEST(FrameDispatcher, AfterABurstOfLostFramesTheCommanderIsFollowedFromItsNextFrame) {
  h.lose_motion_frames(20);  // its counter jumps by 21, more than the 8 one frame may skip
  h.hold_twist(0.2F, 0.0F, 0.0F, kReachSpeedTicks);
  CHECK(h.app().state() == DriveState::operation_enabled);
  DOUBLES_EQUAL(0.2, h.controller.last_twist(0), 1e-6);
  LONGS_EQUAL(1, h.app().bad_input().stale_alive);  // only the frame after the gap
  LONGS_EQUAL(1, h.app().bad_input().total());
}

TEST(FrameDispatcher, IllegalStateCommand) {
  h.command(StateCommandCode::fault_reset);  // not in fault
  check_ignored(&kiwi::firmware::BadInputCounters::wrong_state);
}

TEST(FrameDispatcher, ParameterWriteWhileEnabled) {
  const auto response = h.parameter(Operation::write, ParameterIndex::max_linear_speed_m_s, 100);
  LONGS_EQUAL(static_cast<int>(Status::not_while_enabled), response.status);
  DOUBLES_EQUAL(1.5, h.app().parameters().value(ParameterIndex::max_linear_speed_m_s), 1e-6);
  check_ignored(&kiwi::firmware::BadInputCounters::wrong_state);
}

TEST(FrameDispatcher, HilFramesOutsideHilMode) {
  h.deliver(protocol::HilSensorEncoders{});
  check_ignored(&kiwi::firmware::BadInputCounters::wrong_state);
}

TEST(FrameDispatcher, CountersAreReportedInTheDiagnosticsFrames) {
  h.deliver_raw(protocol::TwistCommand::kBaseId + 1, 2);
  h.deliver_raw(0x0A1, 8);
  h.deliver_raw(0x0A2, 8);
  h.hold_twist(0.4F, 0.0F, 0.0F, kDiagnosticsPeriodTicks);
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
TEST(FrameDispatcher, AFloodOfRandomFramesChangesNothing) {
  std::uint32_t random = 12345;
  const auto next = [&random]() {
    random = random * 1664525U + 1013904223U;
    return random >> 8U;
  };
  int delivered = 0;
  constexpr int kFloodTicks = 2 * kTicksPerSecond;
  for (int tick = 0; tick < kFloodTicks; ++tick) {
    if (tick % kStreamPeriodTicks == 0) {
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

TEST_GROUP(FrameDispatcherStates) {
  AppHarness<> h;
};

TEST(FrameDispatcherStates, MotionCommandsOfAnotherModeAreRefused) {
  h.enable(protocol::DriveMode::twist);
  h.voltages(Vector3f(6.0F, 0.0F, 0.0F));
  h.tick();
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
  DOUBLES_EQUAL(0.0, h.fake.pwm.duty()[0], 0.0);
}

TEST(FrameDispatcherStates, ModeChangesOnlyThroughSwitchedOn) {
  h.enable(protocol::DriveMode::twist);
  h.command(StateCommandCode::enable_operation, protocol::DriveMode::wheel_speed);
  CHECK(h.app().mode() == protocol::DriveMode::twist);
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
  h.command(StateCommandCode::disable_operation);
  h.command(StateCommandCode::enable_operation, protocol::DriveMode::wheel_speed);
  CHECK(h.app().mode() == protocol::DriveMode::wheel_speed);
}

TEST(FrameDispatcherStates, BusOffStartsRecoveryOnceAndIsCounted) {
  constexpr int kBusOffTicks = 5;
  h.fake.can.set_state(kiwi::hal::CanBusState::bus_off);
  h.tick(kBusOffTicks);
  LONGS_EQUAL(1, h.fake.can.recovery_requests());
  h.fake.can.set_state(kiwi::hal::CanBusState::error_active);
  h.tick(kDiagnosticsPeriodTicks - kBusOffTicks);
  protocol::DiagnosticsBus bus;
  CHECK_TRUE(h.last_sent(bus));
  LONGS_EQUAL(1, bus.bus_off_count);
}

TEST(FrameDispatcherStates, FramesThatCannotBeQueuedAreCounted) {
  h.fake.can.refuse_sends(true);
  h.tick(kHeartbeatPeriodTicks);
  CHECK(h.app().bad_input().tx_dropped > 0);
}
