// kiwi-plant's misbehaviour options and what they do to the plant's sensors.
// Eigen and the standard headers before CppUTest (its leak checker redefines new).
#include <Eigen/Dense>
#include <array>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "CppUTest/TestHarness.h"
#include "drivetrain_plant.hpp"
#include "ident_fixture.hpp"
#include "misbehaviour.hpp"

using namespace kiwi;

namespace {

hil::SensorSample after_pulse(const hil::WiringFaults& faults, std::array<float, 3> duty) {
  hil::DrivetrainPlant plant(ident_test::realistic(), 1e-3, control::PlantEffects{}, faults);
  hil::ActuatorCommand command;
  command.mode = hal::BridgeMode::drive;
  command.duty = duty;
  for (int k = 0; k < 50; ++k) {
    plant.step(command);
  }
  return plant.sample();
}

}  // namespace

TEST_GROUP(Misbehaviour){};

TEST(Misbehaviour, ParsesTheOptions) {
  hil::Misbehaviour m;
  CHECK(hil::parse_misbehaviour_option("--reverse-motor", "3", m));
  CHECK(hil::parse_misbehaviour_option("--reverse-encoder", "1", m));
  CHECK(hil::parse_misbehaviour_option("--swap-motors", "1,2", m));
  CHECK(hil::parse_misbehaviour_option("--dead-encoder", "2", m));
  CHECK(hil::parse_misbehaviour_option("--open-lead", "1", m));
  CHECK(hil::parse_misbehaviour_option("--wheel-param", "2:R=2.2", m));
  CHECK_FALSE(hil::parse_misbehaviour_option("--rate-hz", "1000", m));
  CHECK(m.faults.motor_reversed[2]);
  CHECK(m.faults.encoder_reversed[0]);
  CHECK(m.faults.dead_encoder[1]);
  CHECK(m.faults.open_lead[0]);
  CHECK_EQUAL(1U, m.faults.motor_of_channel[0]);
  CHECK_EQUAL(0U, m.faults.motor_of_channel[1]);
  const auto p = hil::apply_overrides(ident_test::realistic(), m.overrides);
  DOUBLES_EQUAL(2.2, p.motors[1].resistance_ohm, 0.0);
  DOUBLES_EQUAL(1.7, p.motors[0].resistance_ohm, 0.0);
  STRCMP_EQUAL(
      "encoder 1 reversed, motor 1 open, motors 1 and 2 swapped, encoder 2 dead, motor 3 reversed, wheel 2 R "
      "= 2.200000",
      hil::describe(m).c_str());
}

TEST(Misbehaviour, RejectsBadValuesWithAReason) {
  hil::Misbehaviour m;
  CHECK_THROWS(std::invalid_argument, hil::parse_misbehaviour_option("--reverse-motor", "4", m));
  CHECK_THROWS(std::invalid_argument, hil::parse_misbehaviour_option("--swap-motors", "2,2", m));
  CHECK_THROWS(std::invalid_argument, hil::parse_misbehaviour_option("--wheel-param", "1:Q=3", m));
  CHECK_THROWS(std::invalid_argument, hil::parse_misbehaviour_option("--wheel-param", "1:R=-3", m));
}

TEST(Misbehaviour, WiredRightThePlantIsUnchanged) {
  const auto plain = after_pulse({}, {0.2F, -0.1F, 0.0F});
  hil::DrivetrainPlant reference(ident_test::realistic(), 1e-3, control::PlantEffects{});
  hil::ActuatorCommand command;
  command.mode = hal::BridgeMode::drive;
  command.duty = {0.2F, -0.1F, 0.0F};
  for (int k = 0; k < 50; ++k) {
    reference.step(command);
  }
  for (std::size_t w = 0; w < 3; ++w) {
    CHECK_EQUAL(reference.sample().encoder_counts[w], plain.encoder_counts[w]);
    DOUBLES_EQUAL(reference.sample().motor_current_a[w], plain.motor_current_a[w], 0.0);
  }
}

TEST(Misbehaviour, FaultsShowInTheSensors) {
  const auto plain = after_pulse({}, {0.2F, 0.0F, 0.0F});
  CHECK(static_cast<std::int16_t>(plain.encoder_counts[0]) > 5);

  hil::WiringFaults reversed_motor;
  reversed_motor.motor_reversed[0] = true;
  const auto r = after_pulse(reversed_motor, {0.2F, 0.0F, 0.0F});
  CHECK_EQUAL(static_cast<std::int16_t>(-static_cast<std::int16_t>(plain.encoder_counts[0])),
              static_cast<std::int16_t>(r.encoder_counts[0]));
  DOUBLES_EQUAL(plain.motor_current_a[0], r.motor_current_a[0], 1e-5);  // the sense sits in the bridge

  hil::WiringFaults reversed_encoder;
  reversed_encoder.encoder_reversed[0] = true;
  CHECK_EQUAL(static_cast<std::uint16_t>(-plain.encoder_counts[0]),
              after_pulse(reversed_encoder, {0.2F, 0.0F, 0.0F}).encoder_counts[0]);

  hil::WiringFaults dead;
  dead.dead_encoder[0] = true;
  CHECK_EQUAL(0U, after_pulse(dead, {0.2F, 0.0F, 0.0F}).encoder_counts[0]);

  hil::WiringFaults swapped;
  std::swap(swapped.motor_of_channel[0], swapped.motor_of_channel[1]);
  const auto s = after_pulse(swapped, {0.2F, 0.0F, 0.0F});
  CHECK_EQUAL(plain.encoder_counts[0], s.encoder_counts[1]);  // channel 1's bridge turns wheel 2
  DOUBLES_EQUAL(plain.motor_current_a[0], s.motor_current_a[0], 1e-5);

  hil::WiringFaults open;
  open.open_lead[0] = true;
  const auto o = after_pulse(open, {0.2F, 0.0F, 0.0F});
  DOUBLES_EQUAL(0.0, o.motor_current_a[0], 1e-6);
  CHECK_EQUAL(0U, o.encoder_counts[0]);
}
