// Commissioning finds every injected wiring fault, and reports none that is not there.
// Eigen and the standard headers before CppUTest (its leak checker redefines new).
#include <Eigen/Dense>
#include <array>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "CppUTest/TestHarness.h"
#include "ident_fixture.hpp"
#include "kiwi/ident/commissioning.hpp"

using namespace kiwi;

namespace {

// Only the commissioning phase: that is all the check reads.
ident::CommissioningReport commission(const model::Parameters& truth, const hil::WiringFaults& faults) {
  ident::SimulatedRobot robot{truth, hil::realistic_effects(3), faults};
  const ident::ProcedureSettings settings;
  auto phases = ident::procedure_excitations(ident_test::realistic(), settings);
  phases.resize(1);
  CHECK(phases[0].phase == ident::Phase::commissioning);
  const auto run = ident::simulate_procedure(robot, phases);
  return ident::analyse_commissioning(run.capture, ident_test::realistic(), settings.commissioning);
}

std::string all(const ident::CommissioningReport& report) {
  std::string text;
  for (const auto& f : report.findings) {
    text += f.message + "\n";
  }
  return text;
}

void check_finds_only(const hil::WiringFaults& faults, ident::WiringFault fault, std::size_t channel) {
  for (std::uint32_t seed : {11U}) {
    const auto report = commission(ident::perturbed_parameters(ident_test::realistic(), seed), faults);
    CHECK_TEXT(report.has(fault, channel), all(report).c_str());
    CHECK_EQUAL_TEXT(1U, report.findings.size(), all(report).c_str());
  }
}

}  // namespace

TEST_GROUP(Commissioning){};

TEST(Commissioning, ReportsNothingOnCorrectWiring) {
  for (std::uint32_t seed : {1U, 2U}) {
    const auto report = commission(ident::perturbed_parameters(ident_test::realistic(), seed), {});
    CHECK_TEXT(report.wiring_ok(), all(report).c_str());
  }
}

TEST(Commissioning, FindsAReversedMotorAndSaysHowToFixIt) {
  for (std::size_t c = 0; c < 3; ++c) {
    hil::WiringFaults faults;
    faults.motor_reversed[c] = true;
    check_finds_only(faults, ident::WiringFault::motor_reversed, c);
  }
  hil::WiringFaults faults;
  faults.motor_reversed[2] = true;
  const auto report = commission(ident_test::realistic(), faults);
  STRCMP_EQUAL(
      "motor 3 runs backwards: swap its leads or set `motor_3_polarity = -1` "
      "(`kiwidrive params set motor_3_polarity -1`, then `kiwidrive params save`)",
      report.findings.at(0).message.c_str());
}

TEST(Commissioning, FindsAReversedEncoder) {
  for (std::size_t c = 0; c < 3; ++c) {
    hil::WiringFaults faults;
    faults.encoder_reversed[c] = true;
    check_finds_only(faults, ident::WiringFault::encoder_reversed, c);
  }
}

TEST(Commissioning, FindsTwoSwappedMotors) {
  for (const auto& [a, b] : {std::pair<std::size_t, std::size_t>{0, 1}, {0, 2}, {1, 2}}) {
    hil::WiringFaults faults;
    std::swap(faults.motor_of_channel[a], faults.motor_of_channel[b]);
    check_finds_only(faults, ident::WiringFault::swapped_motors, a);
  }
}

TEST(Commissioning, FindsADeadEncoder) {
  for (std::size_t c = 0; c < 3; ++c) {
    hil::WiringFaults faults;
    faults.dead_encoder[c] = true;
    check_finds_only(faults, ident::WiringFault::dead_encoder, c);
  }
}

TEST(Commissioning, FindsAnOpenLead) {
  for (std::size_t c = 0; c < 3; ++c) {
    hil::WiringFaults faults;
    faults.open_lead[c] = true;
    check_finds_only(faults, ident::WiringFault::open_lead, c);
  }
}
