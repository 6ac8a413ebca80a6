// The fit refuses doubtful data with a reason, rather than return an estimate.
// Eigen and the standard headers before CppUTest (its leak checker redefines new).
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "CppUTest/TestHarness.h"
#include "ident_fixture.hpp"
#include "kiwi/ident/fit.hpp"
#include "kiwi/ident/report.hpp"
#include "kiwi/ident/validation.hpp"
#include "kiwi/model/parameter_file.hpp"
#include "misbehaviour.hpp"

using namespace kiwi;

namespace {

const ident::Capture& good_capture() {
  IGNORE_ALL_LEAKS_IN_TEST();  // the capture is simulated once per process and kept
  static const ident::Capture capture = ident_test::run(ident_test::realistic(), {}, 0.15, 21).capture;
  return capture;
}

std::string refusal_of(const ident::Capture& capture) {
  try {
    ident::identify(capture, ident_test::realistic(), {});
  } catch (const ident::Refusal& refusal) {
    return refusal.what();
  }
  return "";
}

void check_refused_with(const ident::Capture& capture, const std::string& words) {
  const std::string reason = refusal_of(capture);
  CHECK_TEXT(reason.find(words) != std::string::npos, ("refusal: '" + reason + "'").c_str());
}

}  // namespace

TEST_GROUP(Refusal){};

TEST(Refusal, AcceptsTheGoodCapture) {
  STRCMP_EQUAL("", refusal_of(good_capture()).c_str());
}

TEST(Refusal, ExcitationTooSmall) {
  ident::Capture capture = good_capture();
  for (auto& s : capture.samples) {
    if (s.phase == ident::Phase::electrical) {
      s.voltage_v[1] *= 0.01;
    }
  }
  check_refused_with(capture, "electrical phase, motor 2: excitation too small");
}

TEST(Refusal, ExcitationSaturated) {
  ident::Capture capture = good_capture();
  std::size_t k = 0;
  for (auto& s : capture.samples) {
    if (s.phase == ident::Phase::blocks && ++k % 10 == 0) {
      s.voltage_v[2] = 24.0;
    }
  }
  check_refused_with(capture, "blocks phase, motor 3: excitation saturated");
}

TEST(Refusal, StalledWheel) {
  ident::Capture capture = good_capture();
  for (auto& s : capture.samples) {
    if (s.phase == ident::Phase::blocks) {
      s.encoder_increment[0] = 0;
    }
  }
  check_refused_with(capture, "blocks phase, wheel 1: turned faster than");
}

TEST(Refusal, NoQuietLeadIn) {
  ident::Capture capture;
  for (const auto& s : good_capture().samples) {
    if (s.phase != ident::Phase::blocks || s.voltage_v[0] != 0.0 || capture.has_phase(ident::Phase::blocks)) {
      capture.samples.push_back(s);
    }
  }
  check_refused_with(capture, "blocks phase: starts with");
}

TEST(Refusal, MissingPhase) {
  ident::Capture capture;
  for (const auto& s : good_capture().samples) {
    if (s.phase != ident::Phase::floor) {
      capture.samples.push_back(s);
    }
  }
  check_refused_with(capture, "the capture has no floor phase");
}

TEST(Refusal, AnElectricalCaptureAloneNamesTheFitThatTakesIt) {
  ident::Capture capture;
  for (const auto& s : good_capture().samples) {
    if (s.phase == ident::Phase::electrical) {
      capture.samples.push_back(s);
    }
  }
  check_refused_with(capture, "the capture has no blocks phase");
  check_refused_with(capture, "kiwi-ident fit --electrical-only");
}

TEST(Refusal, TheElectricalFitNeedsTheElectricalPhase) {
  ident::Capture capture;
  for (const auto& s : good_capture().samples) {
    if (s.phase == ident::Phase::blocks) {
      capture.samples.push_back(s);
    }
  }
  try {
    ident::identify_electrical(capture, ident_test::realistic(), {});
    FAIL("an electrical fit without the electrical phase");
  } catch (const ident::Refusal& refusal) {
    STRCMP_CONTAINS("the capture has no electrical phase", refusal.what());
  }
}

