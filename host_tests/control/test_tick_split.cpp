// observe(in) followed by control() is step(in), bit for bit, in double,
// float and fixed point (the split exists for on-target instruction counts).
#include <cstring>

#include "control_test_support.hpp"
#include "eigen_checks.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/fixed_point_design.hpp"

namespace {

template <typename A, typename B>
bool same_bits(const A& a, const B& b) {
  static_assert(sizeof(a) == sizeof(b));
  return std::memcmp(&a, &b, sizeof(a)) == 0;
}

template <typename Out>
bool same_output(const Out& a, const Out& b) {
  return same_bits(a.voltage_v, b.voltage_v) &&
         same_bits(a.estimated_wheel_speed_rad_s, b.estimated_wheel_speed_rad_s) &&
         same_bits(a.estimated_current_a, b.estimated_current_a) &&
         same_bits(a.angle_innovation_rad, b.angle_innovation_rad) &&
         a.voltage_saturated == b.voltage_saturated;
}

template <typename Scalar>
void check_split_is_step() {
  const auto gains = kiwi::control::cast_gains<Scalar>(kiwi::test::realistic_gains_20khz());
  kiwi::control::DriveController<Scalar> whole(gains.mimo);
  kiwi::control::DriveController<Scalar> split(gains.mimo);
  const Eigen::Matrix<Scalar, 3, 1> twist(Scalar(1.5), Scalar(0), Scalar(6));
  whole.set_twist_command(twist);
  split.set_twist_command(twist);
  int mismatches = 0;
  kiwi::test::run_shared_inputs(
      [&](const Eigen::Vector3d& increment, const Eigen::Vector3d& current, bool valid, double bus) {
        const typename kiwi::control::DriveController<Scalar>::Input in{
            increment.cast<Scalar>(), current.cast<Scalar>(), valid, static_cast<Scalar>(bus)};
        const auto a = whole.step(in);
        split.observe(in);
        const auto b = split.control();
        mismatches += same_output(a, b) ? 0 : 1;
      });
  LONGS_EQUAL(0, mismatches);
  CHECK(same_bits(whole.integrator_rad(), split.integrator_rad()));
}

}  // namespace

TEST_GROUP(TickSplit){};

TEST(TickSplit, ObserveThenControlIsStepInDouble) {
  check_split_is_step<double>();
}

TEST(TickSplit, ObserveThenControlIsStepInFloat) {
  check_split_is_step<float>();
}

TEST(TickSplit, ObserveThenControlIsStepInFixedPoint) {
  const auto& g = kiwi::test::realistic_gains_20khz();
  const auto f = kiwi::control::make_fixed_gains(g.mimo, kiwi::test::realistic_parameters());
  kiwi::control::FixedPointDriveController whole(f);
  kiwi::control::FixedPointDriveController split(f);
  const auto twist = kiwi::control::to_fixed_twist(f.format, Eigen::Vector3d(1.5, 0.0, 6.0));
  whole.set_twist_command(twist);
  split.set_twist_command(twist);
  int mismatches = 0;
  kiwi::test::run_shared_inputs(
      [&](const Eigen::Vector3d& increment, const Eigen::Vector3d& current, bool valid, double bus) {
        const auto in = kiwi::control::to_fixed_input(f.format, increment, current, valid, bus);
        const auto a = whole.step(in);
        split.observe(in);
        const auto b = split.control();
        mismatches += kiwi::test::same_fixed_output(a, b) ? 0 : 1;
      });
  LONGS_EQUAL(0, mismatches);
  CHECK(whole.integrator() == split.integrator());
}
