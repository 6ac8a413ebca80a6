#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>

#include "control_test_support.hpp"
#include "eigen_checks.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/fixed_point_design.hpp"
#include "kiwi/control/plant_simulator.hpp"

using kiwi::control::ControllerKind;
using kiwi::control::ScalarKind;
namespace fixed = kiwi::control::fixed;

TEST_GROUP(FixedPoint){};

TEST(FixedPoint, ArithmeticRoundsAndSaturates) {
  LONGS_EQUAL(3, fixed::round_shift(5, 1));    // 2.5 → 3
  LONGS_EQUAL(-2, fixed::round_shift(-5, 1));  // −2.5 → −2 (half up)
  LONGS_EQUAL(INT32_MAX, fixed::saturate_to_int32(std::int64_t{1} << 40));
  LONGS_EQUAL(INT32_MIN, fixed::sub_sat(INT32_MIN, 1));
  LONGS_EQUAL(46340, fixed::isqrt(2147395600ULL));  // 46340²
  LONGS_EQUAL(3037000499UL, fixed::isqrt(9223372036854775807ULL));
}

// Against the exact arithmetic in 128 bits: the rounding shift at every
// shift and the saturation, over the ends of the range and random values of
// every magnitude; the word-wise shift-and-saturate over all of int64, and
// the saturating sum and difference of the value's two words.
__extension__ using Wide = __int128;  // the exact reference, wider than any product
TEST(FixedPoint, RoundingShiftAndSaturationAreTheExactArithmetic) {
  std::mt19937_64 random(2026);
  const auto saturated = [](Wide v) {
    return static_cast<std::int32_t>(v > INT32_MAX ? INT32_MAX : (v < INT32_MIN ? INT32_MIN : v));
  };
  const std::array<std::int64_t, 8> ends{INT64_MIN / 2,
                                         INT64_MAX / 2,
                                         -1,
                                         0,
                                         INT64_MIN,
                                         INT64_MAX,
                                         std::int64_t{INT32_MAX} << 32,
                                         std::int64_t{INT32_MIN} << 32};
  std::string first_difference;
  for (int k = 0; k < 800000; ++k) {
    const bool whole_range = k % 2 == 1;  // round_shift itself needs |v| < 2^62
    const int shift = (k / 2) % 63;
    const auto end = static_cast<std::size_t>(k / (2 * 63));  // each end at every shift first
    const std::int64_t v = end < ends.size()
                               ? ends[end]
                               : static_cast<std::int64_t>(random()) >> (whole_range ? k % 64 : 1 + k % 63);
    const Wide wide = v;
    const Wide exact_wide = shift == 0 ? wide : (wide + (Wide{1} << (shift - 1))) >> shift;
    const auto exact_shift = static_cast<std::int64_t>(exact_wide);
    const auto a = static_cast<std::int32_t>(v);
    const auto b = static_cast<std::int32_t>(v >> 32U);
    const bool wrong =
        fixed::add_sat(a, b) != saturated(Wide{a} + b) || fixed::sub_sat(a, b) != saturated(Wide{a} - b) ||
        fixed::round_shift_to_int32(v, shift) != saturated(exact_wide) ||
        (!whole_range && v >= INT64_MIN / 2 && v <= INT64_MAX / 2 &&
         (fixed::round_shift(v, shift) != exact_shift || fixed::saturate_to_int32(v) != saturated(wide)));
    if (wrong && first_difference.empty()) {
      first_difference = std::to_string(v) + " shifted by " + std::to_string(shift);
    }
  }
  STRCMP_EQUAL("", first_difference.c_str());
}

// ⌊√v⌋ is the r with r² ≤ v < (r + 1)², for v of every magnitude, both word sizes' edges.
TEST(FixedPoint, IntegerSquareRootIsTheFloorOfTheRoot) {
  std::mt19937_64 random(17);
  std::string first_wrong;
  for (int k = 0; k < 200000; ++k) {
    const std::uint64_t v = k < 6 ? std::array<std::uint64_t, 6>{0,
                                                                 1,
                                                                 0xFFFFFFFFULL,
                                                                 0x100000000ULL,
                                                                 0xFFFFFFFFFFFFFFFFULL,
                                                                 3}[static_cast<std::size_t>(k)]
                                  : random() >> (k % 64);
    const Wide r = fixed::isqrt(v);
    if ((r * r > Wide{v} || (r + 1) * (r + 1) <= Wide{v}) && first_wrong.empty()) {
      first_wrong = std::to_string(v);
    }
  }
  STRCMP_EQUAL("", first_wrong.c_str());
}

