// kiwi-plant's simulated drivetrain: steady states that follow from the
// motor equations, kinematics of pure rotation, sensor quantisation.
#include <Eigen/Core>
#include <cmath>

#include "drivetrain_plant.hpp"
#include "kiwi/model/builtin_parameters.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

namespace {

kiwi::hil::ActuatorCommand drive_with(float d1, float d2, float d3) {
  kiwi::hil::ActuatorCommand command;
  command.duty = {d1, d2, d3};
  command.mode = kiwi::hal::BridgeMode::drive;
  return command;
}

}  // namespace

TEST_GROUP(DrivetrainPlant) {
  kiwi::model::Parameters parameters = kiwi::model::ethon_paper_parameters();
  kiwi::hil::DrivetrainPlant plant{parameters, 0.001, kiwi::control::PlantEffects{}};  // the linear model

  void step_for(const kiwi::hil::ActuatorCommand& command, int steps) {
    for (int i = 0; i < steps; ++i) {
      plant.step(command);
    }
  }
};

TEST(DrivetrainPlant, SteadyStateSatisfiesBothMotorEquations) {
  step_for(drive_with(0.5F, -0.2F, 0.3F), 5000);
  const auto& motor = parameters.motors[0];
  const Eigen::Vector3d speed = plant.wheel_speed_rad_s();
  const Eigen::Vector3d current = plant.motor_current_a();
  const Eigen::Vector3d voltage = plant.motor_voltage_v();
  DOUBLES_EQUAL(12.0, voltage(0), 1e-9);
  for (int i = 0; i < 3; ++i) {
    // Electrical: u = R i + (k_e / n1) q̇.
    DOUBLES_EQUAL(voltage(i),
                  motor.resistance_ohm * current(i) +
                      motor.speed_constant_v_s_per_rad / parameters.gear_ratio * speed(i),
                  1e-3);
  }
  // Mechanical at rest of acceleration: k_t i = B q̇ + n1 M q̈ with q̈ = 0.
  for (int i = 0; i < 3; ++i) {
    DOUBLES_EQUAL(motor.torque_constant_nm_per_a * current(i),
                  motor.resultant_damping_nm_s_per_rad * speed(i), 1e-4);
  }
}

TEST(DrivetrainPlant, RealisticEffectsStillDriveTheWheels) {
  kiwi::hil::DrivetrainPlant realistic{parameters, 0.001, kiwi::hil::realistic_effects(3)};
  for (int i = 0; i < 2000; ++i) {
    realistic.step(drive_with(0.8F, -0.8F, 0.0F));
  }
  CHECK(realistic.wheel_speed_rad_s()(0) > 0.0);
  CHECK(realistic.wheel_speed_rad_s()(1) < 0.0);
  CHECK(realistic.bus_voltage_v() < parameters.electronics.bus_voltage_v);  // sag under load
  CHECK(realistic.peak_current_a() > 0.0);
}

TEST(DrivetrainPlant, EqualDutiesTurnTheRobotOnTheSpot) {
  step_for(drive_with(0.2F, 0.2F, 0.2F), 3000);
  const Eigen::Vector3d twist = plant.body_twist();
  DOUBLES_EQUAL(0.0, twist(0), 1e-9);
  DOUBLES_EQUAL(0.0, twist(1), 1e-9);
  CHECK(std::fabs(twist(2)) > 1e-3);
  DOUBLES_EQUAL(0.0, plant.pose().x_m, 1e-9);
  DOUBLES_EQUAL(0.0, plant.pose().y_m, 1e-9);
  DOUBLES_EQUAL(0.0, plant.pose().heading_rad - twist(2) * 3.0, 0.2 * std::fabs(twist(2)) * 3.0);
  DOUBLES_EQUAL(3.0, plant.time_s(), 1e-12);
}

TEST(DrivetrainPlant, EncoderCountsFollowTheWheelAngleAndWrap) {
  step_for(drive_with(1.0F, 1.0F, 1.0F), 2000);
  const auto first = plant.sample();
  step_for(drive_with(1.0F, 1.0F, 1.0F), 1000);
  const auto second = plant.sample();
  // Increment over 1 s at the (steady) wheel speed, in counts.
  const double counts_per_rad = parameters.encoder_counts_per_wheel_rev() / (2.0 * 3.14159265358979323846);
  const double expected = plant.wheel_speed_rad_s()(0) * 1.0 * counts_per_rad;
  const auto increment = static_cast<std::int16_t>(
      static_cast<std::uint16_t>(second.encoder_counts[0] - first.encoder_counts[0]));
  DOUBLES_EQUAL(expected, static_cast<double>(increment), 0.02 * std::fabs(expected) + 2.0);
  CHECK(std::fabs(expected) > 100.0);
}

TEST(DrivetrainPlant, CoastingDropsTheCurrentAndTheWheelsSlowDown) {
  step_for(drive_with(0.5F, 0.5F, 0.5F), 1000);
  const double speed_driven = plant.wheel_speed_rad_s()(0);
  kiwi::hil::ActuatorCommand coast;
  coast.mode = kiwi::hal::BridgeMode::coast;
  step_for(coast, 200);
  DOUBLES_EQUAL(0.0, plant.motor_current_a().norm(), 1e-3);
  CHECK(std::fabs(plant.wheel_speed_rad_s()(0)) < std::fabs(speed_driven));
  CHECK(plant.wheel_speed_rad_s()(0) * speed_driven > 0.0);  // still rolling the same way
}

TEST(DrivetrainPlant, CurrentSamplesCarryNoiseOfTheConfiguredSize) {
  kiwi::control::PlantEffects noisy;
  noisy.current_noise = true;
  kiwi::hil::DrivetrainPlant noisy_plant{parameters, 0.001, noisy};
  kiwi::hil::ActuatorCommand brake;
  brake.mode = kiwi::hal::BridgeMode::brake;
  double sum_squares = 0.0;
  for (int i = 0; i < 2000; ++i) {
    noisy_plant.step(brake);
    const auto sample = noisy_plant.sample();
    sum_squares +=
        static_cast<double>(sample.motor_current_a[0]) * static_cast<double>(sample.motor_current_a[0]);
  }
  DOUBLES_EQUAL(parameters.electronics.current_noise_a, std::sqrt(sum_squares / 2000.0), 0.003);
}

// A 1 ms tick spans several PWM periods: the drive reports the tick's mean
// current, on the floor from the start as after a lift (the rise after a
// step from rest is part of the first tick's mean, about τ/T below its end).
TEST(DrivetrainPlant, TheCurrentSenseIsTheTicksMeanFromTheStart) {
  for (bool lifted : {false, true}) {
    kiwi::hil::DrivetrainPlant fresh{parameters, 0.001, kiwi::control::PlantEffects{}};
    fresh.set_lifted(lifted);
    fresh.step(drive_with(0.5F, 0.5F, 0.5F));
    const double end_of_tick_a = fresh.motor_current_a()(0);
    const double sensed_a = static_cast<double>(fresh.sample().motor_current_a[0]);
    CHECK(end_of_tick_a > 0.0);
    CHECK(sensed_a < 0.95 * end_of_tick_a);
  }
}
