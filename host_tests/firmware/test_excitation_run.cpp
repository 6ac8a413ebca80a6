// Excitations the drive runs itself, on the simulated robot (simulated_robot.hpp)
// in open-loop voltage mode: what each waveform applies and the capture
// records, and the bounds: every current under over_current_a, any fault
// ends the run at once, the command timeout still applies, the robot stays
// within 0.5 m and 1 rad of its start.
#include <Eigen/Dense>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>

#include "gain_upload_over_can.hpp"
#include "simulated_robot.hpp"

namespace {

using kiwi::firmware::CaptureRecorder;
using kiwi::firmware::kQuietSamples;
using kiwi::test::MimoController;
using kiwi::test::ParameterIndex;
using Robot = kiwi::test::SimulatedRobot<MimoController>;
namespace protocol = kiwi::protocol;
namespace fault = kiwi::protocol::fault;
using Result = kiwi::firmware::ExcitationResult;
using Waveform = protocol::ExcitationWaveform;

protocol::CaptureRequest start(Waveform waveform, std::uint8_t target, float amplitude_v, float duration_ms,
                               std::uint8_t ticks_per_sample = 1) {
  protocol::CaptureRequest command;
  command.operation = static_cast<std::uint8_t>(protocol::CaptureOperation::excite);
  command.waveform = static_cast<std::uint8_t>(waveform);
  command.target = target;
  command.amplitude_v = amplitude_v;
  command.duration_ms = duration_ms;
  command.ticks_per_sample = ticks_per_sample;
  return command;
}

struct RunOutcome {
  int ticks = 0;
  double peak_current_a = 0.0;
  double max_distance_m = 0.0;
  double max_heading_rad = 0.0;
};

// Steps the robot while the run lasts, sending keep-alive voltage frames
// every 20 ms while `keep_alive`; at most max_ticks.
RunOutcome run_excitation(Robot& robot, int max_ticks, bool keep_alive = true) {
  RunOutcome outcome;
  auto& app = robot.h.app();
  for (int i = 0; i < max_ticks; ++i) {
    if (keep_alive && i % 20 == 0) {
      robot.h.voltages(Eigen::Vector3f::Zero());
    }
    robot.step();
    ++outcome.ticks;
    outcome.peak_current_a =
        std::fmax(outcome.peak_current_a, robot.plant.measured_currents_a().cwiseAbs().maxCoeff());
    const auto& pose = robot.true_pose();
    outcome.max_distance_m = std::fmax(outcome.max_distance_m, std::hypot(pose.x_m, pose.y_m));
    outcome.max_heading_rad = std::fmax(outcome.max_heading_rad, std::fabs(pose.heading_rad));
    if (app.capture().state() != CaptureRecorder::State::recording &&
        robot.h.app().excitation_result() != Result::running) {
      break;
    }
  }
  return outcome;
}

struct RollOut {
  double max_distance_m = 0.0;
  double final_speed_m_s = 0.0;
  int braked_ticks = 0;
};

// After a run: `ticks` more with the host's 0 V keep-alive frames.
RollOut roll_out_at_0_v(Robot& robot, int ticks) {
  RollOut roll_out;
  for (int i = 0; i < ticks; ++i) {
    if (i % 20 == 0) {
      robot.h.voltages(Eigen::Vector3f::Zero());
    }
    robot.step();
    roll_out.braked_ticks += robot.h.app().motion_braking() ? 1 : 0;
    const auto& pose = robot.true_pose();
    roll_out.max_distance_m = std::fmax(roll_out.max_distance_m, std::hypot(pose.x_m, pose.y_m));
  }
  roll_out.final_speed_m_s = robot.twist().head<2>().norm();
  return roll_out;
}

}  // namespace

TEST_GROUP(ExcitationRun) {
  Robot robot;

  void enable() {
    robot.h.enable(protocol::DriveMode::open_loop_voltage);
  }

  void deliver(const protocol::CaptureRequest& command) {
    robot.h.deliver(command);
    robot.h.app().poll_can();
  }

  [[nodiscard]] double voltage_v(std::size_t sample, std::size_t motor) {
    return robot.h.app().capture().sample(sample).voltage_mv[motor] * 1e-3;
  }
};

