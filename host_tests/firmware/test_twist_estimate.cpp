// The telemetry's estimated twist: made by the main loop from the tick's
// wheel speeds, taken by the CAN poll.
#include <Eigen/Core>

#include "eigen_checks.hpp"
#include "kiwi/firmware/twist_estimate.hpp"
#include "kiwi/model/builtin_parameters.hpp"
#include "kiwi/model/kinematics.hpp"

namespace {

const kiwi::model::Geometry kGeometry = kiwi::model::ethon_realistic_parameters().geometry;

}  // namespace

TEST_GROUP(TwistEstimate) {
  kiwi::firmware::TwistEstimate estimate{kiwi::model::robot_twist_from_wheels_matrix<float>(kGeometry)};
};

TEST(TwistEstimate, ZeroUntilTheMainLoopMadeOne) {
  CHECK_MATRIX_NEAR(Eigen::Vector3f::Zero(), estimate.latest(), 0.0);
}

TEST(TwistEstimate, TheCanPollGetsTheTwistOfTheNewestWheelSpeeds) {
  const Eigen::Matrix3f wheels_from_twist = kiwi::model::wheel_speeds_from_twist_matrix<float>(kGeometry);
  estimate.update(wheels_from_twist * Eigen::Vector3f(0.1F, 0.0F, 0.0F));
  estimate.update(wheels_from_twist * Eigen::Vector3f(0.2F, -0.3F, 1.0F));
  CHECK_MATRIX_NEAR(Eigen::Vector3f(0.2F, -0.3F, 1.0F), estimate.latest(), 1e-5);
}

TEST(TwistEstimate, ACanPollWithoutANewOneKeepsTheLast) {
  const Eigen::Matrix3f wheels_from_twist = kiwi::model::wheel_speeds_from_twist_matrix<float>(kGeometry);
  estimate.update(wheels_from_twist * Eigen::Vector3f(0.0F, 0.5F, 0.0F));
  (void)estimate.latest();
  CHECK_MATRIX_NEAR(Eigen::Vector3f(0.0F, 0.5F, 0.0F), estimate.latest(), 1e-5);
}
