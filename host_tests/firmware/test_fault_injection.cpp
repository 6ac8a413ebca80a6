// Fault injection: while the simulated robot drives a
// twist in closed loop (DriveController<float> on PlantSimulator with
// friction, current noise and the rotating body frame), one fault is injected
// at the boundary the firmware sees: encoder counters, current sense, supply,
// motor leads, wheel load, CAN, tick timing. Each test asserts
//   - detection within a stated bound (simulated ticks of 1 ms),
//   - the documented safe state (coast, or decelerate and hold with brake),
//   - the fault bit in a Heartbeat the fake CAN sent, within one heartbeat period,
//   - nothing else lost: only that bit latched, parameters and flash
//     unchanged, odometry pose continuing (against the plant's true pose),
//   - after fault reset (and the cause gone) the drive follows a twist again.
// KIWI_FAULT_FIGURES=1 prints each measured detection time (docs/faults.md).
#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "simulated_robot.hpp"

namespace {

using kiwi::test::DriveState;
using kiwi::test::MimoController;
using kiwi::test::StateCommandCode;
namespace protocol = kiwi::protocol;
namespace fault = kiwi::protocol::fault;
using Robot = kiwi::test::SimulatedRobot<MimoController>;
using kiwi::hal::BridgeMode;

constexpr int kHeartbeatTicks = 100;  // heartbeat_period_ms default
// The cruise: 0.4 m/s forward, 0.1 m/s left, 0.3 rad/s; wheel speeds about
// (4.1, 0.3, -9.5) rad/s, so wheel 3 (index 2) is the busy one.
constexpr float kXi = 0.4F;
constexpr float kEta = 0.1F;
constexpr float kOmega = 0.3F;

kiwi::control::PlantEffects realistic_plant() {
  kiwi::control::PlantEffects effects;
  effects.rotating_frame = true;
  effects.friction = true;
  effects.current_noise = true;
  effects.disturbance = true;  // the wheel brake of Injection
  return effects;
}

// What a fault must not take with it.
struct Survivors {
  kiwi::firmware::Parameters::Values parameters{};
  std::vector<std::uint8_t> page0;
  std::vector<std::uint8_t> page1;
};

Survivors survivors(Robot& robot) {
  return {robot.h.app().parameters().values(), robot.h.fake.flash.page(0), robot.h.fake.flash.page(1)};
}

void cruise(Robot& robot) {
  robot.h.enable();
  robot.drive(kXi, kEta, kOmega, 1.5);
  LONGS_EQUAL(0, robot.h.app().faults());
  DOUBLES_EQUAL(kXi, robot.twist()(0), 0.03);
  DOUBLES_EQUAL(kOmega, robot.twist()(2), 0.03);
}

void print_figure(const char* fault_name, int detected_ticks, int bound_ticks, long reported_ticks) {
  if (std::getenv("KIWI_FAULT_FIGURES") != nullptr) {
    std::printf("\nfault %-22s detected after %4d ms (bound %4d ms), first heartbeat with it after %4ld ms\n",
                fault_name, detected_ticks, bound_ticks, reported_ticks);
  }
}

// Runs the robot (still commanded) until `bit` latches; asserts the bound and
// that a heartbeat carried the bit within one heartbeat period. Returns the
// ticks to detection.
int expect_detection(Robot& robot, const char* name, std::uint16_t bit, int bound_ticks) {
  const long injected_at = robot.ticks();
  const int detected = robot.ticks_until_fault(bit, bound_ticks + 1000, kXi, kEta, kOmega);
  char message[160];
  std::snprintf(message, sizeof message, "%s: detected after %d ticks (bound %d), faults 0x%04x", name,
                detected, bound_ticks, robot.h.app().faults());
  CHECK_TEXT(detected <= bound_ticks, message);
  robot.step(kHeartbeatTicks + 1);
  const long reported = robot.first_heartbeat_with(bit);
  CHECK_TEXT(reported >= 0, "no heartbeat reported the fault");
  CHECK_TEXT(reported - (injected_at + detected) <= kHeartbeatTicks,
             "reported later than one heartbeat period");
  print_figure(name, detected, bound_ticks, reported - injected_at);
  return detected;
}

// Immediate reaction: bridges open, driver disabled, zero duties, state fault.
void expect_coasting(Robot& robot) {
  CHECK(robot.h.app().state() == DriveState::fault);
  CHECK(robot.h.fake.pwm.mode() == BridgeMode::coast);
  CHECK_FALSE(robot.h.fake.driver.enabled());
  for (const float duty : robot.h.fake.pwm.duty()) {
    DOUBLES_EQUAL(0.0, duty, 0.0);
  }
}

// Controlled reaction: ramped to a standstill, then held with the brake.
void expect_stopped_and_holding(Robot& robot) {
  CHECK(robot.h.app().state() == DriveState::fault);
  CHECK(robot.h.fake.pwm.mode() == BridgeMode::brake);
  CHECK(robot.plant.wheel_speed_rad_s().cwiseAbs().maxCoeff() < 0.2);
}

// Only `bits` latched, parameters and flash as before, odometry with the plant.
void expect_nothing_else_lost(Robot& robot, const Survivors& before, std::uint16_t bits,
                              double pose_tolerance_m, double heading_tolerance_rad) {
  LONGS_EQUAL(bits, robot.h.app().faults());
  protocol::Heartbeat heartbeat;
  CHECK_TRUE(robot.last_heartbeat(heartbeat));
  LONGS_EQUAL(bits, heartbeat.fault_bits);
  CHECK(robot.h.app().parameters().values() == before.parameters);
  CHECK(robot.h.fake.flash.page(0) == before.page0);
  CHECK(robot.h.fake.flash.page(1) == before.page1);
  DOUBLES_EQUAL(robot.true_pose().x_m, robot.h.app().pose().x_m, pose_tolerance_m);
  DOUBLES_EQUAL(robot.true_pose().y_m, robot.h.app().pose().y_m, pose_tolerance_m);
  DOUBLES_EQUAL(robot.true_pose().heading_rad, robot.h.app().pose().heading_rad, heading_tolerance_rad);
  protocol::OdometryPose reported;
  CHECK_TRUE(robot.h.last_sent(reported));
  DOUBLES_EQUAL(robot.h.app().pose().x_m, reported.x_m, 0.01);  // sent up to 20 ms ago
}

// Fault reset and enable work again, and the robot follows a twist from
// where it is: the odometry's error against the true pose grows by at most
// error_growth_m while it does (< 0: not checked).
void expect_drives_again(Robot& robot, double error_growth_m = 0.02) {
  const double x_before_m = robot.h.app().pose().x_m;
  const double x_error_before_m = robot.h.app().pose().x_m - robot.true_pose().x_m;
  const double y_error_before_m = robot.h.app().pose().y_m - robot.true_pose().y_m;
  robot.h.command(StateCommandCode::fault_reset);
  CHECK(robot.h.app().state() == DriveState::switch_on_disabled);
  LONGS_EQUAL(0, robot.h.app().faults());
  robot.h.enable();
  robot.drive(kXi, kEta, kOmega, 1.5);
  LONGS_EQUAL(0, robot.h.app().faults());
  DOUBLES_EQUAL(kXi, robot.twist()(0), 0.03);
  DOUBLES_EQUAL(kOmega, robot.twist()(2), 0.03);
  CHECK(std::fabs(robot.h.app().pose().x_m - x_before_m) > 0.1);  // odometry kept counting
  if (error_growth_m >= 0.0) {
    DOUBLES_EQUAL(x_error_before_m, robot.h.app().pose().x_m - robot.true_pose().x_m, error_growth_m);
    DOUBLES_EQUAL(y_error_before_m, robot.h.app().pose().y_m - robot.true_pose().y_m, error_growth_m);
  }
}

}  // namespace