TEST(ExcitationRun, VoltageStepsOnOneMotorAreAppliedAndRecorded) {
  enable();
  deliver(start(Waveform::steps, 1, 4.0F, 500));
  const RunOutcome outcome = run_excitation(robot, 2000);
  LONGS_EQUAL(static_cast<int>(Result::done), static_cast<int>(robot.h.app().excitation_result()));
  const auto& capture = robot.h.app().capture();
  LONGS_EQUAL(500, capture.count());
  for (std::size_t k = 0; k < kQuietSamples; ++k) {
    DOUBLES_EQUAL(0.0, voltage_v(k, 1), 0.0);
  }
  // Eight levels of 60 samples after the lead-in: +4 V, then +2 V, -4 V, ...
  DOUBLES_EQUAL(4.0, voltage_v(kQuietSamples + 10, 1), 0.01);
  DOUBLES_EQUAL(2.0, voltage_v(kQuietSamples + 70, 1), 0.01);
  DOUBLES_EQUAL(-4.0, voltage_v(kQuietSamples + 130, 1), 0.01);
  DOUBLES_EQUAL(0.0, voltage_v(kQuietSamples + 10, 0), 0.0);  // the other motors rest
  DOUBLES_EQUAL(0.0, voltage_v(kQuietSamples + 10, 2), 0.0);
  // The current follows the step: positive while +4 V is on.
  CHECK(capture.sample(kQuietSamples + 50).current_ma[1] > 100);
  CHECK(outcome.peak_current_a < robot.h.app().parameters().value(ParameterIndex::over_current_a));
  // Once done: 0 V, and the drive still enabled.
  robot.step(2);
  DOUBLES_EQUAL(0.0, robot.h.app().tick().report().applied_voltage_v(1), 0.0);
  LONGS_EQUAL(0, robot.h.app().faults());
}

TEST(ExcitationRun, PrbsIsPlusOrMinusTheAmplitudeHeldTwoSamples) {
  enable();
  deliver(start(Waveform::prbs, 3, 1.5F, 300));
  run_excitation(robot, 1000);
  LONGS_EQUAL(static_cast<int>(Result::done), static_cast<int>(robot.h.app().excitation_result()));
  int changes = 0;
  for (std::size_t k = kQuietSamples; k < 300; ++k) {
    for (std::size_t m = 0; m < 3; ++m) {
      DOUBLES_EQUAL(1.5, std::fabs(voltage_v(k, m)), 0.01);
    }
    if ((k - kQuietSamples) % 2 == 1) {
      DOUBLES_EQUAL(voltage_v(k - 1, 0), voltage_v(k, 0), 0.0);
    } else if (k > kQuietSamples && voltage_v(k, 0) != voltage_v(k - 1, 0)) {
      ++changes;
    }
  }
  CHECK(changes > 30);  // a PRBS changes on about half its bits
}

TEST(ExcitationRun, AllThreeMotorsStepAThirdOfALevelApart) {
  enable();
  deliver(start(Waveform::steps, 3, 4.0F, 500));  // 480 active samples: levels of 60
  run_excitation(robot, 2000);
  LONGS_EQUAL(static_cast<int>(Result::done), static_cast<int>(robot.h.app().excitation_result()));
  DOUBLES_EQUAL(4.0, voltage_v(kQuietSamples + 10, 0), 0.01);
  DOUBLES_EQUAL(0.0, voltage_v(kQuietSamples + 10, 1), 0.0);  // its lead-in 20 samples longer
  DOUBLES_EQUAL(4.0, voltage_v(kQuietSamples + 30, 1), 0.01);
  DOUBLES_EQUAL(0.0, voltage_v(kQuietSamples + 30, 2), 0.0);
  DOUBLES_EQUAL(4.0, voltage_v(kQuietSamples + 50, 2), 0.01);
  DOUBLES_EQUAL(2.0, voltage_v(kQuietSamples + 65, 0), 0.01);
  DOUBLES_EQUAL(4.0, voltage_v(kQuietSamples + 65, 1), 0.01);
  DOUBLES_EQUAL(2.0, voltage_v(kQuietSamples + 85, 1), 0.01);
  // No two motors change their voltage in the same sample.
  for (std::size_t k = 1; k < 500; ++k) {
    int changing = 0;
    for (std::size_t m = 0; m < 3; ++m) {
      changing += voltage_v(k, m) != voltage_v(k - 1, m) ? 1 : 0;
    }
    CHECK(changing <= 1);
  }
}

