// The application with the real controllers (DriveController<float>,
// PerWheelPiController<float>) driving the simulated drivetrain
// (simulated_robot.hpp) through the fake HAL: commands arrive over CAN, the
// robot moves, the telemetry reports it, and the safety reactions stop the
// simulated robot, not just a fake.
#include <Eigen/Dense>
#include <cmath>
#include <cstdint>

#include "eigen_checks.hpp"
#include "simulated_robot.hpp"

using kiwi::test::DriveState;
using kiwi::test::float_gains;
using kiwi::test::kTickS;
using kiwi::test::MimoController;
using kiwi::test::PiController;
using kiwi::test::robot;
using kiwi::test::SimulatedRobot;
namespace protocol = kiwi::protocol;
namespace fault = kiwi::protocol::fault;

TEST_GROUP(ClosedLoop){};

TEST(ClosedLoop, ACommandedTwistIsReachedAndReportedBack) {
  SimulatedRobot<MimoController> simulated;
  simulated.h.enable();
  simulated.drive(0.4F, -0.2F, 0.5F, 2.5);
  CHECK_MATRIX_NEAR(Eigen::Vector3d(0.4, -0.2, 0.5), simulated.twist(), 0.02);
  protocol::EstimatedTwist reported;
  CHECK_TRUE(simulated.h.last_sent(reported));
  DOUBLES_EQUAL(0.4, reported.xi_dot_m_s, 0.02);
  DOUBLES_EQUAL(-0.2, reported.eta_dot_m_s, 0.02);
  DOUBLES_EQUAL(0.5, reported.omega_rad_s, 0.02);
  LONGS_EQUAL(0, simulated.h.app().faults());
}

TEST(ClosedLoop, OdometryFollowsTheSimulatedPath) {
  SimulatedRobot<MimoController> simulated;
  simulated.h.enable();
  simulated.drive(0.5F, 0.0F, 0.0F, 2.0);
  simulated.drive(0.0F, 0.0F, 0.0F, 1.0);
  // The plant's own wheel angles give the true path for a straight run.
  const Eigen::Vector3d body = kiwi::model::robot_twist_from_wheels_matrix<double>(robot().geometry) *
                               simulated.plant.wheel_angle_rad();
  DOUBLES_EQUAL(body(0), simulated.h.app().pose().x_m, 0.005);
  DOUBLES_EQUAL(body(1), simulated.h.app().pose().y_m, 0.005);
  CHECK(simulated.h.app().pose().x_m > 0.7);
}

// Ticks a stop from speed_m_s takes at decel_m_s2, or at the controller's own
// acceleration limit when that is lower, with 0.3 s for the jerk limit and settling.
int stop_ticks(double speed_m_s, double decel_m_s2) {
  const double controller_limit = float_gains().mimo.twist_accel_limit;
  const double decel = decel_m_s2 < controller_limit ? decel_m_s2 : controller_limit;
  return static_cast<int>((speed_m_s / decel + 0.3) / kTickS);
}

TEST(ClosedLoop, StoppingTheCommanderStopsTheRobotAndLatchesTheTimeout) {
  SimulatedRobot<MimoController> simulated;
  simulated.h.enable();
  simulated.drive(0.6F, 0.0F, 0.0F, 2.0);
  DOUBLES_EQUAL(0.6, simulated.twist()(0), 0.02);
  simulated.step(
      80);  // the last command came 20 ms before the end of drive(); 100 ms after it the drive reacts
  LONGS_EQUAL(0, simulated.h.app().faults());
  simulated.step(1);
  LONGS_EQUAL(fault::command_timeout, simulated.h.app().faults());
  simulated.step(stop_ticks(0.6, 2.0));  // 2 m/s^2: the default max_linear_accel_m_s2
  CHECK(simulated.h.app().state() == DriveState::fault);
  CHECK(simulated.h.fake.pwm.mode() == kiwi::hal::BridgeMode::brake);
  CHECK(simulated.plant.wheel_speed_rad_s().cwiseAbs().maxCoeff() < 0.2);
  simulated.step(1000);  // and it holds
  CHECK(simulated.plant.wheel_speed_rad_s().cwiseAbs().maxCoeff() < 0.2);
}

TEST(ClosedLoop, EmergencyStopStopsTheRobot) {
  SimulatedRobot<MimoController> simulated;
  simulated.h.enable();
  simulated.drive(0.6F, 0.0F, 0.0F, 2.0);
  simulated.h.deliver(protocol::EmergencyStop{});
  simulated.step(stop_ticks(0.6, 4.0));  // 4 m/s^2: the default quick-stop deceleration
  CHECK(std::fabs(simulated.twist()(0)) < 0.02);
  LONGS_EQUAL(fault::emergency_stop, simulated.h.app().faults());
  CHECK(simulated.h.app().state() == DriveState::fault);
}

TEST(ClosedLoop, WheelSpeedModeTracksTheWheelSpeeds) {
  SimulatedRobot<MimoController> simulated;
  simulated.h.enable(protocol::DriveMode::wheel_speed);
  const Eigen::Vector3f wheels(5.0F, -3.0F, 2.0F);
  for (int i = 0; i < 100; ++i) {
    simulated.h.wheel_speeds(wheels);
    simulated.step(20);
  }
  CHECK_MATRIX_NEAR(wheels.cast<double>(), simulated.plant.wheel_speed_rad_s(), 0.25);
}

TEST(ClosedLoop, OpenLoopVoltagesReachTheMotors) {
  SimulatedRobot<MimoController> simulated;
  simulated.h.enable(protocol::DriveMode::open_loop_voltage);
  for (int i = 0; i < 10; ++i) {
    simulated.h.voltages(Eigen::Vector3f(6.0F, 0.0F, 0.0F));
    simulated.step(20);
  }
  DOUBLES_EQUAL(6.0, simulated.plant.applied_voltage_v()(0), 1e-3);
  CHECK(simulated.plant.wheel_speed_rad_s()(0) > 1.0);
}

TEST(ClosedLoop, ThePerWheelPiBaselinePlugsInTheSameWay) {
  SimulatedRobot<PiController> simulated;
  simulated.h.enable();
  simulated.drive(0.4F, 0.0F, 0.0F, 2.0);
  DOUBLES_EQUAL(0.4, simulated.twist()(0), 0.03);
  LONGS_EQUAL(0, simulated.h.app().faults());
}
