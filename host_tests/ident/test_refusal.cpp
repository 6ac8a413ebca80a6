// The fit refuses doubtful data with a reason, rather than return an estimate.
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
#include "kiwi/ident/fit.hpp"
#include "kiwi/ident/validation.hpp"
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