TEST(ExcitationRun, AllThreeMotorsRunTheirOwnPartOfThePrbs) {
  enable();
  deliver(start(Waveform::prbs, 3, 1.5F, 300));
  run_excitation(robot, 1000);
  for (std::size_t m = 0; m < 3; ++m) {
    auto sequence = kiwi::firmware::kMotorPrbsStart[m];
    for (std::size_t k = kQuietSamples; k < 300; k += kiwi::firmware::kPrbsSamplesPerBit) {
      DOUBLES_EQUAL(sequence.next_bit() ? 1.5 : -1.5, voltage_v(k, m), 0.01);
    }
  }
  // About half of 280 samples alike between any two motors: independent sequences.
  for (const auto& [a, b] : {std::pair<std::size_t, std::size_t>{0, 1}, {0, 2}, {1, 2}}) {
    int same = 0;
    for (std::size_t k = kQuietSamples; k < 300; ++k) {
      same += voltage_v(k, a) == voltage_v(k, b) ? 1 : 0;
    }
    CHECK(same > 70 && same < 210);
  }
}

TEST(ExcitationRun, AChirpSweepsWithinTheAmplitude) {
  enable();
  deliver(start(Waveform::chirp, 0, 3.0F, 400));
  run_excitation(robot, 1000);
  LONGS_EQUAL(static_cast<int>(Result::done), static_cast<int>(robot.h.app().excitation_result()));
  double largest = 0.0;
  for (std::size_t k = kQuietSamples; k < 400; ++k) {
    largest = std::fmax(largest, std::fabs(voltage_v(k, 0)));
  }
  CHECK(largest <= 3.0 + 1e-3);
  CHECK(largest > 2.5);
}

TEST(ExcitationRun, CommissioningPulsesDriveEachMotorInTurnOnIdentsSchedule) {
  enable();
  deliver(start(Waveform::pulses, 0, 6.0F, 3620));
  const RunOutcome outcome = run_excitation(robot, 5000);
  LONGS_EQUAL(static_cast<int>(Result::done), static_cast<int>(robot.h.app().excitation_result()));
  LONGS_EQUAL(3620, robot.h.app().capture().count());
  // Per motor 1200 samples: +6 V for 250, rest 350, -6 V for 250, rest 350.
  for (std::size_t m = 0; m < 3; ++m) {
    const std::size_t begin = kQuietSamples + 1200 * m;
    DOUBLES_EQUAL(6.0, voltage_v(begin, m), 0.01);
    DOUBLES_EQUAL(6.0, voltage_v(begin + 249, m), 0.01);
    DOUBLES_EQUAL(0.0, voltage_v(begin + 250, m), 0.0);
    DOUBLES_EQUAL(-6.0, voltage_v(begin + 600, m), 0.01);
    DOUBLES_EQUAL(-6.0, voltage_v(begin + 849, m), 0.01);
    DOUBLES_EQUAL(0.0, voltage_v(begin + 850, m), 0.0);
    DOUBLES_EQUAL(0.0, voltage_v(begin + 100, (m + 1) % 3), 0.0);  // one motor at a time
  }
  CHECK(outcome.max_distance_m < 0.5);
  LONGS_EQUAL(0, robot.h.app().faults());
}