TEST_GROUP(FaultInjection) {
  Robot robot{realistic_plant()};
  Survivors before;

  void setup() override {
    cruise(robot);
    before = survivors(robot);
  }
};

// -------------------------------------------------------------- encoders

TEST(FaultInjection, EncoderDisconnectedIsAStalledWheelAndCoasts) {
  robot.inject.encoder_frozen[2] = true;  // the busy wheel's counter stops
  // The observer follows its encoders, so the innovation stays small: to the
  // drive the wheel stands still although driven. The controller raises the
  // voltage to turn it, and the stall check (> 6 V at < 0.5 rad/s for
  // 500 ms) trips. At 9.5 rad/s (4.8 m/s^2 at the rim would be needed to
  // show 0.5 rad in 20 ms) the innovation check never does.
  expect_detection(robot, "encoder disconnected", fault::stalled_wheel, 700);
  expect_coasting(robot);
  // The odometry integrates the dead counter as standing still: what the
  // robot rolled on that wheel since is lost (here within 0.35 m, 0.8 rad).
  expect_nothing_else_lost(robot, before, fault::stalled_wheel, 0.35, 0.8);

  // Reset with the cable still off: it trips again once the robot is commanded to move.
  robot.step(2000);  // coasting (it rolls on for seconds: 40 kg, little friction)
  robot.h.command(StateCommandCode::fault_reset);
  robot.h.enable();
  CHECK(robot.ticks_until_fault(fault::stalled_wheel, 1000, kXi, kEta, kOmega) <= 1000);
  robot.step(2);
  expect_coasting(robot);

  robot.inject.encoder_frozen[2] = false;  // reconnected: counts resume where they stopped
  robot.step(2000);                        // rolls out
  // The heading error it carries now turns every later metre: no bound on
  // the growth of the position error, only that it drives and counts.
  expect_drives_again(robot, -1.0);
}

