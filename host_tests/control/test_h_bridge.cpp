// The H-bridge model (kiwi/control/h_bridge.hpp) in front of the plant: what a
// coasting (open) bridge does with a spinning motor, below and above the bus
// voltage, against a braked (shorted) one.
#include <Eigen/Core>
#include <array>
#include <cmath>

#include "control_test_support.hpp"
#include "eigen_checks.hpp"
#include "kiwi/control/h_bridge.hpp"
#include "kiwi/control/plant_simulator.hpp"

using kiwi::control::PlantEffects;
using kiwi::control::PlantSimulator;

namespace {

constexpr double kPeriodS = 50e-6;
constexpr int kTicksPerSecond = 20'000;
constexpr std::array<bool, 3> kConducting{false, false, false};
constexpr std::array<bool, 3> kOpen{true, true, true};

PlantEffects exact_plant() {
  PlantEffects effects;
  effects.encoder_quantisation = false;
  return effects;
}

template <typename Scalar>
void hold_bridges(PlantSimulator<Scalar>& plant, const typename PlantSimulator<Scalar>::Vector& duty,
                  const std::array<bool, 3>& open, int ticks) {
  for (int k = 0; k < ticks; ++k) {
    kiwi::control::set_bridges(plant, duty, open);
    plant.advance();
  }
}

// Spins the wheels up at half duty for 0.2 s, then opens the bridges for
// 0.1 s (hundreds of electrical time constants): the largest current left
// over the next 0.1 s, relative to the current while driving.
template <typename Scalar>
double coasting_current_fraction() {
  using Vector = typename PlantSimulator<Scalar>::Vector;
  PlantSimulator<Scalar> plant(kiwi::test::realistic_parameters(), kPeriodS, exact_plant());
  const Vector half(Scalar(0.5), Scalar(-0.5), Scalar(0.25));
  hold_bridges(plant, half, kConducting, kTicksPerSecond / 5);
  const double driving_a = static_cast<double>(plant.current_a().cwiseAbs().maxCoeff());
  hold_bridges(plant, Vector(Vector::Zero()), kOpen, kTicksPerSecond / 10);
  double largest_a = 0.0;
  for (int k = 0; k < kTicksPerSecond / 10; ++k) {
    hold_bridges(plant, Vector(Vector::Zero()), kOpen, 1);
    largest_a = std::fmax(largest_a, static_cast<double>(plant.current_a().cwiseAbs().maxCoeff()));
    // Below the bus voltage: the diodes never conduct.
    CHECK(static_cast<double>(
              (plant.back_emf_v_per_rad_s().cwiseProduct(plant.wheel_speed_rad_s())).cwiseAbs().maxCoeff()) <
          static_cast<double>(plant.bus_voltage_v()));
  }
  CHECK(driving_a > 0.1);
  return largest_a / driving_a;
}

}  // namespace

TEST_GROUP(HBridge){};

TEST(HBridge, CoastingMotorBelowTheBusVoltageCarriesNoCurrent) {
  DOUBLES_EQUAL(0.0, coasting_current_fraction<double>(), 1e-4);
}

// The emulated closed loop runs the plant in float.
TEST(HBridge, CoastingMotorCarriesNoCurrentInFloatToo) {
  DOUBLES_EQUAL(0.0, coasting_current_fraction<float>(), 1e-3);
}

TEST(HBridge, CoastingWheelsRollOnWhereBrakedOnesSlowDown) {
  PlantSimulator<double> coasting(kiwi::test::realistic_parameters(), kPeriodS, exact_plant());
  PlantSimulator<double> braked(kiwi::test::realistic_parameters(), kPeriodS, exact_plant());
  const Eigen::Vector3d half(0.5, -0.5, 0.25);
  hold_bridges(coasting, half, kConducting, kTicksPerSecond / 5);
  hold_bridges(braked, half, kConducting, kTicksPerSecond / 5);
  const double speed_rad_s = coasting.wheel_speed_rad_s().cwiseAbs().maxCoeff();
  hold_bridges(coasting, Eigen::Vector3d(Eigen::Vector3d::Zero()), kOpen, kTicksPerSecond / 2);
  hold_bridges(braked, Eigen::Vector3d(Eigen::Vector3d::Zero()), kConducting, kTicksPerSecond / 2);
  // Open bridges: only the drivetrain's damping slows the wheels (about 1 % in 0.5 s).
  CHECK(coasting.wheel_speed_rad_s().cwiseAbs().maxCoeff() > 0.95 * speed_rad_s);
  // Shorted motors: the back-EMF drives a current that brakes them (about 28 %).
  CHECK(braked.wheel_speed_rad_s().cwiseAbs().maxCoeff() < 0.8 * speed_rad_s);
  CHECK(braked.current_a().cwiseAbs().maxCoeff() > 0.1);
}

TEST(HBridge, CoastingMotorAboveTheBusVoltageIsClampedByTheDiodes) {
  PlantEffects effects = exact_plant();
  effects.disturbance = true;
  PlantSimulator<double> plant(kiwi::test::realistic_parameters(), kPeriodS, effects);
  // An external torque drives wheel 1 past the speed whose back-EMF is the bus voltage.
  plant.set_disturbance_torque(Eigen::Vector3d(2.0, 0.0, 0.0));
  const double back_emf_v_per_rad_s = plant.back_emf_v_per_rad_s()(0);
  int ticks = 0;
  while (back_emf_v_per_rad_s * plant.wheel_speed_rad_s()(0) < 1.1 * plant.bus_voltage_v() &&
         ticks < 10 * kTicksPerSecond) {
    hold_bridges(plant, Eigen::Vector3d(Eigen::Vector3d::Zero()), kOpen, 1);
    ++ticks;
  }
  CHECK(ticks < 10 * kTicksPerSecond);
  // The diodes hold the terminals at the bus voltage; the motor feeds back
  // (V_bus - e) / R, against the motion.
  DOUBLES_EQUAL(plant.bus_voltage_v(), plant.applied_voltage_v()(0), 1e-12);
  const auto& motor = kiwi::test::realistic_parameters().motors[0];
  const double expected_a =
      (plant.bus_voltage_v() - back_emf_v_per_rad_s * plant.wheel_speed_rad_s()(0)) / motor.resistance_ohm;
  CHECK(expected_a < 0.0);
  DOUBLES_EQUAL(expected_a, plant.current_a()(0), 0.05 * std::fabs(expected_a));
  // The other wheels turn with the body, below the bus voltage: next to no current.
  CHECK(std::fabs(plant.current_a()(1)) < 0.01 * std::fabs(expected_a));
  CHECK(std::fabs(plant.current_a()(2)) < 0.01 * std::fabs(expected_a));
}
