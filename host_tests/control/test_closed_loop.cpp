// Closed-loop behaviour against the simulated plant (measured hardware effects:
// encoder quantisation, PWM quantisation, current-sense noise).
#include "control_test_support.hpp"
#include "eigen_checks.hpp"

using kiwi::control::ControllerKind;
using kiwi::control::Scenario;
using kiwi::test::run_closed_loop;

TEST_GROUP(ClosedLoop){};

TEST(ClosedLoop, MimoReachesTheCommandedTwist) {
  const auto m = run_closed_loop("step-combined", ControllerKind::mimo);
  CHECK(m.steady_state_error.cwiseAbs().maxCoeff() < 1e-3);
  CHECK(m.rise_time_twist_s > 0.0);
  CHECK(m.overshoot_pct < 10.0);
}

TEST(ClosedLoop, PerWheelPiReachesTheCommandedTwist) {
  const auto m = run_closed_loop("step-combined", ControllerKind::pi);
  CHECK(m.steady_state_error.cwiseAbs().maxCoeff() < 1e-3);
}

TEST(ClosedLoop, MimoKeepsTheTwistDirectionWherePiDoesNot) {
  const auto mimo = run_closed_loop("step-combined", ControllerKind::mimo);
  const auto pi = run_closed_loop("step-combined", ControllerKind::pi);
  CHECK(mimo.twist_direction_error_deg <= 5.0);
  CHECK(pi.twist_direction_error_deg >= 5.0 * mimo.twist_direction_error_deg);
}

TEST(ClosedLoop, DirectionIsKeptUnderSaturation) {
  const auto kept = run_closed_loop("step-saturating", ControllerKind::mimo);
  const auto clipped =
      run_closed_loop("step-saturating", ControllerKind::mimo, kiwi::control::ScalarKind::double_precision,
                      [](Scenario& sc) { sc.saturation = kiwi::control::SaturationMode::clip_each_wheel; });
  CHECK(kept.twist_direction_error_deg <= 2.0);
  CHECK(clipped.twist_direction_error_deg > 3.0 * kept.twist_direction_error_deg);
}

TEST(ClosedLoop, IntegratorsDoNotWindUpWhileSaturated) {
  const auto m = run_closed_loop("step-saturating", ControllerKind::mimo);
  const auto& g = kiwi::test::realistic_gains_20khz();
  CHECK(m.max_integrator_rad < g.mimo.integrator_limit_rad);
  CHECK(m.overshoot_pct < 5.0);
  CHECK(m.steady_state_error.cwiseAbs().maxCoeff() < 1e-3);
}

TEST(ClosedLoop, MismatchedMotorsLeaveNoSteadyStateError) {
  const auto mimo = run_closed_loop("mismatch", ControllerKind::mimo);
  const auto pi = run_closed_loop("mismatch", ControllerKind::pi);
  CHECK(mimo.steady_state_error.cwiseAbs().maxCoeff() < 1e-3);
  CHECK(pi.steady_state_error.cwiseAbs().maxCoeff() < 1e-3);
}

TEST(ClosedLoop, RotatingFrameFeedforwardRemovesTheUnwantedDrift) {
  const auto with = run_closed_loop("rotating-frame", ControllerKind::mimo);
  const auto without =
      run_closed_loop("rotating-frame", ControllerKind::mimo, kiwi::control::ScalarKind::double_precision,
                      [](Scenario& sc) { sc.rotating_frame_feedforward = false; });
  // The rotating-frame targets with the feedforward; without it the drift is several times larger.
  CHECK(with.peak_unwanted <= 0.01);
  CHECK(with.direction_error_deg <= 5.0);
  CHECK(without.peak_unwanted > 3.0 * with.peak_unwanted);
  CHECK(with.steady_state_error.cwiseAbs().maxCoeff() < 2e-3);
}

TEST(ClosedLoop, WorksWithoutCurrentSensing) {
  const auto m =
      run_closed_loop("step-combined", ControllerKind::mimo, kiwi::control::ScalarKind::double_precision,
                      [](Scenario& sc) { sc.currents_valid = false; });
  CHECK(m.steady_state_error.cwiseAbs().maxCoeff() < 1e-3);
  CHECK(m.twist_direction_error_deg <= 10.0);
}

// The observer works on increments and a bounded angle error, never on
// absolute angles, so float keeps its accuracy at top speed. Both windows are
// at top speed (the first 1 s after the twist settled, see
// Scenario::estimate_after_settling): the remaining error is the observer's
// bias from unmodelled friction and current offset, the same in double.
TEST(ClosedLoop, FloatObserverDoesNotDegradeOverALongerRun) {
  // The hour-long run is a benchmark (kiwi-sim --scenario long-run, float and
  // double figures in docs/control.md); here 25 s, ~11 s of them at top speed.
  const auto single =
      run_closed_loop("long-run", ControllerKind::mimo, kiwi::control::ScalarKind::single_precision,
                      [](Scenario& sc) { sc.t_end_s = 25.0; });
  CHECK(single.speed_estimate_start_s > 0.0);
  CHECK(single.speed_estimate_start_s < 20.0);
  // 5 %: the windows scatter by ~0.2 % once the current-sense offset is learnt;
  // without that calibration the standing wheel 2 started a current dither at
  // ~15 s that added 2-3 %, in double too (docs/control.md, long run).
  CHECK(single.speed_estimate_rms_end <= 1.05 * single.speed_estimate_rms_start);
  CHECK(single.steady_state_error.cwiseAbs().maxCoeff() < 1e-3);
}
