// Commissioning finds every injected wiring fault, and reports none that is not there.
// Eigen and the standard headers before CppUTest (its leak checker redefines new).
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "CppUTest/TestHarness.h"
#include "ident_fixture.hpp"
#include "kiwi/ident/commissioning.hpp"
#include "kiwi/ident/fit.hpp"

using namespace kiwi;

namespace {

// Only the commissioning phase: that is all the check reads. The pulses are
// the procedure's default (6 V, on the floor).
ident::Capture commissioning_capture(const ident::SimulatedRobot& robot) {
  auto phases = ident::procedure_excitations(ident_test::realistic(), ident::ProcedureSettings{});
  phases.resize(1);
  CHECK(phases[0].phase == ident::Phase::commissioning);
  return ident::simulate_procedure(robot, phases).capture;
}

// `base` is the user's parameter file.
ident::CommissioningReport commission(const model::Parameters& truth, const hil::WiringFaults& faults,
                                      const model::Parameters& base = ident_test::realistic()) {
  const ident::Capture capture = commissioning_capture({truth, hil::realistic_effects(3), faults});
  return ident::analyse_commissioning(capture, base, ident::ProcedureSettings{}.commissioning);
}

std::string all(const ident::CommissioningReport& report) {
  std::string text;
  for (const auto& f : report.findings) {
    text += f.message + "\n";
  }
  return text;
}

// Two robots the check never saw: seed 4 is the HIL tests' hidden set.
constexpr std::array<std::uint32_t, 2> kUnseenRobotSeeds{4U, 11U};

void check_finds_only(const hil::WiringFaults& faults, ident::WiringFault fault, std::size_t channel) {
  for (std::uint32_t seed : kUnseenRobotSeeds) {
    const auto report = commission(ident::perturbed_parameters(ident_test::realistic(), seed), faults);
    CHECK_TEXT(report.has(fault, channel), all(report).c_str());
    CHECK_EQUAL_TEXT(1U, report.findings.size(), all(report).c_str());
  }
}

}  // namespace

TEST_GROUP(Commissioning){};