// The 64-by-32-bit division in 32-bit steps is the exact quotient whenever
// it fits 32 bits, and refuses when not: divisors and dividends of every bit
// width, the normalisation's edges (a divisor with its top bit set, or 1).
TEST(FixedPoint, DivisionToThirtyTwoBitsIsTheExactQuotient) {
  std::mt19937_64 random(41);
  std::string first_wrong;
  for (int k = 0; k < 400000; ++k) {
    const std::uint64_t n = k == 0 ? UINT64_MAX : random() >> (k % 64);
    auto d = static_cast<std::uint32_t>(random() >> (32 + (k / 64) % 32));
    d = k % 7 == 0 ? 0x80000000U | d : (k % 11 == 0 ? 1U : d);
    std::uint32_t q = 0;
    const bool fits = d != 0U && n / d <= UINT32_MAX;
    const bool divided = fixed::divide_to_uint32(n, d, q);
    if ((divided != fits || (fits && q != n / d)) && first_wrong.empty()) {
      first_wrong = std::to_string(n) + " / " + std::to_string(d);
    }
  }
  STRCMP_EQUAL("", first_wrong.c_str());
}

// The saturation's scale factor without the 64-bit library division: the
// wide quotient ⌊bound·2^30 / d⌋ it replaces, clamped at 0, wherever that
// quotient is at most 1 (the bound below s·d); 0 for d = 0.
TEST(FixedPoint, LimitFractionIsTheWideDivisionClampedAtZero) {
  std::mt19937_64 random(43);
  std::string first_wrong;
  int compared = 0;
  for (int k = 0; k < 400000; ++k) {
    const auto bound = static_cast<std::int64_t>(random()) >> (30 + k % 34);  // |bound| < 2^33
    const auto d = static_cast<std::int64_t>(static_cast<std::int32_t>(random() >> 32)) >> (k / 7 % 31);
    if (d == 0) {
      LONGS_EQUAL(0, kiwi::control::fixed::unit_fraction(bound, d));  // nothing to scale by: no drive
      continue;
    }
    const std::int64_t wide = (bound * (std::int64_t{1} << kiwi::control::kUnitBits)) / d;
    if (wide > (std::int64_t{1} << kiwi::control::kUnitBits)) {
      continue;  // outside its domain: the bound lies below s·d, s ≤ 1
    }
    ++compared;
    if (kiwi::control::fixed::unit_fraction(bound, d) != std::max<std::int64_t>(wide, 0) &&
        first_wrong.empty()) {
      first_wrong = std::to_string(bound) + " / " + std::to_string(d);
    }
  }
  STRCMP_EQUAL("", first_wrong.c_str());
  CHECK(compared > 100000);
}

// scale() is v·num/den truncated towards zero, saturated to int32, for
// components, numerators and divisors of every sign and size it is given.
TEST(FixedPoint, ScaleIsTheTruncatedQuotientSaturated) {
  std::mt19937_64 random(43);
  std::string first_wrong;
  for (int k = 0; k < 100000; ++k) {
    const auto value = [&random, k](int offset) {
      return static_cast<std::int32_t>(static_cast<std::int64_t>(random()) >> (32 + (k + offset) % 32));
    };
    const kiwi::control::FixedVector v = k == 0 ? kiwi::control::FixedVector{INT32_MIN, INT32_MAX, -1}
                                                : kiwi::control::FixedVector{value(0), value(5), value(11)};
    const std::int32_t num = k == 0 ? INT32_MIN : value(17);
    const std::int32_t magnitude = value(23) & INT32_MAX;
    const std::int32_t den = magnitude == 0 ? 1 : magnitude;
    const kiwi::control::FixedVector out = fixed::scale(v, num, den);
    for (std::size_t c = 0; c < 3; ++c) {
      if (out[c] != fixed::saturate_to_int32(std::int64_t{v[c]} * num / den) && first_wrong.empty()) {
        first_wrong = std::to_string(v[c]) + "*" + std::to_string(num) + "/" + std::to_string(den);
      }
    }
  }
  STRCMP_EQUAL("", first_wrong.c_str());
}

// Beyond int32 the norm saturates, not wraps.
TEST(FixedPoint, NormBeyondInt32Saturates) {
  LONGS_EQUAL(INT32_MAX, fixed::norm3({INT32_MIN, INT32_MIN, INT32_MIN}));
  LONGS_EQUAL(INT32_MAX, fixed::norm3({INT32_MAX, INT32_MAX, 0}));
}