// A dusty floor under wheel 1: its grip (μ) limits the floor's push, and the
// floor phase's accelerations spin it against the floor. Wheel 1 is its own
// drive block (Θ_Σ, B_Σ identified lifted), only its contact is weak.
TEST(Refusal, SlippingWheel) {
  hil::Misbehaviour dusty;
  CHECK(hil::parse_misbehaviour_option("--wheel-grip", "1:0.03", dusty));
  ident::SimulatedRobot robot = ident_test::robot(ident_test::realistic(), 0.15, 21);
  robot.effects = hil::with_grip(robot.effects, dusty, robot.truth);
  ident::ProcedureSettings settings;
  settings.seed = 21;
  const ident::Capture capture = ident_test::with_floor_of(good_capture(), robot, settings);
  check_refused_with(capture, "floor phase, wheel 1: ");
  check_refused_with(capture, "the wheel slipped");
}

// A robot that may not turn (a tethered cable, a narrow bench): the planner
// scales the turns of the floor motion down to its heading limit, so the
// floor phase has translations only and no yaw acceleration to weigh J_z.
TEST(Refusal, FloorWithoutTurnsIsNotIdentifiable) {
  ident::ProcedureSettings settings;
  settings.seed = 21;
  settings.limits.max_heading_rad = 0.002;
  const ident::Capture capture = ident_test::with_floor_of(
      good_capture(), ident_test::robot(ident_test::realistic(), 0.15, 21), settings);
  check_refused_with(capture, "floor body: not identifiable from this capture");
  check_refused_with(capture, "condition number");
}

TEST(Refusal, HeldOutFitShowsAWrongModel) {
  ident::Identification id = ident::identify(good_capture(), ident_test::realistic(), {});
  const double right =
      ident::validate(good_capture(), ident::Phase::validation, id.model).worst_fit_percent();
  CHECK(right >= 90.0);
  id.model.parameters.body.mass_kg *= 2.5;
  for (auto& m : id.model.parameters.motors) {
    m.speed_constant_v_s_per_rad *= 0.6;
  }
  CHECK(ident::validate(good_capture(), ident::Phase::validation, id.model).worst_fit_percent() < 90.0);
}

TEST(Refusal, NrmseIsMatlabCompareFit) {
  DOUBLES_EQUAL(100.0, ident::nrmse_fit_percent({1.0, 2.0, 3.0}, {1.0, 2.0, 3.0}), 1e-12);
  DOUBLES_EQUAL(0.0, ident::nrmse_fit_percent({1.0, 2.0, 3.0}, {2.0, 2.0, 2.0}), 1e-12);
  // ‖y − ŷ‖ = 1, ‖y − ȳ‖ = √2: 100 (1 − 1/√2)
  DOUBLES_EQUAL(100.0 * (1.0 - 1.0 / std::sqrt(2.0)),
                ident::nrmse_fit_percent({1.0, 2.0, 3.0}, {1.0, 3.0, 3.0}), 1e-12);
}

namespace {

// What `fit --electrical-only` writes for an electrical phase at `period_s`.
std::string electrical_file(double period_s, const model::Parameters& parameters) {
  ident::Identification id;
  id.electrical_only = true;
  id.electrical_period_s = period_s;
  for (std::size_t w = 0; w < 3; ++w) {
    id.motors[w].resistance_ohm = {parameters.motors[w].resistance_ohm, 0.01};
    id.motors[w].inductance_h = {parameters.motors[w].inductance_h, 1e-6};
    id.motors[w].speed_constant_v_s_per_rad = {parameters.motors[w].speed_constant_v_s_per_rad, 1e-4};
  }
  id.model.parameters = parameters;
  return ident::format_identified_parameters(id, "capture.csv");
}

std::string electrical_refusal(const std::string& text) {
  std::istringstream file(text);
  try {
    ident::parse_electrical_constants(file, "electrical.csv", ident_test::realistic());
  } catch (const model::ParameterError& error) {
    return error.what();
  }
  return "";
}

}  // namespace

TEST(Refusal, TakesTheElectricalFileOfThePwmRate) {
  STRCMP_EQUAL("", electrical_refusal(electrical_file(50e-6, ident_test::realistic())).c_str());
}