TEST(Commissioning, ReportsNothingOnCorrectWiring) {
  for (std::uint32_t seed : {1U, 2U, kUnseenRobotSeeds[0], kUnseenRobotSeeds[1]}) {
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

// The capture of a run the drive stopped: cut `ticks` samples into channel c's
// first pulse, as the drive's open-circuit check (20 ms) cuts it, and the
// tick it stopped in, at 0 V, recorded after them (as over CAN).
ident::Capture cut_into_pulse(ident::Capture capture, std::size_t c, std::size_t ticks) {
  auto& samples = capture.samples;
  const auto first = std::find_if(samples.begin(), samples.end(), [c](const ident::CaptureSample& s) {
    return std::fabs(s.voltage_v[c]) > 3.0;
  });
  CHECK(first != samples.end());
  samples.erase(first + static_cast<std::ptrdiff_t>(ticks), samples.end());
  ident::CaptureSample stopped = samples.back();
  stopped.voltage_v = {0.0, 0.0, 0.0};
  samples.push_back(stopped);
  return capture;
}

TEST(Commissioning, FindsAnOpenLeadInAPulseTheDriveStopped) {
  for (std::size_t c = 0; c < 3; ++c) {
    hil::WiringFaults faults;
    faults.open_lead[c] = true;
    const ident::Capture capture = cut_into_pulse(
        commissioning_capture({ident_test::realistic(), hil::realistic_effects(3), faults}), c, 20);
    const auto report = ident::analyse_commissioning(capture, ident_test::realistic(),
                                                     ident::ProcedureSettings{}.commissioning);
    CHECK_TEXT(report.has(ident::WiringFault::open_lead, c), all(report).c_str());
    CHECK_EQUAL_TEXT(1U, report.findings.size(), all(report).c_str());
  }
}

// A connected motor's pulse cut short is no finding: the schedule is incomplete, and the check says so.
TEST(Commissioning, APulseCutShortOnAConnectedMotorIsRefusedNotBlamed) {
  const ident::Capture capture =
      cut_into_pulse(commissioning_capture({ident_test::realistic(), hil::realistic_effects(3), {}}), 2, 20);
  try {
    ident::analyse_commissioning(capture, ident_test::realistic(), ident::ProcedureSettings{}.commissioning);
    FAIL("an incomplete schedule was analysed");
  } catch (const ident::Refusal& refusal) {
    CHECK_TEXT(std::string(refusal.what()).find("channel 3 has no +U then -U pulse") != std::string::npos,
               refusal.what());
  }
}

// Two faults at once, on different channels: each found, on its channel, and nothing else.
TEST(Commissioning, FindsAReversedMotorAndADeadEncoderTogether) {
  hil::WiringFaults faults;
  faults.motor_reversed[0] = true;
  faults.dead_encoder[2] = true;
  for (std::uint32_t seed : kUnseenRobotSeeds) {
    const auto report = commission(ident::perturbed_parameters(ident_test::realistic(), seed), faults);
    CHECK_TEXT(report.has(ident::WiringFault::motor_reversed, 0), all(report).c_str());
    CHECK_TEXT(report.has(ident::WiringFault::dead_encoder, 2), all(report).c_str());
    CHECK_EQUAL_TEXT(2U, report.findings.size(), all(report).c_str());
  }
}

// What the back-EMF regression should find: the truth's counts, seen through
// the data sheet's k_e (the base file's), which scales them by k_e,sheet / k_e,true.
double counts_through_sheet_speed_constant(const model::Parameters& truth, std::size_t wheel) {
  return truth.encoder_counts_per_wheel_rev() *
         ident_test::realistic().motors[wheel].speed_constant_v_s_per_rad /
         truth.motors[wheel].speed_constant_v_s_per_rad;
}

void check_counts_within_their_interval(const model::Parameters& truth) {
  CHECK_EQUAL(6.0, ident::ProcedureSettings{}.commissioning.pulse_v);
  const auto report = commission(truth, {});
  CHECK_TEXT(report.wiring_ok(), all(report).c_str());
  for (std::size_t j = 0; j < 3; ++j) {
    const ident::CountsPerRevolution& counts = report.counts_per_wheel_rev[j];
    const double expected = counts_through_sheet_speed_constant(truth, j);
    const std::string what = "encoder " + std::to_string(j + 1) + ": " + std::to_string(counts.value) +
                             " ± " + std::to_string(counts.uncertainty) + ", expected " +
                             std::to_string(expected);
    CHECK_TEXT(counts.estimated, what.c_str());
    CHECK_TEXT(std::fabs(counts.value - expected) <= counts.uncertainty, what.c_str());
  }
}

model::Parameters with_counts_per_motor_rev(model::Parameters p, double counts) {
  p.electronics.encoder_counts_per_motor_rev = counts;
  return p;
}

model::Parameters with_speed_constant_factor(model::Parameters p, double factor) {
  for (auto& m : p.motors) {
    m.speed_constant_v_s_per_rad *= factor;
    m.torque_constant_nm_per_a = m.speed_constant_v_s_per_rad;
  }
  return p;
}

TEST(Commissioning, CountsPerWheelRevOnTheFloorAt6VLieWithinTheirIntervalOfTheTruth) {
  // The data sheet's k_e is the truth's: 15748 counts per wheel revolution.
  check_counts_within_their_interval(ident_test::realistic());
}

TEST(Commissioning, CountsPerWheelRevOfAPerturbedRobotAreTheTruthsScaledByItsSpeedConstantError) {
  // Seed 1: k_e 1.25, 0.76 and 1.28 times the data sheet's.
  check_counts_within_their_interval(ident::perturbed_parameters(ident_test::realistic(), 1));
}

TEST(Commissioning, FindsACountsPerMotorRevInTheBaseFileCountedX1InsteadOfX4) {
  const auto report =
      commission(ident_test::realistic(), {}, with_counts_per_motor_rev(ident_test::realistic(), 500));
  for (std::size_t j = 0; j < 3; ++j) {
    CHECK_TEXT(report.has(ident::WiringFault::counts_mismatch, j), all(report).c_str());
  }
  CHECK_EQUAL_TEXT(3U, report.findings.size(), all(report).c_str());
  STRCMP_CONTAINS("counts per wheel revolution, the parameter file 3937",
                  report.findings.at(0).message.c_str());
  STRCMP_CONTAINS("check encoder_counts_per_motor_rev (about ", report.findings.at(0).message.c_str());
}

TEST(Commissioning, FindsNoCountsMismatchWhenTheSpeedConstantIsOffByAsMuchAsTheDataSheetAllows) {
  // k_e 38 % below the data sheet's: the counts come out 1.61 times the file's, inside the ±40 % band.
  for (double factor : {0.62, 1.38}) {
    const auto report = commission(with_speed_constant_factor(ident_test::realistic(), factor), {});
    for (std::size_t j = 0; j < 3; ++j) {
      CHECK_TEXT(!report.has(ident::WiringFault::counts_mismatch, j), all(report).c_str());
    }
  }
}

// The capture with every pulse's voltage replaced by what p's voltage equation
// gives for the recorded current and counts, paired as capture.hpp says
// (sample m+1 holds tick m's counts and mean current). The wheel's speed is
// smooth, so a one-tick shift fits a realistic capture almost as well (it
// moves the counts by under 0.5 %, inside their interval); here it leaves each
// tick's encoder quantisation unexplained, and only the right pairing is exact.
ident::Capture obeying_the_voltage_equation_tick_by_tick(ident::Capture capture, const model::Parameters& p) {
  std::vector<ident::CaptureSample>& s = capture.samples;
  const double counts_per_rad = p.encoder_counts_per_wheel_rev() / (2.0 * std::numbers::pi);
  for (std::size_t m = 0; m + 1 < s.size(); ++m) {
    const double period_s = s[m].period_s;
    for (std::size_t c = 0; c < 3; ++c) {
      if (s[m].voltage_v[c] == 0.0) {
        continue;
      }
      const model::DriveBlock& motor = p.motors[c];
      const double current_a = s[m + 1].current_a[c];
      const double speed_rad_s = s[m + 1].encoder_increment[c] / counts_per_rad / period_s;
      s[m].voltage_v[c] = motor.resistance_ohm * current_a +
                          motor.inductance_h * (current_a - s[m].current_a[c]) / period_s +
                          motor.speed_constant_v_s_per_rad / p.gear_ratio * speed_rad_s;
    }
  }
  return capture;
}

TEST(Commissioning, CountsPerWheelRevPairEachTicksVoltageWithTheCountsAndCurrentOfThatTick) {
  const model::Parameters p = ident_test::realistic();
  // No noise: only the encoder's quantisation, which the one-tick shift cannot explain.
  const ident::Capture capture =
      obeying_the_voltage_equation_tick_by_tick(commissioning_capture({p, control::PlantEffects{}, {}}), p);
  const auto report = ident::analyse_commissioning(capture, p, ident::ProcedureSettings{}.commissioning);
  CHECK_TEXT(report.wiring_ok(), all(report).c_str());
  // Exact but for rounding (1e-15 of it); a tick's shift of counts, current or both is off by 3e-4 or more.
  const double tolerance = 1e-6 * p.encoder_counts_per_wheel_rev();
  for (std::size_t j = 0; j < 3; ++j) {
    const ident::CountsPerRevolution& counts = report.counts_per_wheel_rev[j];
    const std::string what = "encoder " + std::to_string(j + 1) + ": " + std::to_string(counts.value) +
                             " ± " + std::to_string(counts.uncertainty);
    DOUBLES_EQUAL_TEXT(p.encoder_counts_per_wheel_rev(), counts.value, tolerance, what.c_str());
    CHECK_TEXT(counts.uncertainty <= tolerance, what.c_str());
  }
}
