// The parameter server: parameters over CAN, saved in flash, applied at once.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "app_test_names.hpp"
#include "eigen_checks.hpp"

TEST_GROUP(ParameterServer) {
  AppHarness<> h;
};

TEST(ParameterServer, ReadAnswersWithTheValue) {
  const auto response = h.parameter(Operation::read, ParameterIndex::command_timeout_ms);
  LONGS_EQUAL(static_cast<int>(Status::ok), response.status);
  LONGS_EQUAL(100000, response.value_milli);
  LONGS_EQUAL(static_cast<int>(ParameterIndex::command_timeout_ms), response.index);
}

TEST(ParameterServer, WriteChangesTheBehaviour) {
  constexpr int kWrittenTimeoutTicks = kCommandTimeoutTicks / 2;
  CHECK_EQUAL(
      static_cast<int>(Status::ok),
      h.parameter(Operation::write, ParameterIndex::command_timeout_ms, kWrittenTimeoutTicks * 1000).status);
  h.enable();
  h.twist(0.0F, 0.0F, 0.0F);
  h.tick(kWrittenTimeoutTicks);
  LONGS_EQUAL(0, h.app().faults());
  h.tick(1);
  LONGS_EQUAL(fault::command_timeout, h.app().faults());
}

TEST(ParameterServer, OutOfRangeWritesAreRefusedAndCounted) {
  const auto response = h.parameter(Operation::write, ParameterIndex::node_id, 16000);
  LONGS_EQUAL(static_cast<int>(Status::out_of_range), response.status);
  LONGS_EQUAL(1000, response.value_milli);  // unchanged
  LONGS_EQUAL(1, h.app().bad_input().out_of_range);
}

TEST(ParameterServer, UnknownIndexIsRefusedAndCounted) {
  const auto response = h.parameter(Operation::read, static_cast<std::uint8_t>(200));
  LONGS_EQUAL(static_cast<int>(Status::unknown_index), response.status);
  LONGS_EQUAL(1, h.app().bad_input().out_of_range);
}

TEST(ParameterServer, ReadWorksWhileEnabled) {
  h.enable();
  LONGS_EQUAL(static_cast<int>(Status::ok), h.parameter(Operation::read, ParameterIndex::gain_set).status);
}

TEST(ParameterServer, SaveAndRestartKeepsTheValues) {
  h.parameter(Operation::write, ParameterIndex::max_linear_speed_m_s, 800);
  CHECK_EQUAL(static_cast<int>(Status::ok), h.parameter(Operation::save, 0).status);
  h.restart();
  CHECK_FALSE(h.app().parameters_from_defaults());
  DOUBLES_EQUAL(0.8, h.app().parameters().value(ParameterIndex::max_linear_speed_m_s), 1e-6);
}

TEST(ParameterServer, SaveWhileEnabledIsRefused) {
  h.enable();
  LONGS_EQUAL(static_cast<int>(Status::not_while_enabled), h.parameter(Operation::save, 0).status);
  LONGS_EQUAL(0, h.fake.flash.erase_count());
}

TEST(ParameterServer, ASaveIsWrittenInTheMainLoopAndAnsweredAfter) {
  protocol::ParameterRequest save;
  save.operation = static_cast<std::uint8_t>(Operation::save);
  h.deliver(save);
  h.fake.can.sent().clear();
  h.app().poll_can();
  LONGS_EQUAL(0, h.fake.flash.erase_count());  // not in the CAN poll (the tick interrupt)
  LONGS_EQUAL(0, h.count_sent<protocol::ParameterResponse>());
  LONGS_EQUAL(static_cast<int>(Status::busy),
              h.request_parameter(Operation::write, ParameterIndex::max_linear_speed_m_s, 800).status);
  h.app().run_background();
  LONGS_EQUAL(1, h.fake.flash.erase_count());
  h.app().poll_can();
  protocol::ParameterResponse response;
  CHECK(h.last_sent(response));
  LONGS_EQUAL(static_cast<int>(Operation::save), response.operation);
  LONGS_EQUAL(static_cast<int>(Status::ok), response.status);
  LONGS_EQUAL(static_cast<int>(Status::ok),
              h.parameter(Operation::write, ParameterIndex::max_linear_speed_m_s, 800).status);
}

TEST(ParameterServer, NoEnableWhileASaveIsPending) {
  h.command(StateCommandCode::shutdown);
  h.command(StateCommandCode::switch_on);
  protocol::ParameterRequest save;
  save.operation = static_cast<std::uint8_t>(Operation::save);
  h.deliver(save);
  h.app().poll_can();
  h.command(StateCommandCode::enable_operation);
  CHECK(h.app().state() == DriveState::switched_on);
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
  h.tick();  // the main loop writes it, the next poll answers
  h.command(StateCommandCode::enable_operation);
  CHECK(h.app().state() == DriveState::operation_enabled);
}

TEST(ParameterServer, FailingFlashIsReported) {
  h.fake.flash.cut_power_after(10);
  LONGS_EQUAL(static_cast<int>(Status::storage_failed), h.parameter(Operation::save, 0).status);
}

TEST(ParameterServer, RestoreDefaults) {
  h.parameter(Operation::write, ParameterIndex::max_linear_speed_m_s, 800);
  h.parameter(Operation::restore_defaults, 0);
  DOUBLES_EQUAL(1.5, h.app().parameters().value(ParameterIndex::max_linear_speed_m_s), 1e-6);
}

TEST(ParameterServer, NodeIdChangesAfterTheAnswer) {
  const auto response = h.parameter(Operation::write, ParameterIndex::node_id, 5000);
  LONGS_EQUAL(static_cast<int>(Status::ok), response.status);  // answered from node 1
  LONGS_EQUAL(5, h.app().node_id());
  h.fake.can.sent().clear();
  h.tick(kHeartbeatPeriodTicks);
  LONGS_EQUAL(1, h.count_sent<protocol::Heartbeat>(5));
  LONGS_EQUAL(0, h.count_sent<protocol::Heartbeat>(1));
  h.command(StateCommandCode::shutdown);  // node 1 is not us any more
  LONGS_EQUAL(1, h.app().bad_input().other_node);
}

TEST(ParameterServer, TelemetryRatesAreParameters) {
  h.parameter(Operation::write, ParameterIndex::wheel_speed_period_ms, 0);
  h.parameter(Operation::write, ParameterIndex::pose_period_ms, 100000);
  h.fake.can.sent().clear();
  h.tick(kTicksPerSecond);
  LONGS_EQUAL(0, h.count_sent<protocol::WheelSpeeds>());
  LONGS_EQUAL(10, h.count_sent<protocol::OdometryPose>());
}

TEST(ParameterServer, OneGainSetOnlyForControllersWithout) {
  h.parameter(Operation::write, ParameterIndex::gain_set, 1000);
  h.command(StateCommandCode::shutdown);
  h.command(StateCommandCode::switch_on);
  h.command(StateCommandCode::enable_operation);
  CHECK(h.app().state() == DriveState::switched_on);
  LONGS_EQUAL(1, h.app().bad_input().wrong_state);
}

TEST(ParameterServer, GainSetIsSelectedOnEnable) {
  AppHarness<FakeGainSetController> g;
  g.parameter(Operation::write, ParameterIndex::gain_set, 1000);
  g.enable();
  LONGS_EQUAL(1, g.controller.selected);
  g.command(StateCommandCode::disable_operation);
  g.parameter(Operation::write, ParameterIndex::gain_set, 3000);  // in range, but the controller has two
  g.command(StateCommandCode::enable_operation);
  CHECK(g.app().state() == DriveState::switched_on);
}