// At a 1 kHz tick L stays the base file's: such a file has no L to give.
TEST(Refusal, AnElectricalFileWithoutLNamesItsLineAndThePwmRate) {
  const std::string text = electrical_file(1e-3, ident_test::realistic());
  const std::size_t at = text.find("# not identified,L_1,");
  CHECK(at != std::string::npos);
  const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n');
  const std::string reason = electrical_refusal(text);
  STRCMP_CONTAINS(("electrical.csv:" + std::to_string(line) + ":").c_str(), reason.c_str());
  STRCMP_CONTAINS("L_1 is not identified", reason.c_str());
  STRCMP_CONTAINS("--tick-us 50", reason.c_str());
}

TEST(Refusal, AnElectricalFileOfAnotherGearIsNotTaken) {
  model::Parameters other = ident_test::realistic();
  other.gear_ratio *= 2.0;
  STRCMP_CONTAINS("gear ratio", electrical_refusal(electrical_file(50e-6, other)).c_str());
}

TEST(Refusal, AParameterFileIsNotAnElectricalFile) {
  STRCMP_CONTAINS("not a file written by kiwi-ident fit --electrical-only",
                  electrical_refusal(model::format_parameters(ident_test::realistic())).c_str());
}

// The identifiability rule itself, on regressors made to break it: two
// columns that move together (viscous and Coulomb friction of a wheel that
// never changes speed), and a column that is only noise.
TEST(Refusal, CollinearRegressorIsRefusedWithItsConditionNumber) {
  Eigen::MatrixXd regressor(200, 2);
  Eigen::VectorXd torque_nm(200);
  for (Eigen::Index k = 0; k < 200; ++k) {
    const double speed_rad_s = 10.0 + 1e-6 * static_cast<double>(k % 7);
    regressor(k, 0) = speed_rad_s;
    regressor(k, 1) = 1.0;  // sign(speed)
    torque_nm(k) = 0.01 * speed_rad_s + 0.05;
  }
  const ident::LeastSquaresResult fit = ident::least_squares(regressor, torque_nm);
  CHECK(fit.condition_number > ident::FitSettings{}.max_condition_number);
  try {
    ident::require_identifiable(fit, "blocks wheel 2", {});
    FAIL("a collinear regressor was taken");
  } catch (const ident::Refusal& refusal) {
    const std::string reason = refusal.what();
    CHECK_TEXT(reason.rfind(
                   "blocks wheel 2: not identifiable from this capture: the regressor's condition number is ",
                   0) == 0,
               reason.c_str());
    CHECK_TEXT(reason.find("(limit 1e+04)") != std::string::npos, reason.c_str());
  }
}

TEST(Refusal, EstimateOfNoiseIsRefusedWithItsStandardError) {
  Eigen::MatrixXd regressor(200, 2);
  Eigen::VectorXd target(200);
  std::uint32_t state = 12345U;
  for (Eigen::Index k = 0; k < 200; ++k) {
    state = state * 1664525U + 1013904223U;
    const double noise = static_cast<double>(state >> 8) / 16777216.0 - 0.5;
    regressor(k, 0) = std::sin(0.1 * static_cast<double>(k));
    regressor(k, 1) = std::cos(0.37 * static_cast<double>(k));
    target(k) = 2.0 * regressor(k, 0) + 0.001 * regressor(k, 1) + 0.1 * noise;
  }
  const ident::LeastSquaresResult fit = ident::least_squares(regressor, target);
  CHECK(fit.condition_number <= ident::FitSettings{}.max_condition_number);
  try {
    ident::require_identifiable(fit, "electrical motor 1", {});
    FAIL("an estimate lost in the noise was taken");
  } catch (const ident::Refusal& refusal) {
    const std::string reason = refusal.what();
    CHECK_TEXT(
        reason.find("electrical motor 1: not identifiable from this capture: estimate 2 of 2 has a standard "
                    "error of ") == 0,
        reason.c_str());
  }
  ident::require_identifiable(ident::least_squares(regressor.leftCols(1), target), "one column", {});
}