TEST(FaultInjection, EncoderGlitchIsAnEncoderFaultInTheSameTick) {
  // EMI on the counter: 2000 spurious counts (0.8 rad) in one tick, then
  // counting goes on from there. The observer absorbs it within a few ticks
  // (below the innovation trip time); the speed jump check catches it.
  robot.inject.encoder_offset_counts[0] = 2000;
  expect_detection(robot, "encoder glitch", fault::encoder_fault, 1);
  expect_coasting(robot);
  // The glitch itself entered the odometry: 0.8 rad of wheel 1 is 4 cm at the rim.
  expect_nothing_else_lost(robot, before, fault::encoder_fault, 0.06, 0.15);
  robot.step(3000);
  expect_drives_again(robot, 0.1);  // the glitch's heading error turns the next 0.6 m
}

TEST(FaultInjection, EncoderSpikeIsCaughtBeforeTheControllerAnswersIt) {
  robot.inject.encoder_offset_counts[1] = -1500;  // one bad reading, next tick right again
  robot.step(1);
  robot.inject.encoder_offset_counts[1] = 0;
  LONGS_EQUAL(fault::encoder_fault, robot.h.app().faults());
  // The bridges opened in the tick that saw the spike: no current spike followed.
  robot.step(5);
  CHECK(robot.plant.current_a().cwiseAbs().maxCoeff() < 0.5);
  robot.step(kHeartbeatTicks);
  expect_coasting(robot);
  // The spike and its reversal cancel in the odometry.
  expect_nothing_else_lost(robot, before, fault::encoder_fault, 0.01, 0.01);
}

// -------------------------------------------------------------- motors

TEST(FaultInjection, MotorOpenCircuitIsDetectedAndCoasts) {
  // A lead off the busy motor: no current path. The plant sees the bridge
  // voltage equal to the back-EMF (no current, no torque, as an open bridge);
  // the shunt reads noise. The controller raises the voltage to get current:
  // 4 V across the winding without 0.3 A, for 20 ms.
  robot.inject.motor_open[2] = true;
  expect_detection(robot, "motor open circuit", fault::motor_open_circuit, 80);
  expect_coasting(robot);
  expect_nothing_else_lost(robot, before, fault::motor_open_circuit, 0.01, 0.01);
  robot.inject.motor_open[2] = false;  // lead back on
  robot.step(3000);
  expect_drives_again(robot);
}

