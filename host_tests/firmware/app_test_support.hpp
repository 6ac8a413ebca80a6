// Helpers for the application tests: an application on fake hardware, with
// expressive ways to send frames, run ticks and look at what came out.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "fake_controller.hpp"
#include "fake_hal.hpp"
#include "kiwi/board/hil_board.hpp"
#include "kiwi/firmware/drive_application.hpp"
#include "kiwi/model/builtin_parameters.hpp"
#include "kiwi/protocol/frames.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

namespace kiwi::test {

namespace protocol = kiwi::protocol;
using firmware::DriveState;
using firmware::ParameterIndex;
using firmware::StateCommandCode;
using firmware::Vector3f;

// The test configuration's tick and the default parameters in its ticks.
namespace ticks {
inline constexpr float kTickS = 0.001F;
inline constexpr int kTicksPerSecond = 1000;
inline constexpr int kCommandTimeoutTicks = 100;        // command_timeout_ms default
inline constexpr int kFirstCommandTimeoutTicks = 1000;  // first_command_timeout_ms default
inline constexpr int kHeartbeatPeriodTicks = 100;       // heartbeat_period_ms default
// 1 m/s to rest at the default limits: 4 m/s^2 quick stop, 2 m/s^2 ramp.
inline constexpr int kQuickStopFromFullSpeedTicks = 250;
inline constexpr int kRampFromFullSpeedTicks = 500;
inline constexpr int kSettleTicks = 10;  // from a zero reference to the estimates at rest
// A ramp between rest and 1 m/s, with a margin for the reference to sit at its end.
inline constexpr int kFullRampTicks = kRampFromFullSpeedTicks + 100;
// A client streaming at 50 Hz, as docs/protocol.md advises; hold_twist sends at this rate.
inline constexpr int kStreamPeriodTicks = 20;
inline constexpr int kOverCurrentTripTicks = 5;       // over_current_trip_ms default
inline constexpr int kInnovationTripTicks = 20;       // innovation_trip_ms default
inline constexpr int kBusVoltageTripTicks = 10;       // bus_voltage_trip_ms default
inline constexpr int kStallTimeTicks = 500;           // stall_time_ms default
inline constexpr int kOverrunTripCount = 3;           // overrun_trip_count default: consecutive overrun ticks
inline constexpr int kWheelSpeedPeriodTicks = 10;     // wheel_speed_period_ms default
inline constexpr int kBusTimingPeriodTicks = 100;     // bus_timing_period_ms default
inline constexpr int kDiagnosticsPeriodTicks = 1000;  // diagnostics_period_ms default
// The main loop integrates the odometry in batches of this many ticks (of 1000 us).
inline constexpr int kOdometryBatchTicks = static_cast<int>(firmware::Odometry::kDriveBatchUs / 1000U);
}  // namespace ticks

// The paper's robot at 1 kHz on a cycle counter in µs. The fake board has no
// motor behind its PWM, so the checks that compare the measured current with
// the motor's electrical model (open circuit, current-sense offset) are off
// here; the closed-loop tests (simulated_robot.hpp) run them against a plant.
inline firmware::AppConfig test_config() {
  firmware::AppConfig config = firmware::app_config_from(model::ethon_paper_parameters(), {1000, 1, 0});
  config.motor_constants = {};
  return config;
}

inline void check_outputs_off(fakes::FakeBoard& fake, hal::BridgeMode expected_mode) {
  CHECK(fake.pwm.mode() == expected_mode);
  DOUBLES_EQUAL(0.0, fake.pwm.duty()[0], 0.0);
  DOUBLES_EQUAL(0.0, fake.pwm.duty()[1], 0.0);
  DOUBLES_EQUAL(0.0, fake.pwm.duty()[2], 0.0);
  CHECK_EQUAL(expected_mode == hal::BridgeMode::brake, fake.driver.enabled());
}

// Where the application's sensors and bridges are: the fake board's pins, or
// a HIL board over the fake board's CAN bus.
enum class Sensors { on_pins, over_hil_board };

template <typename Controller = fakes::FakeController>
class AppHarness {
 public:
  explicit AppHarness(const firmware::AppConfig& config = test_config(), Sensors sensors = Sensors::on_pins)
      : config_(config) {
    if (sensors == Sensors::over_hil_board) {
      hil_.emplace(fake.can);
    }
    restart();
  }

  // A new application on the same hardware (flash keeps its contents).
  void restart() {
    app_.reset();
    if (hil_) {
      // As a HIL image does: the board's own bridges stay off, unused.
      fake.pwm.set_duties({});
      fake.pwm.set_mode(hal::BridgeMode::coast);
      fake.driver.set_enable(false);
      board::HilBoard& hil = *hil_;
      const hal::Board board{hil, hil,           hil,        hil, fake.clock,
                             hil, fake.watchdog, fake.flash, hil, fake.console};
      app_.emplace(board, controller, config_, &hil, capture_storage);
      app_->start();  // the HIL board's tick: on_tick() runs the application's
    } else {
      app_.emplace(fake.board(), controller, config_, nullptr, capture_storage);
      app_->begin();
    }
  }

  firmware::DriveApplication<Controller>& app() { return *app_; }
  board::HilBoard& hil() { return *hil_; }

  template <typename Message>
  void deliver(const Message& message, std::uint8_t node_id = 1) {
    hal::CanFrame frame;
    protocol::encode(message, node_id, frame);
    fake.can.deliver(frame);
  }

