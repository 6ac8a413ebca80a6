// The telemetry scheduler: periodic frames at their rates and the heartbeat at once on a change.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "app_test_names.hpp"
#include "eigen_checks.hpp"

TEST_GROUP(TelemetryScheduler) {
  AppHarness<> h;
};

TEST(TelemetryScheduler, HeartbeatAtTenHertzWithStateFaultsAndAliveCounter) {
  h.tick(kTicksPerSecond);
  LONGS_EQUAL(10, h.count_sent<protocol::Heartbeat>());
  protocol::Heartbeat heartbeat;
  CHECK_TRUE(h.last_sent(heartbeat));
  LONGS_EQUAL(static_cast<int>(DriveState::switch_on_disabled), heartbeat.state);
  LONGS_EQUAL(0, heartbeat.fault_bits);
  LONGS_EQUAL(9, heartbeat.alive_counter);
  CHECK_TRUE(heartbeat.parameters_from_defaults);
}

TEST(TelemetryScheduler, TelemetryAtTheDefaultRates) {
  h.tick(kTicksPerSecond);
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

TEST(TelemetryScheduler, PollingTwiceInATickSendsNothingTwice) {
  constexpr int kPeriods = 10;
  for (int i = 0; i < kPeriods * kWheelSpeedPeriodTicks; ++i) {
    h.tick();
    h.app().poll_can();
  }
  LONGS_EQUAL(kPeriods, h.count_sent<protocol::WheelSpeeds>());
}

TEST(TelemetryScheduler, EstimatesAndOdometryAreReported) {
  const auto geometry = kiwi::test::test_config().geometry;
  const float counts_per_rad = kiwi::test::test_config().encoder_counts_per_wheel_rev / 6.2831853F;
  // Wheels as for 0.5 m/s along ξ: counts per tick (rounded, carried).
  const Eigen::Vector3f counts_per_tick = kiwi::model::wheel_speeds_from_twist_matrix<float>(geometry) *
                                          Vector3f(0.5F, 0.0F, 0.0F) * kTickS * counts_per_rad;
  Eigen::Vector3f carry = Eigen::Vector3f::Zero();
  h.enable();
  for (int i = 0; i < kTicksPerSecond; ++i) {
    if (i % kStreamPeriodTicks == 0) {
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
  // The last one went out at tick 985 (every 20 ms from tick 5), with the
  // pose of the odometry's last 10 ms batch (integrated by the main loop at tick 980).
  protocol::OdometryPose pose;
  CHECK_TRUE(h.last_sent(pose));
  DOUBLES_EQUAL(0.49, pose.x_m, 0.0015);
  DOUBLES_EQUAL(0.0, pose.y_m, 0.0015);
  protocol::EstimatedTwist twist;
  CHECK_TRUE(h.last_sent(twist));
  DOUBLES_EQUAL(0.5, twist.xi_dot_m_s, 0.05);  // one tick of quantised counts
  protocol::WheelSpeeds speeds;
  CHECK_TRUE(h.last_sent(speeds));
  DOUBLES_EQUAL(counts_per_tick(0) / counts_per_rad / kTickS, speeds.wheel_speed_1_rad_s, 0.5);
}

TEST(TelemetryScheduler, AStateChangeIsReportedAtOnce) {
  constexpr int kBetweenHeartbeatsTicks = 5;
  h.tick(kBetweenHeartbeatsTicks);  // not at a periodic heartbeat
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

TEST(TelemetryScheduler, ALatchedFaultIsReportedAtOnce) {
  h.enable();
  h.tick(kFirstCommandTimeoutTicks);
  h.fake.can.sent().clear();
  h.tick(1);
  protocol::Heartbeat heartbeat;
  CHECK_TRUE(h.last_sent(heartbeat));
  LONGS_EQUAL(fault::command_timeout, heartbeat.fault_bits);
}