TEST(FaultInjection, OpenCircuitBeforeEnableTripsOnTheFirstMotion) {
  robot.drive(0.0F, 0.0F, 0.0F, 2.0);
  robot.h.command(StateCommandCode::disable_operation);
  robot.inject.motor_open[0] = true;
  robot.h.enable();
  CHECK(robot.ticks_until_fault(fault::motor_open_circuit, 200, kXi, kEta, kOmega) <= 200);
  robot.step(2);
  expect_coasting(robot);
}

TEST(FaultInjection, LockedWheelIsAStalledWheelAndCoasts) {
  // Something jams the busy wheel: a brake torque of 20 N m per rad/s at the
  // wheel. The controller drives the motor to the full 24 V, which through
  // 1.7 ohm is 14 A, below the 15 A over-current trip: the stall check
  // (> 6 V at < 0.5 rad/s for 500 ms) catches it.
  robot.inject.wheel_brake_nm_s_per_rad[2] = 20.0;
  expect_detection(robot, "locked wheel", fault::stalled_wheel, 600);
  expect_coasting(robot);
  expect_nothing_else_lost(robot, before, fault::stalled_wheel, 0.02, 0.05);
  robot.inject.wheel_brake_nm_s_per_rad[2] = 0.0;
  robot.step(3000);
  expect_drives_again(robot);
}

// -------------------------------------------------------------- current sense

TEST(FaultInjection, CurrentSenseOffsetWhileDrivingIsACurrentSenseFault) {
  // The shunt amplifier's reference drifts: 1.5 A on the busy wheel. The
  // winding equation (u - k_e*w = R*i) breaks by R * 1.5 A = 2.6 V.
  robot.inject.current_offset_a[2] = 1.5;
  expect_detection(robot, "current-sense offset", fault::current_sense, 60);
  expect_coasting(robot);
  expect_nothing_else_lost(robot, before, fault::current_sense, 0.01, 0.01);
  // With the offset still there the drive cannot be enabled for long: at rest
  // with the bridges open the reading is the offset.
  robot.step(3000);
  robot.h.command(StateCommandCode::fault_reset);
  CHECK(robot.ticks_until_fault(fault::current_sense, 60) <= 60);
  robot.inject.current_offset_a[2] = 0.0;
  expect_drives_again(robot);
}

TEST(FaultInjection, ASmallOffsetIsCaughtAtTheNextStandstill) {
  // 0.7 A: within the driving tolerance (it keeps driving; the speed loop's
  // integral absorbs the bias), caught 50 ms after the bridges open at rest.
  robot.inject.current_offset_a[0] = 0.7;
  robot.drive(kXi, kEta, kOmega, 1.0);
  LONGS_EQUAL(0, robot.h.app().faults());
  DOUBLES_EQUAL(kXi, robot.twist()(0), 0.03);
  robot.drive(0.0F, 0.0F, 0.0F, 1.0);
  robot.h.command(StateCommandCode::disable_operation);
  CHECK(robot.ticks_until_fault(fault::current_sense, 60) <= 60);
  CHECK(robot.h.app().state() == DriveState::fault);
}