// Identification is for robots off their file: here every motor's R is 40 %
// and its k_e 35 % under the drive's (the HIL's robots are 20-40 % off). The
// run measures them, so the winding equation's residual does not stop it;
// outside a run the same voltage trips current_sense.
namespace {

// A robot whose every R is 40 % and every k_e 35 % under the drive's file.
kiwi::model::Parameters far_off_its_file() {
  kiwi::model::Parameters off_its_file = kiwi::test::robot();
  for (auto& motor : off_its_file.motors) {
    motor.resistance_ohm *= 0.6;
    motor.speed_constant_v_s_per_rad *= 0.65;
    motor.torque_constant_nm_per_a *= 0.65;
  }
  return off_its_file;
}

// All three motors at the same 6 V for up to a second (the robot turns in
// place): the faults latched by then.
std::uint16_t hold_six_volts(Robot& robot) {
  for (int i = 0; i < 1000 && robot.h.app().faults() == 0; ++i) {
    if (i % 20 == 0) {
      robot.h.voltages(Eigen::Vector3f::Constant(6.0F));
    }
    robot.step();
  }
  return robot.h.app().faults();
}

}  // namespace

TEST(ExcitationRun, ARobotFarOffItsFileRunsItsPulsesWithoutACurrentSenseTrip) {
  Robot far_off(far_off_its_file(), {});
  far_off.h.enable(protocol::DriveMode::open_loop_voltage);
  far_off.h.deliver(start(Waveform::pulses, 0, 6.0F, 3620));
  far_off.h.app().poll_can();
  run_excitation(far_off, 5000);
  LONGS_EQUAL(static_cast<int>(Result::done), static_cast<int>(far_off.h.app().excitation_result()));
  LONGS_EQUAL(0, far_off.h.app().faults());
  LONGS_EQUAL(fault::current_sense, hold_six_volts(far_off) & fault::current_sense);
}

// The step after identification: gains designed from the robot's own file,
// uploaded over CAN, bring its R and k_e to the current-sense check as well.
TEST(ExcitationRun, GainsUploadedFromTheRobotsOwnFileBringItsMotorConstantsToTheCheck) {
  const kiwi::model::Parameters own_file = far_off_its_file();
  Robot far_off(own_file, {});
  const auto designed =
      kiwi::control::cast_gains<float>(kiwi::control::design_controller_gains(own_file, kiwi::test::kTickS));
  const kiwi::firmware::GainPayload payload = kiwi::test::payload_of(designed, 1000);
  kiwi::test::upload_over_can(far_off.h, payload, kiwi::test::crc_of(payload));
  CHECK(far_off.h.app().gains().upload().has_stored());
  CHECK(far_off.h
            .parameter(protocol::ParameterOperation::write, ParameterIndex::gain_set,
                       kiwi::firmware::GainUpload::kSlot * 1000)
            .status == static_cast<std::uint8_t>(kiwi::firmware::ParameterStatus::ok));
  far_off.h.enable(protocol::DriveMode::open_loop_voltage);
  CHECK(far_off.h.app().gains().running_uploaded());
  LONGS_EQUAL(0, hold_six_volts(far_off));
}

TEST(ExcitationRun, AZeroMeanMotionComesBackNearItsStart) {
  enable();
  // Turning on the spot and back: 2 s, decimated to 5 ms a sample.
  deliver(start(Waveform::motion, 2, 3.0F, 2000, 5));
  const RunOutcome outcome = run_excitation(robot, 4000);
  LONGS_EQUAL(static_cast<int>(Result::done), static_cast<int>(robot.h.app().excitation_result()));
  LONGS_EQUAL(400, robot.h.app().capture().count());
  LONGS_EQUAL(5, robot.h.app().capture().ticks_per_sample());
  CHECK(outcome.max_heading_rad > 0.2);  // it did turn
  CHECK(outcome.max_heading_rad < 1.0);
  CHECK(outcome.max_distance_m < 0.5);
  robot.step(1000);  // coasting out
  DOUBLES_EQUAL(0.0, robot.true_pose().heading_rad, 0.35 * outcome.max_heading_rad);
}

