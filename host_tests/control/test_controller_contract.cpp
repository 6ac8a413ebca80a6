// The controller contract (kiwi/control/controller_contract.hpp): which
// controllers provide it, checked by the compiler, and the one float<->Q
// conversion of the fixed-point adapter (kiwi/control/fixed_point_adapter.hpp).
#include <Eigen/Core>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>

#include "control_test_support.hpp"
#include "eigen_checks.hpp"
#include "fake_controller.hpp"
#include "kiwi/control/controller_contract.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/fixed_point_adapter.hpp"
#include "kiwi/control/fixed_point_design.hpp"

using kiwi::control::ControllerVector;
using kiwi::control::DriveControllerContract;
using kiwi::control::fixed::from_q;
using kiwi::control::fixed::to_q;

static_assert(DriveControllerContract<kiwi::control::DriveController<float>>);
static_assert(DriveControllerContract<kiwi::control::DriveController<double>>);
static_assert(DriveControllerContract<kiwi::control::PerWheelPiController<float>>);
static_assert(DriveControllerContract<kiwi::control::FixedPointAdapter<float>>);
static_assert(DriveControllerContract<kiwi::fakes::FakeController>);
// Q-format integers in and out: the application needs the adapter in front.
static_assert(!DriveControllerContract<kiwi::control::FixedPointDriveController>);

namespace {

// One tick at rest (no motion, no current, 24 V) with no twist commanded.
template <DriveControllerContract Controller>
double volts_at_rest(Controller& controller) {
  using Scalar = kiwi::control::ControllerScalar<Controller>;
  controller.reset();
  controller.set_twist_command(ControllerVector<Controller>::Zero());
  typename Controller::Input in{};
  in.wheel_angle_increment_rad.setZero();
  in.motor_current_a.setZero();
  in.currents_valid = true;
  in.bus_voltage_v = Scalar(24);
  const typename Controller::Output out = controller.step(in);
  return static_cast<double>(out.voltage_v.cwiseAbs().maxCoeff());
}

}  // namespace

TEST_GROUP(ControllerContract){};

TEST(ControllerContract, AtRestWithoutACommandEveryControllerAppliesNoVoltage) {
  const auto& gains = kiwi::test::realistic_gains_20khz();
  const auto float_gains = kiwi::control::cast_gains<float>(gains);
  kiwi::control::DriveController<float> mimo(float_gains.mimo);
  kiwi::control::PerWheelPiController<float> pi(float_gains.pi);
  kiwi::control::FixedPointAdapter<float> fixed(
      kiwi::control::make_fixed_gains(gains.mimo, kiwi::test::realistic_parameters()));
  kiwi::fakes::FakeController fake;
  DOUBLES_EQUAL(0.0, volts_at_rest(mimo), 1e-6);
  DOUBLES_EQUAL(0.0, volts_at_rest(pi), 1e-6);
  DOUBLES_EQUAL(0.0, volts_at_rest(fixed), 0.0);
  DOUBLES_EQUAL(0.0, volts_at_rest(fake), 0.0);
}

TEST_GROUP(FixedPointAdapter){};

TEST(FixedPointAdapter, RoundsToNearestWithTiesAwayFromZero) {
  LONGS_EQUAL(2, to_q(1.5F, 0));
  LONGS_EQUAL(-2, to_q(-1.5F, 0));
  LONGS_EQUAL(1, to_q(0.3, 2));    // 1.2
  LONGS_EQUAL(3, to_q(0.375, 3));  // exact
  LONGS_EQUAL(-805306368, to_q(-0.75F, 30));
}

// The scaling at the Q-format boundary is a multiplication by 2^n built from
// its bits: the very value ldexp gives, for every shift a format can have.
TEST(FixedPointAdapter, ScalingIsLdexpExactly) {
  using kiwi::control::fixed::power_of_two;
  for (int n = -100; n <= 100; ++n) {
    DOUBLES_EQUAL(std::ldexp(1.0F, n), power_of_two<float>(n), 0.0);
    DOUBLES_EQUAL(std::ldexp(1.0, n), power_of_two<double>(n), 0.0);
    const float x = -0.3F + 0.0137F * static_cast<float>(n);
    DOUBLES_EQUAL(std::ldexp(x, n), x * power_of_two<float>(n), 0.0);
  }
  LONGS_EQUAL(std::lround(std::ldexp(0.123456789, 20)), to_q(0.123456789, 20));
  DOUBLES_EQUAL(std::ldexp(-12345.0F, -13), from_q<float>(-12345, 13), 0.0);
}

TEST(FixedPointAdapter, SaturatesOutOfRangeAndMapsNanToZero) {
  LONGS_EQUAL(std::numeric_limits<std::int32_t>::max(), to_q(1e10F, 0));
  LONGS_EQUAL(std::numeric_limits<std::int32_t>::min(), to_q(-1e10F, 0));
  LONGS_EQUAL(0, to_q(std::numeric_limits<float>::quiet_NaN(), 8));
  // In double the last representable integers round in, the next ones saturate.
  LONGS_EQUAL(2147483647, to_q(2147483647.4, 0));
  LONGS_EQUAL(std::numeric_limits<std::int32_t>::max(), to_q(2147483647.5, 0));
  LONGS_EQUAL(-2147483647 - 1, to_q(-2147483648.4, 0));
  LONGS_EQUAL(std::numeric_limits<std::int32_t>::min(), to_q(-2147483648.5, 0));
}

TEST(FixedPointAdapter, FloatAndDoubleGiveTheSameIntegersForTheSameSignals) {
  // Values exact in float: both scalars must hand the integer controller the same inputs.
  const kiwi::control::FixedFormat format;
  kiwi::control::ControlInput<float> single{Eigen::Vector3f(1e-3F, -2.5e-4F, 0.125F),
                                            Eigen::Vector3f(1.75F, -0.5F, 3.0F), true, 23.5F};
  const kiwi::control::ControlInput<double> twin{single.wheel_angle_increment_rad.cast<double>(),
                                                 single.motor_current_a.cast<double>(), true, 23.5};
  const auto a = kiwi::control::to_fixed_input(format, single);
  const auto b = kiwi::control::to_fixed_input(format, twin);
  CHECK(a.wheel_angle_increment == b.wheel_angle_increment);
  CHECK(a.motor_current == b.motor_current);
  LONGS_EQUAL(b.bus_voltage, a.bus_voltage);
  DOUBLES_EQUAL(23.5, from_q<double>(a.bus_voltage, format.voltage_bits), 0.0);
  DOUBLES_EQUAL(1.75F, from_q<float>(a.motor_current[0], format.current_bits), 0.0);
}