TEST(FaultInjection, AnOffsetBelowTheFaultLimitIsLearntAtRestAndSubtracted) {
  // 0.3 A, under the 0.5 A current-sense limit: no fault. Learnt while the
  // drive is disabled at rest (bridges open), then the observer and the
  // telemetry see the current without it.
  robot.drive(0.0F, 0.0F, 0.0F, 1.0);
  robot.h.command(StateCommandCode::disable_operation);
  robot.inject.current_offset_a[1] = 0.3;
  robot.step(static_cast<int>(kiwi::control::CurrentOffsetEstimator<float>::kSamplesPerEstimate) + 50);
  LONGS_EQUAL(0, robot.h.app().faults());
  const auto& learnt = robot.h.app().tick().current_offset();
  CHECK_TRUE(learnt.calibrated(1));
  DOUBLES_EQUAL(0.3, learnt.offset_a(1), 0.005);
  DOUBLES_EQUAL(0.0, learnt.offset_a(0), 0.005);
  DOUBLES_EQUAL(0.0, learnt.offset_a(2), 0.005);

  robot.h.enable();
  robot.drive(kXi, kEta, kOmega, 1.5);
  LONGS_EQUAL(0, robot.h.app().faults());
  DOUBLES_EQUAL(kXi, robot.twist()(0), 0.03);
  // Reported within the noise of the true current, not 0.3 A above it: the
  // mean over 0.5 s of each tick's newest MotorCurrents frame against the
  // plant's (one frame alone lies up to 0.13 A off it).
  double reported_minus_true_a = 0.0;
  constexpr int kTicks = 500;
  for (int i = 0; i < kTicks; ++i) {
    robot.drive(kXi, kEta, kOmega, 0.001);  // one tick
    protocol::MotorCurrents currents;
    CHECK_TRUE(robot.h.last_sent(currents));
    reported_minus_true_a += (currents.motor_current_2_a - robot.plant.current_a()(1)) / kTicks;
  }
  DOUBLES_EQUAL(0.0, reported_minus_true_a, 0.1);
  DOUBLES_EQUAL(0.3, learnt.offset_a(1), 0.005);  // nothing learnt while driving
}

// -------------------------------------------------------------- supply

TEST(FaultInjection, BusVoltageSagIsAnUnderVoltageAndCoasts) {
  robot.inject.supply_v = 8.0;  // below bus_under_voltage_v (9 V)
  expect_detection(robot, "bus voltage sag", fault::bus_under_voltage, 11);
  expect_coasting(robot);
  expect_nothing_else_lost(robot, before, fault::bus_under_voltage, 0.01, 0.01);
  robot.inject.supply_v = 0.0;
  robot.step(3000);
  expect_drives_again(robot);
}

TEST(FaultInjection, ASagAboveTheLimitKeepsDriving) {
  // Duties follow the measured bus voltage: at 14 V the twist still holds.
  robot.inject.supply_v = 14.0;
  robot.drive(kXi, kEta, kOmega, 1.0);
  LONGS_EQUAL(0, robot.h.app().faults());
  DOUBLES_EQUAL(kXi, robot.twist()(0), 0.03);
  DOUBLES_EQUAL(kOmega, robot.twist()(2), 0.03);
}

// -------------------------------------------------------------- CAN and commander

TEST(FaultInjection, ACommanderThatStopsMidMotionStopsTheRobotAndHolds) {
  robot.commander_connected = false;  // the host process hangs; the bus is fine
  // The last command came up to 20 ms before; the timeout is 100 ms after it.
  expect_detection(robot, "commander stops", fault::command_timeout, 101);
  // Decelerates at max_linear_accel (2 m/s^2) and holds (brake).
  robot.step(600);
  expect_stopped_and_holding(robot);
  expect_nothing_else_lost(robot, before, fault::command_timeout, 0.01, 0.01);
  robot.commander_connected = true;
  expect_drives_again(robot);
}