TEST(ExcitationRun, ACurrentAboveTheLimitEndsTheRunAtThatTick) {
  robot.h.parameter(protocol::ParameterOperation::write, ParameterIndex::over_current_a, 1000);  // 1 A
  enable();
  deliver(start(Waveform::steps, 0, 6.0F, 1000));
  const RunOutcome outcome = run_excitation(robot, 2000);
  LONGS_EQUAL(static_cast<int>(Result::over_current), static_cast<int>(robot.h.app().excitation_result()));
  CHECK(outcome.ticks < 100);
  robot.step();
  DOUBLES_EQUAL(0.0, robot.h.app().tick().report().applied_voltage_v(0), 0.0);
  CHECK(robot.h.app().capture().state() == CaptureRecorder::State::complete);
  // The run stopped before the safety monitor's trip time ran out.
  LONGS_EQUAL(0, robot.h.app().faults() & fault::over_current);
}

TEST(ExcitationRun, AnyFaultEndsTheRunInItsTick) {
  enable();
  deliver(start(Waveform::steps, 2, 4.0F, 1000));
  run_excitation(robot, 100);
  robot.h.deliver(protocol::EmergencyStop{});
  robot.h.app().poll_can();  // the fault is latched
  robot.step();              // and its first tick ends the run
  LONGS_EQUAL(static_cast<int>(Result::fault), static_cast<int>(robot.h.app().excitation_result()));
  DOUBLES_EQUAL(0.0, robot.h.app().tick().report().applied_voltage_v(2), 0.0);
  CHECK(robot.h.app().capture().state() == CaptureRecorder::State::complete);
}

TEST(ExcitationRun, TheCommandTimeoutStillApplies) {
  enable();
  robot.h.voltages(Eigen::Vector3f::Zero());  // then the host falls silent
  deliver(start(Waveform::steps, 0, 2.0F, 1000));
  const RunOutcome outcome = run_excitation(robot, 2000, false);
  LONGS_EQUAL(static_cast<int>(Result::fault), static_cast<int>(robot.h.app().excitation_result()));
  CHECK((robot.h.app().faults() & fault::command_timeout) != 0);
  CHECK(outcome.ticks < 1000);
}

TEST(ExcitationRun, ACommandTimeoutDuringAFloorRunBrakesTheRobotToRest) {
  enable();
  deliver(start(Waveform::motion, 0, 12.0F, 3000, 10));
  run_excitation(robot, 800);          // under way
  run_excitation(robot, 6000, false);  // then the host falls silent
  LONGS_EQUAL(static_cast<int>(Result::fault), static_cast<int>(robot.h.app().excitation_result()));
  CHECK((robot.h.app().faults() & fault::command_timeout) != 0);
  const double speed_at_stop_m_s = robot.twist().head<2>().norm();
  const double distance_at_stop_m = std::hypot(robot.true_pose().x_m, robot.true_pose().y_m);
  robot.step(1000);
  const double rolled_m = std::hypot(robot.true_pose().x_m, robot.true_pose().y_m) - distance_at_stop_m;
  CHECK(speed_at_stop_m_s > 0.2);  // it was under way
  // Braked from 0.32 m/s it rolled 4 cm; at 0 V it rolled 1.13 m in 10 s.
  CHECK(rolled_m < 0.1);
  CHECK(robot.twist().head<2>().norm() < 0.011);  // the standstill speed: 0.2 rad/s at a 51 mm wheel
  CHECK(robot.h.app().state() == kiwi::firmware::DriveState::fault);
}

TEST(ExcitationRun, ARobotThatWouldWanderTooFarIsStoppedInsideTheBound) {
  enable();
  // Straight along ξ at 12 V for 3 s: out far beyond 0.5 m before coming back.
  deliver(start(Waveform::motion, 0, 12.0F, 3000, 10));
  const RunOutcome outcome = run_excitation(robot, 6000);
  LONGS_EQUAL(static_cast<int>(Result::excursion), static_cast<int>(robot.h.app().excitation_result()));
  CHECK(outcome.max_distance_m > 0.2);  // it went some way
  // At 0 V this robot rolls on for 1.2 m more: the drive brakes it, and the
  // bound holds until it is at rest.
  const RollOut roll_out = roll_out_at_0_v(robot, 3000);
  CHECK_TRUE(roll_out.max_distance_m < 0.5);
  CHECK_TRUE(roll_out.final_speed_m_s < 0.011);  // the standstill speed: 0.2 rad/s at a 51 mm wheel
}