  void deliver_raw(std::uint16_t id, std::uint8_t length, std::uint8_t fill = 0) {
    hal::CanFrame frame;
    frame.id = id;
    frame.length = length;
    frame.data.fill(fill);
    fake.can.deliver(frame);
  }

  void command(StateCommandCode command, protocol::DriveMode mode = protocol::DriveMode::twist) {
    protocol::StateCommand message;
    message.command = static_cast<std::uint8_t>(command);
    message.mode = static_cast<std::uint8_t>(mode);
    deliver(message);
    app().poll_can();
  }

  void enable(protocol::DriveMode mode = protocol::DriveMode::twist) {
    command(StateCommandCode::shutdown);
    command(StateCommandCode::switch_on);
    command(StateCommandCode::enable_operation, mode);
    CHECK(app().state() == DriveState::operation_enabled);
  }

  // Frames lost on the bus: the next motion frame's alive counter jumps by count + 1.
  void lose_motion_frames(int count) { alive_ = static_cast<std::uint8_t>(alive_ + count); }

  void twist(float xi_dot, float eta_dot, float omega) {
    protocol::TwistCommand message;
    message.xi_dot_m_s = xi_dot;
    message.eta_dot_m_s = eta_dot;
    message.omega_rad_s = omega;
    message.alive_counter = alive_++;
    deliver(message);
    app().poll_can();
  }

  void wheel_speeds(const Vector3f& speeds) {
    protocol::WheelSpeedCommand message;
    message.wheel_speed_1_rad_s = speeds(0);
    message.wheel_speed_2_rad_s = speeds(1);
    message.wheel_speed_3_rad_s = speeds(2);
    message.alive_counter = alive_++;
    deliver(message);
    app().poll_can();
  }

  void voltages(const Vector3f& volts) {
    protocol::VoltageCommand message;
    message.voltage_1_v = volts(0);
    message.voltage_2_v = volts(1);
    message.voltage_3_v = volts(2);
    message.alive_counter = alive_++;
    deliver(message);
    app().poll_can();
  }

  protocol::ParameterResponse parameter(protocol::ParameterOperation operation, ParameterIndex index,
                                        std::int32_t value_milli = 0) {
    return parameter(operation, static_cast<std::uint8_t>(index), value_milli);
  }

  protocol::ParameterResponse parameter(protocol::ParameterOperation operation, std::uint8_t index,
                                        std::int32_t value_milli = 0, std::uint8_t node_id = 1) {
    send_parameter_request(operation, index, value_milli, node_id);
    app().run_background();  // a save is written in the main loop
    app().poll_can();        // and answered by the next CAN poll
    return last_parameter_response();
  }

  // One request and one CAN poll, without the main loop: a save stays pending.
  protocol::ParameterResponse request_parameter(protocol::ParameterOperation operation, ParameterIndex index,
                                                std::int32_t value_milli = 0) {
    send_parameter_request(operation, static_cast<std::uint8_t>(index), value_milli, 1);
    return last_parameter_response();
  }

  // One control period, one CAN poll and the main loop's odometry, as a
  // board's loop runs them.
  void tick(int count = 1) {
    for (int i = 0; i < count; ++i) {
      app().on_tick();
      app().poll_can();
      app().run_background();
    }
  }

  // Ticks while streaming a twist, so the command never times out.
  void hold_twist(float xi_dot, float eta_dot, float omega, int ticks) {
    for (int i = 0; i < ticks; ++i) {
      if (i % ticks::kStreamPeriodTicks == 0) {
        twist(xi_dot, eta_dot, omega);
      }
      tick();
    }
  }

  template <typename Message>
  std::size_t count_sent(std::uint8_t node_id = 1) {
    std::size_t n = 0;
    for (const auto& frame : fake.can.sent()) {
      n += frame.id == Message::kBaseId + node_id ? 1U : 0U;
    }
    return n;
  }

  template <typename Message>
  bool last_sent(Message& message, std::uint8_t node_id = 1) {
    const auto& sent = fake.can.sent();
    for (auto it = sent.rbegin(); it != sent.rend(); ++it) {
      if (it->id == Message::kBaseId + node_id) {
        return protocol::decode(*it, message) == protocol::DecodeStatus::ok;
      }
    }
    return false;
  }

  fakes::FakeBoard fake;
  Controller controller;
  // The test board's capture buffer (a board's size is its composition root's).
  std::array<firmware::CaptureSample, 4000> capture_storage{};

 private:
  void send_parameter_request(protocol::ParameterOperation operation, std::uint8_t index,
                              std::int32_t value_milli, std::uint8_t node_id) {
    protocol::ParameterRequest request;
    request.operation = static_cast<std::uint8_t>(operation);
    request.index = index;
    request.value_milli = value_milli;
    deliver(request, node_id);
    fake.can.sent().clear();
    app().poll_can();
  }

  protocol::ParameterResponse last_parameter_response() {
    protocol::ParameterResponse response{};
    CHECK_TEXT(last_sent(response), "no ParameterResponse");
    return response;
  }

  firmware::AppConfig config_;
  std::optional<board::HilBoard> hil_;
  std::optional<firmware::DriveApplication<Controller>> app_;
  std::uint8_t alive_ = 0;
};

template <typename Controller>
void check_outputs_off(AppHarness<Controller>& h, hal::BridgeMode expected_mode) {
  check_outputs_off(h.fake, expected_mode);
}

}  // namespace kiwi::test