TEST(FaultInjection, CanCablePulledStopsTheRobotAndReportsOnceBack) {
  // No frames either way: nothing arrives, and without acknowledgement every
  // transmission fails (error passive, queue full).
  robot.commander_connected = false;
  robot.h.fake.can.set_state(kiwi::hal::CanBusState::error_passive);
  robot.h.fake.can.set_error_counters({128, 0});
  robot.h.fake.can.refuse_sends(true);
  const long pulled_at = robot.ticks();
  const int detected = robot.ticks_until_fault(fault::command_timeout, 200);
  CHECK(detected <= 101);
  robot.step(600);
  expect_stopped_and_holding(robot);
  CHECK(robot.h.app().bad_input().tx_dropped > 0);
  // Plugged back in: the next heartbeat tells the host what happened.
  robot.h.fake.can.set_state(kiwi::hal::CanBusState::error_active);
  robot.h.fake.can.set_error_counters({0, 0});
  robot.h.fake.can.refuse_sends(false);
  const long plugged_at = robot.ticks();
  robot.step(kHeartbeatTicks + 1);
  const long reported = robot.first_heartbeat_with(fault::command_timeout);
  CHECK(reported > plugged_at && reported <= plugged_at + kHeartbeatTicks);
  print_figure("CAN cable pulled", detected, 101, reported - pulled_at);
  expect_nothing_else_lost(robot, before, fault::command_timeout, 0.01, 0.01);
  robot.commander_connected = true;
  expect_drives_again(robot);
}

TEST(FaultInjection, BusOffStopsTheRobotRecoversAndIsCounted) {
  // Error frames drive the controller bus-off: it neither sends nor receives.
  robot.commander_connected = false;
  robot.h.fake.can.set_state(kiwi::hal::CanBusState::bus_off);
  robot.h.fake.can.set_error_counters({255, 0});
  robot.h.fake.can.refuse_sends(true);
  const long off_at = robot.ticks();
  const int detected = robot.ticks_until_fault(fault::command_timeout, 200);
  CHECK(detected <= 101);
  LONGS_EQUAL(1, robot.h.fake.can.recovery_requests());  // asked for recovery at once
  robot.step(600);
  expect_stopped_and_holding(robot);
  // Recovery completes (128 x 11 recessive bits on the wire): back on the bus.
  robot.h.fake.can.set_state(kiwi::hal::CanBusState::error_active);
  robot.h.fake.can.set_error_counters({0, 0});
  robot.h.fake.can.refuse_sends(false);
  const long back_at = robot.ticks();
  robot.step(1001);  // one diagnostics period
  const long reported = robot.first_heartbeat_with(fault::command_timeout);
  CHECK(reported > back_at && reported <= back_at + kHeartbeatTicks);
  protocol::DiagnosticsBus bus;
  CHECK_TRUE(robot.h.last_sent(bus));
  LONGS_EQUAL(1, bus.bus_off_count);
  LONGS_EQUAL(static_cast<int>(protocol::CanBusStateCode::error_active), bus.bus_state);
  print_figure("bus-off", detected, 101, reported - off_at);
  expect_nothing_else_lost(robot, before, fault::command_timeout, 0.01, 0.01);
  robot.commander_connected = true;
  expect_drives_again(robot);
}

TEST(FaultInjection, ErrorPassiveAloneChangesNothing) {
  // Error passive still delivers frames both ways: the drive keeps driving.
  robot.h.fake.can.set_state(kiwi::hal::CanBusState::error_passive);
  robot.h.fake.can.set_error_counters({130, 20});
  robot.drive(kXi, kEta, kOmega, 1.0);
  LONGS_EQUAL(0, robot.h.app().faults());
  DOUBLES_EQUAL(kXi, robot.twist()(0), 0.03);
  LONGS_EQUAL(0, robot.h.fake.can.recovery_requests());
}

// -------------------------------------------------------------- timing

TEST(FaultInjection, TickOverrunsCoast) {
  // Every tick now takes 1.2 periods: the clock advances 1200 us per read,
  // and on_tick() reads it at its start and its end.
  robot.h.fake.clock.set_cycles_per_read(1200);
  // overrun_trip_count (3) consecutive overruns; the check sees the previous tick's time.
  expect_detection(robot, "tick overrun", fault::tick_overrun, 4);
  expect_coasting(robot);
  expect_nothing_else_lost(robot, before, fault::tick_overrun, 0.01, 0.01);
  protocol::BusTiming timing;
  CHECK_TRUE(robot.h.last_sent(timing));
  CHECK(timing.overrun_count >= 3);
  robot.h.fake.clock.set_cycles_per_read(0);
  robot.step(3000);
  expect_drives_again(robot);
}