// The shaper's comparisons without the root agree with norm3 itself: at n,
// either side of it, and at the end of the range where the norm fits int32.
TEST(FixedPoint, NormComparisonsWithoutTheRootAreThoseOfTheRoot) {
  std::mt19937_64 random(5);
  std::string first_wrong;
  for (int k = 0; k < 100000; ++k) {
    const int bits = 1 + k % 31;
    const auto component = [&random, bits]() {
      return static_cast<std::int32_t>(static_cast<std::int64_t>(random() >> 33U) >> (31 - bits)) -
             (std::int32_t{1} << (bits - 1));
    };
    constexpr std::int32_t kEnd = -(std::int32_t{1} << 30);  // |v| = 2^30·√3 still within int32
    const kiwi::control::FixedVector v =
        k == 0 ? kiwi::control::FixedVector{kEnd, kEnd, kEnd}
               : kiwi::control::FixedVector{component(), component(), component()};
    const std::int32_t norm = fixed::norm3(v);
    const std::uint64_t squared = fixed::norm3_squared(v);
    for (const std::int32_t n : {norm - 1, norm, norm + 1, 0, INT32_MAX}) {
      if ((fixed::root_at_least(squared, n) != (norm >= n) ||
           fixed::root_at_least(squared, std::int64_t{n} + 1) != (norm > n)) &&
          first_wrong.empty()) {
        first_wrong = std::to_string(v[0]) + "," + std::to_string(v[1]) + "," + std::to_string(v[2]) +
                      " against " + std::to_string(n);
      }
    }
  }
  STRCMP_EQUAL("", first_wrong.c_str());
}

// fitting_shift is the smallest right shift that brings the largest
// magnitude into int32, for magnitudes of every bit width.
TEST(FixedPoint, FittingShiftIsTheSmallestThatFits) {
  std::mt19937_64 random(23);
  std::string first_wrong;
  for (int k = 0; k < 20000; ++k) {
    const auto magnitude = static_cast<std::int64_t>(random() >> (1 + k % 63));
    const std::array<std::int64_t, 3> v{k % 2 == 0 ? magnitude : -magnitude, magnitude / 3, -(magnitude / 7)};
    const int shift = fixed::fitting_shift(v);
    const bool fits = (magnitude >> shift) <= INT32_MAX;
    const bool smallest = shift == 0 || (magnitude >> (shift - 1)) > INT32_MAX;
    if (!(fits && smallest) && first_wrong.empty()) {
      first_wrong = std::to_string(magnitude) + " shifted by " + std::to_string(shift);
    }
  }
  STRCMP_EQUAL("", first_wrong.c_str());
}

TEST(FixedPoint, GainsAreQuantisedToWithinAPartPerMillion) {
  // Measured worst case: 3.9e-7 of the row maximum (ethon-realistic, 20 kHz).
  const auto& g = kiwi::test::realistic_gains_20khz();
  const auto f = kiwi::control::make_fixed_gains(g.mimo, kiwi::test::realistic_parameters());
  CHECK(kiwi::control::worst_quantisation_error(g.mimo, f) < 1e-6);
}

// A gain set keeps the formats of the model it was designed from when it runs
// on another plant (kiwi-sim --gains on a hidden robot): a plant with a quarter
// of the resistance and four times the mass would move the current and force
// formats by two bits each if they were taken from it.
TEST(FixedPoint, FormatsComeFromTheDesignModelNotThePlant) {
  const auto& design = kiwi::test::realistic_parameters();
  const auto& g = kiwi::test::realistic_gains_20khz();
  auto plant = design;
  for (auto& motor : plant.motors) {
    motor.resistance_ohm /= 4.0;
  }
  plant.body.mass_kg *= 4.0;
  const auto from_design = kiwi::control::choose_fixed_format(g.mimo, design);
  const auto on_plant = kiwi::control::choose_fixed_format(g.mimo, plant);
  LONGS_EQUAL(from_design.current_bits, on_plant.current_bits);
  LONGS_EQUAL(from_design.force_bits, on_plant.force_bits);
  LONGS_EQUAL(from_design.speed_bits, on_plant.speed_bits);
  LONGS_EQUAL(from_design.twist_bits, on_plant.twist_bits);
}

