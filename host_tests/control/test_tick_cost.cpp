// The wheel-symmetric form of the observer and feedback: which form runs, that
// it computes what the dense blocks compute, and its multiply-add count; in
// float and in the fixed-point controller's integers.
#include <cstdint>
#include <random>

#include "control_test_support.hpp"
#include "eigen_checks.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/fixed_point_design.hpp"
#include "kiwi/control/plant_simulator.hpp"

using kiwi::control::TickCost;

TEST_GROUP(TickCost){};

TEST(TickCost, CountsAreTheBlocksOfEachForm) {
  // Symmetric: 9 prediction, 6 correction and 3 feedback blocks of 4, the integrator's 3.
  LONGS_EQUAL(4, TickCost::symmetric_block);
  LONGS_EQUAL(9 * 4 + 6 * 4 + 3 * 4 + 3, TickCost::symmetric_observer_and_feedback);
  LONGS_EQUAL(75, TickCost::symmetric_observer_and_feedback);
  LONGS_EQUAL(9 * 4 + 3 * 4 + 3 * 4 + 3, TickCost::symmetric_prediction +
                                             TickCost::symmetric_correction_angles_only +
                                             TickCost::symmetric_feedback);
  LONGS_EQUAL(165, TickCost::observer_and_feedback);
  LONGS_EQUAL(189, TickCost::dense_observer_and_feedback);
  CHECK(TickCost::symmetric_observer_and_feedback <= 160);
}

TEST(TickCost, IdenticalMotorsRunTheWheelSymmetricForm) {
  const auto& g = kiwi::test::realistic_gains_20khz();
  CHECK(kiwi::control::DriveController<double>(g.mimo).wheel_symmetric());
  CHECK(kiwi::control::DriveController<float>(kiwi::control::cast_gains<float>(g).mimo).wheel_symmetric());
}

TEST(TickCost, DifferingMotorsRunTheDenseForm) {
  auto p = kiwi::test::realistic_parameters();
  p.motors[0].resistance_ohm *= 1.1;
  const auto g = kiwi::control::design_controller_gains(p, 1e-3);
  CHECK_FALSE(kiwi::control::DriveController<double>(g.mimo).wheel_symmetric());
}

TEST(TickCost, BothFormsComputeTheSameTick) {
  const auto& p = kiwi::test::realistic_parameters();
  const auto& g = kiwi::test::realistic_gains_20khz();
  kiwi::control::DriveController<double> symmetric(g.mimo);
  kiwi::control::DriveController<double> dense(g.mimo);
  dense.use_dense_blocks();
  kiwi::control::PlantSimulator<double> plant(p, g.mimo.ts_s);
  const Eigen::Vector3d twist(0.5, 0.0, 2.0);
  symmetric.set_twist_command(twist);
  dense.set_twist_command(twist);
  double worst_voltage = 0.0;
  double worst_speed = 0.0;
  for (int k = 0; k < 4000; ++k) {
    const Eigen::Vector3d increment = plant.take_angle_increment_rad();
    const bool valid = k % 3 != 0;
    const auto a = symmetric.step({increment, plant.measured_currents_a(), valid, plant.bus_voltage_v()});
    const auto b = dense.step({increment, plant.measured_currents_a(), valid, plant.bus_voltage_v()});
    worst_voltage = std::max(worst_voltage, (a.voltage_v - b.voltage_v).cwiseAbs().maxCoeff());
    worst_speed = std::max(
        worst_speed, (a.estimated_wheel_speed_rad_s - b.estimated_wheel_speed_rad_s).cwiseAbs().maxCoeff());
    plant.set_voltages(a.voltage_v);
    plant.advance();
  }
  // Only the rounding differs (and the design's off-structure roundoff, < 1e-9 relative).
  CHECK(worst_voltage < 1e-6);
  CHECK(worst_speed < 1e-6);
}

TEST(TickCost, IdenticalMotorsRunTheWheelSymmetricFormInFixedPointToo) {
  const auto& p = kiwi::test::realistic_parameters();
  const auto fixed = kiwi::control::make_fixed_gains(kiwi::test::realistic_gains_20khz().mimo, p);
  CHECK(kiwi::control::FixedPointDriveController(fixed).wheel_symmetric());
  auto differing = p;
  differing.motors[0].resistance_ohm *= 1.1;
  const auto g = kiwi::control::design_controller_gains(differing, 1e-3);
  CHECK_FALSE(kiwi::control::FixedPointDriveController(kiwi::control::make_fixed_gains(g.mimo, differing))
                  .wheel_symmetric());
}

// In integers the symmetric rows are the dense ones exactly, over the whole
// range of entries (|e| < 2^27) and inputs; one entry off the form, or one
// row's shift, and the matrix is not symmetric.
TEST(TickCost, FixedPointSymmetricRowsAreTheDenseRowsExactly) {
  std::mt19937 random(75);
  std::uniform_int_distribution<std::int32_t> entry(-(1 << 27) + 1, (1 << 27) - 1);
  std::uniform_int_distribution<std::int32_t> input(INT32_MIN, INT32_MAX);
  for (int trial = 0; trial < 2000; ++trial) {
    kiwi::control::fixed::FixedMatrix<6, 9> m;
    for (std::size_t i = 0; i < 6; i += 3) {
      m.shift[i] = m.shift[i + 1] = m.shift[i + 2] = static_cast<std::int8_t>(trial % 40 + i);
      for (std::size_t j = 0; j < 9; j += 3) {
        const std::int32_t a = entry(random);
        const std::int32_t b = trial % 7 == 0 ? -a : entry(random);
        for (std::size_t r = 0; r < 3; ++r) {
          for (std::size_t c = 0; c < 3; ++c) {
            m.entry[i + r][j + c] = r == c ? a : b;
          }
        }
      }
    }
    CHECK(m.wheel_symmetric());
    std::array<std::int32_t, 9> x{};
    for (auto& v : x) {
      v = trial % 5 == 0 ? INT32_MIN : input(random) >> (trial % 31);
    }
    std::array<std::int32_t, 6> dense{};
    std::array<std::int32_t, 6> symmetric{};
    m.apply_dense(x.data(), dense.data());
    m.apply_symmetric(x.data(), symmetric.data());
    CHECK(dense == symmetric);
    std::array<std::int64_t, 6> dense_wide{};
    std::array<std::int64_t, 6> symmetric_wide{};
    m.apply_wide(x.data(), dense_wide.data());
    m.apply_symmetric_wide(x.data(), symmetric_wide.data());
    CHECK(dense_wide == symmetric_wide);
    if (trial == 0) {
      auto off = m;
      off.entry[4][2] += 1;
      CHECK_FALSE(off.wheel_symmetric());
      auto shifted = m;
      shifted.shift[5] = static_cast<std::int8_t>(shifted.shift[5] + 1);
      CHECK_FALSE(shifted.wheel_symmetric());
    }
  }
}
