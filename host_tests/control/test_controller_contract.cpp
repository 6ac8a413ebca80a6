// The controller contract (kiwi/control/controller_contract.hpp): which
// controllers provide it, checked by the compiler, and the one float<->Q
// conversion of the fixed-point adapter (kiwi/control/fixed_point_adapter.hpp).
#include <Eigen/Core>
#include <array>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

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
// The M3 image's adapter takes the increments as counted; every other controller in radians.
using CountingAdapter = kiwi::control::FixedPointAdapter<float, kiwi::control::FixedPointDriveController,
                                                         kiwi::control::EncoderIncrements::counts>;
static_assert(DriveControllerContract<CountingAdapter>);
static_assert(kiwi::control::TakesEncoderCounts<CountingAdapter>);
static_assert(kiwi::control::TakesEncoderCounts<kiwi::fakes::FakeCountingController>);
static_assert(!kiwi::control::TakesEncoderCounts<kiwi::control::FixedPointAdapter<float>>);
static_assert(!kiwi::control::TakesEncoderCounts<kiwi::control::DriveController<float>>);
// Q-format integers in and out: the application needs the adapter in front.
static_assert(!DriveControllerContract<kiwi::control::FixedPointDriveController>);
// Only the adapter's outputs skip the application's finiteness checks.
static_assert(kiwi::control::FiniteOutputs<kiwi::control::FixedPointAdapter<float>>);
static_assert(!kiwi::control::FiniteOutputs<kiwi::control::DriveController<float>>);
static_assert(!kiwi::control::FiniteOutputs<kiwi::control::PerWheelPiController<float>>);
static_assert(!kiwi::control::FiniteOutputs<kiwi::fakes::FakeController>);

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

// The float boundary runs in integer arithmetic on the bits (no library call
// on an FPU-less core): for every kind of float, the integers (and floats) of
// the exact arithmetic in double, where x·2^n and the int32 are exact.
TEST(FixedPointAdapter, TheFloatBoundaryInIntegersIsTheExactArithmetic) {
  std::mt19937 random(2026);
  std::vector<std::uint32_t> patterns = {0x00000000U, 0x80000000U, 0x00000001U, 0x007FFFFFU, 0x00800000U,
                                         0x3F000000U, 0xBF000000U, 0x3EFFFFFFU, 0x3FC00000U, 0xBFC00000U,
                                         0x4F000000U, 0xCF000000U, 0x4EFFFFFFU, 0x7F7FFFFFU, 0x7F800000U,
                                         0xFF800000U, 0x7FC00000U, 0xFFC00001U};
  for (int k = 0; k < 200000; ++k) {
    patterns.push_back(static_cast<std::uint32_t>(random()));
  }
  for (int k = 0; k < 200000; ++k) {  // values a Q format holds: |x| up to 2^(31-n)
    const float x = std::ldexp(static_cast<float>(static_cast<std::int32_t>(random())), -(k % 40));
    patterns.push_back(std::bit_cast<std::uint32_t>(x));
  }
  for (std::size_t k = 0; k < patterns.size(); ++k) {
    const float x = std::bit_cast<float>(patterns[k]);
    const int n = static_cast<int>(k % 32);
    if (to_q(x, n) != to_q(static_cast<double>(x), n)) {
      FAIL_TEST(("to_q of bits " + std::to_string(patterns[k]) + " at " + std::to_string(n)).c_str());
    }
  }
  for (int k = 0; k < 400000; ++k) {
    const auto raw = k < 3
                         ? std::array<std::int32_t, 3>{INT32_MIN, INT32_MAX, -1}[static_cast<std::size_t>(k)]
                         : static_cast<std::int32_t>(random()) >> (k % 31);
    const int n = k % 32;
    const float single = from_q<float>(raw, n);
    const auto exact = static_cast<float>(from_q<double>(raw, n));
    if (std::bit_cast<std::uint32_t>(single) != std::bit_cast<std::uint32_t>(exact)) {
      FAIL_TEST(("from_q of " + std::to_string(raw) + " at " + std::to_string(n)).c_str());
    }
  }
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

// Counted increments reach the angle format as counts · radians_per_count
// (the float's 24 bits, held exactly) rounded once, half up; the ends of
// int16 saturate in a format too fine for them, never wrap.
TEST(FixedPointAdapter, CountedIncrementsAreTheExactProductRoundedOnce) {
  const kiwi::control::FixedFormat format;
  for (const float per_count : {6.2831853F / 15748.0F, 6.2831853F / 2048.0F, 1e-5F, 0.7F}) {
    const auto scale = kiwi::control::fixed::scalar_to_q(per_count, format.angle_bits);
    CHECK(scale.shift == 0 || (scale.value >= (1 << 26) && scale.value < (1 << 27)));
    kiwi::control::CountedControlInput<float> in{};
    for (int counts = -3000; counts <= 3000; ++counts) {
      in.wheel_increment_counts = {static_cast<std::int16_t>(counts), 0, 0};
      const auto q = kiwi::control::to_fixed_input(format, in, scale).wheel_angle_increment[0];
      const double exact =
          std::floor(counts * static_cast<double>(per_count) * std::ldexp(1.0, format.angle_bits) + 0.5);
      if (exact > INT32_MAX || exact < INT32_MIN) {
        LONGS_EQUAL(exact > 0 ? INT32_MAX : INT32_MIN, q);
      } else if (static_cast<double>(q) != exact) {
        FAIL_TEST(("counts " + std::to_string(counts) + " at " + std::to_string(per_count)).c_str());
      }
    }
  }
  const auto coarse = kiwi::control::fixed::scalar_to_q(1.0F, format.angle_bits);
  kiwi::control::CountedControlInput<float> ends{};
  ends.wheel_increment_counts = {INT16_MAX, INT16_MIN, 1};
  const auto q = kiwi::control::to_fixed_input(format, ends, coarse).wheel_angle_increment;
  LONGS_EQUAL(INT32_MAX, q[0]);
  LONGS_EQUAL(INT32_MIN, q[1]);
  LONGS_EQUAL(1 << format.angle_bits, q[2]);
}
