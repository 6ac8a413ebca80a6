// A robot wired wrong (a motor's leads or an encoder's A and B lines swapped,
// simulated_robot.hpp's Injection) driving in closed loop: the channel's
// polarity or direction parameter makes it drive like a robot wired right.
#include <Eigen/Dense>
#include <cstddef>
#include <cstdint>

#include "eigen_checks.hpp"
#include "simulated_robot.hpp"

namespace {

using kiwi::test::MimoController;
using kiwi::test::ParameterIndex;
using Robot = kiwi::test::SimulatedRobot<MimoController>;
using Operation = kiwi::protocol::ParameterOperation;
using Status = kiwi::protocol::ParameterStatus;

const Eigen::Vector3d kTwist(0.4, -0.2, 0.5);

void set_sign(Robot& robot, ParameterIndex index, int sign) {
  LONGS_EQUAL(static_cast<int>(Status::ok), robot.h.parameter(Operation::write, index, sign * 1000).status);
}

// Drives the twist for 2.5 s; true when it was reached without a fault.
bool follows_the_twist(Robot& robot) {
  robot.h.enable();
  robot.drive(static_cast<float>(kTwist(0)), static_cast<float>(kTwist(1)), static_cast<float>(kTwist(2)),
              2.5);
  return robot.h.app().faults() == 0 && (robot.twist() - kTwist).cwiseAbs().maxCoeff() < 0.02;
}

}  // namespace

TEST_GROUP(ChannelWiring){};

TEST(ChannelWiring, AReversedMotorDoesNotDriveUncorrected) {
  Robot robot;
  robot.inject.motor_reversed[1] = true;
  CHECK_FALSE(follows_the_twist(robot));
}

TEST(ChannelWiring, AReversedMotorIsCorrectedByItsPolarity) {
  for (std::size_t c = 0; c < 3; ++c) {
    Robot robot;
    robot.inject.motor_reversed[c] = true;
    constexpr ParameterIndex kPolarity[3] = {
        ParameterIndex::motor_1_polarity, ParameterIndex::motor_2_polarity, ParameterIndex::motor_3_polarity};
    set_sign(robot, kPolarity[c], -1);
    CHECK_TEXT(follows_the_twist(robot), "motor_N_polarity = -1 on a reversed motor");
  }
}

TEST(ChannelWiring, AReversedEncoderDoesNotDriveUncorrected) {
  Robot robot;
  robot.inject.encoder_reversed[2] = true;
  CHECK_FALSE(follows_the_twist(robot));
}

TEST(ChannelWiring, AReversedEncoderIsCorrectedByItsDirection) {
  for (std::size_t c = 0; c < 3; ++c) {
    Robot robot;
    robot.inject.encoder_reversed[c] = true;
    constexpr ParameterIndex kDirection[3] = {ParameterIndex::encoder_1_direction,
                                              ParameterIndex::encoder_2_direction,
                                              ParameterIndex::encoder_3_direction};
    set_sign(robot, kDirection[c], -1);
    CHECK_TEXT(follows_the_twist(robot), "encoder_N_direction = -1 on a reversed encoder");
  }
}

TEST(ChannelWiring, TheCorrectionIsStoredAndAppliedAfterARestart) {
  Robot robot;
  robot.inject.motor_reversed[0] = true;
  set_sign(robot, ParameterIndex::motor_1_polarity, -1);
  LONGS_EQUAL(static_cast<int>(Status::ok),
              robot.h.parameter(Operation::save, ParameterIndex::node_id).status);
  robot.h.restart();
  CHECK_FALSE(robot.h.app().parameters_from_defaults());
  CHECK_TRUE(follows_the_twist(robot));
}