TEST(ExcitationRun, ARunStartedWhileTheBrakeHoldsIsRefusedAndCounted) {
  enable();
  deliver(start(Waveform::motion, 0, 12.0F, 3000, 10));
  run_excitation(robot, 6000);
  robot.step();
  CHECK_TRUE(robot.h.app().motion_braking());
  deliver(start(Waveform::motion, 0, 6.0F, 1000, 10));
  LONGS_EQUAL(1, robot.h.app().bad_input().wrong_state);
  LONGS_EQUAL(static_cast<int>(Result::excursion), static_cast<int>(robot.h.app().excitation_result()));
}

TEST(ExcitationRun, AfterTheBrakeTheHostsVoltagesApplyAgain) {
  enable();
  deliver(start(Waveform::motion, 0, 12.0F, 3000, 10));
  run_excitation(robot, 6000);
  const RollOut roll_out = roll_out_at_0_v(robot, 3000);
  CHECK_TRUE(roll_out.braked_ticks > 50);
  CHECK_FALSE(robot.h.app().motion_braking());
  LONGS_EQUAL(0, robot.h.app().bad_input().wrong_state);
  robot.h.voltages(Eigen::Vector3f(1.0F, 0.0F, -1.0F));
  robot.step(2);
  DOUBLES_EQUAL(1.0, robot.h.app().tick().report().applied_voltage_v(0), 0.05);
  DOUBLES_EQUAL(-1.0, robot.h.app().tick().report().applied_voltage_v(2), 0.05);
}

TEST(ExcitationRun, LiftedWheelWaveformsAreNotBoundedByOdometry) {
  enable();
  // All motors alike turn the robot on the floor: 2.7 rad of heading by
  // odometry, which for the lifted wheels these waveforms are for is no pose.
  deliver(start(Waveform::steps, 3, 8.0F, 6000, 10));
  const RunOutcome outcome = run_excitation(robot, 7000);
  LONGS_EQUAL(static_cast<int>(Result::done), static_cast<int>(robot.h.app().excitation_result()));
  CHECK(outcome.max_heading_rad > 1.0);
}

TEST(ExcitationRun, TheHostCanAbortARun) {
  enable();
  deliver(start(Waveform::chirp, 3, 2.0F, 1000));
  run_excitation(robot, 50);
  protocol::CaptureRequest abort;
  abort.operation = static_cast<std::uint8_t>(protocol::CaptureOperation::abort);
  deliver(abort);
  robot.step();
  LONGS_EQUAL(static_cast<int>(Result::stopped_by_host), static_cast<int>(robot.h.app().excitation_result()));
  DOUBLES_EQUAL(0.0, robot.h.app().tick().report().applied_voltage_v.cwiseAbs().maxCoeff(), 0.0);
}

TEST(ExcitationRun, StartsAreRefusedOutsideTheirBoundsAndCounted) {
  enable();
  deliver(start(Waveform::steps, 0, 30.0F, 500));  // above max_motor_voltage_v (24 V)
  LONGS_EQUAL(1, robot.h.app().bad_input().out_of_range);
  deliver(start(Waveform::steps, 0, 2.0F, 40000));  // longer than the capture buffer
  LONGS_EQUAL(2, robot.h.app().bad_input().out_of_range);
  deliver(start(Waveform::steps, 0, 2.0F, 10));  // no room after the quiet lead-in
  LONGS_EQUAL(3, robot.h.app().bad_input().out_of_range);
  deliver(start(Waveform::motion, 3, 2.0F, 500));  // a body axis is 0..2
  LONGS_EQUAL(4, robot.h.app().bad_input().out_of_range);
  LONGS_EQUAL(static_cast<int>(Result::none), static_cast<int>(robot.h.app().excitation_result()));
  robot.h.command(kiwi::test::StateCommandCode::disable_operation);
  deliver(start(Waveform::steps, 0, 2.0F, 500));  // not enabled in open-loop voltage mode
  LONGS_EQUAL(1, robot.h.app().bad_input().wrong_state);
  CHECK(robot.h.app().capture().state() == CaptureRecorder::State::idle);
}
