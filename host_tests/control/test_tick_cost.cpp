// The wheel-symmetric form of the observer and feedback: which form runs, that
// it computes what the dense blocks compute, and its multiply-add count.
#include "control_test_support.hpp"
#include "eigen_checks.hpp"
#include "kiwi/control/drive_controller.hpp"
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