// On the same inputs (the double controller drives the plant, the fixed-point
// one only listens), 0.3 s of a shaped step. The integer states are rounded to
// 2^−21 rad/s, 2^−25 A, 2^−28 rad, so each tick's voltage differs by ~1e-5 V;
// what could grow are the two running sums that have no feedback here, the
// shaped twist and the integrators. Both carry their rounding remainder
// (FixedScalar::apply_carrying): without that each tick added the same
// rounding, the shaped twist drifted 9e-5 m/s and the integrators 2.2e-4 rad
// in 6000 ticks, 0.033 V through the integral gain. Measured now: 1.0e-3 V,
// 1.9e-5 rad/s (left: the integer shaper's floor square root and truncating
// scale, ~4e-6 m/s in the twist reference, integrated).
TEST(FixedPoint, MatchesFloatOnTheSameInputs) {
  const auto& p = kiwi::test::realistic_parameters();
  const auto& g = kiwi::test::realistic_gains_20khz();
  const auto f = kiwi::control::make_fixed_gains(g.mimo, p);
  kiwi::control::DriveController<double> reference(g.mimo);
  kiwi::control::FixedPointDriveController integer(f);
  kiwi::control::PlantSimulator<double> plant(p, g.mimo.ts_s);
  const Eigen::Vector3d twist(0.5, 0.0, 2.0);
  reference.set_twist_command(twist);
  integer.set_twist_command(kiwi::control::to_fixed_twist(f.format, twist));
  double worst_voltage = 0.0;
  double worst_speed = 0.0;
  for (int k = 0; k < 6000; ++k) {
    const Eigen::Vector3d increment = plant.take_angle_increment_rad();
    const auto out = reference.step({increment, plant.measured_currents_a(), true, plant.bus_voltage_v()});
    const auto fixed_out = integer.step(kiwi::control::to_fixed_input(
        f.format, increment, plant.measured_currents_a(), true, plant.bus_voltage_v()));
    worst_voltage = std::max(
        worst_voltage,
        (kiwi::control::voltage_from_fixed(f.format, fixed_out) - out.voltage_v).cwiseAbs().maxCoeff());
    worst_speed = std::max(
        worst_speed, (kiwi::control::speed_from_fixed(f.format, fixed_out) - out.estimated_wheel_speed_rad_s)
                         .cwiseAbs()
                         .maxCoeff());
    plant.set_voltages(out.voltage_v);  // both see the double controller's plant
    plant.advance();
  }
  CHECK(worst_voltage < 0.01);  // V, against a 24 V bus
  CHECK(worst_speed < 1e-4);    // rad/s
}

// A raw step: the demand is far beyond the bus and the 24-bit voltage format;
// it is limited in 64 bits, so the direction is kept as in double (before, each
// wheel saturated on its own at ±128 V and the voltages differed by 0.78 V).
TEST(FixedPoint, MatchesFloatBeyondTheVoltageFormat) {
  const auto& p = kiwi::test::realistic_parameters();
  auto g = kiwi::test::realistic_gains_20khz();
  g.mimo.twist_accel_limit = 1e9;
  g.mimo.twist_jerk_limit = 1e12;
  const auto f = kiwi::control::make_fixed_gains(g.mimo, p);
  kiwi::control::DriveController<double> reference(g.mimo);
  kiwi::control::FixedPointDriveController integer(f);
  kiwi::control::PlantSimulator<double> plant(p, g.mimo.ts_s);
  const Eigen::Vector3d twist(0.5, 0.0, 2.0);
  reference.set_twist_command(twist);
  integer.set_twist_command(kiwi::control::to_fixed_twist(f.format, twist));
  double worst_voltage = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3d increment = plant.take_angle_increment_rad();
    const auto out = reference.step({increment, plant.measured_currents_a(), true, plant.bus_voltage_v()});
    const auto fixed_out = integer.step(kiwi::control::to_fixed_input(
        f.format, increment, plant.measured_currents_a(), true, plant.bus_voltage_v()));
    worst_voltage = std::max(
        worst_voltage,
        (kiwi::control::voltage_from_fixed(f.format, fixed_out) - out.voltage_v).cwiseAbs().maxCoeff());
    plant.set_voltages(out.voltage_v);
    plant.advance();
  }
  CHECK(worst_voltage < 1e-3);  // measured 3.7e-5 V
}

TEST(FixedPoint, ClosedLoopRmsErrorWithinOnePercentOfFloat) {
  const auto single =
      kiwi::test::run_closed_loop("step-combined", ControllerKind::mimo, ScalarKind::single_precision);
  const auto integer =
      kiwi::test::run_closed_loop("step-combined", ControllerKind::mimo, ScalarKind::fixed_point);
  DOUBLES_EQUAL(single.rms_twist_error, integer.rms_twist_error, 0.01 * single.rms_twist_error);
}

TEST(FixedPoint, NoLimitCycleAtStandstill) {
  const auto m = kiwi::test::run_closed_loop("standstill", ControllerKind::mimo, ScalarKind::fixed_point);
  CHECK(m.standstill_count_peak <= 1.0);
}

TEST(FixedPoint, RadiansPerCountConvertsEncoderCounts) {
  const auto& p = kiwi::test::realistic_parameters();
  const auto f = kiwi::control::make_fixed_gains(kiwi::test::realistic_gains_20khz().mimo, p);
  const double expected = 7.0 * 2.0 * 3.14159265358979323846 / p.encoder_counts_per_wheel_rev();
  DOUBLES_EQUAL(expected, kiwi::control::from_fixed(f.radians_per_count.apply(7), f.format.angle_bits), 1e-8);
}
