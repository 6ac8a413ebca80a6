// The HIL board: the drive's encoders, analog inputs, bridges and tick over a
// CAN bus to a plant (kiwi-plant, docs/hil.md). The plant sends one sensor
// sample as HilSensorEncoders + HilSensorAnalog with a sequence number; each
// complete sample is one tick, answered with a HilActuator frame carrying the
// duties and bridge mode the tick wrote and the sample's sequence. A sample
// sent again (the plant missed the answer) is answered again without a tick,
// so simulated time advances once per sample. Lost, repeated, reordered or
// split samples are counted.
//
// Wiring: hand the drive this board's encoders, analog, pwm, driver, can and
// tick, and the board itself as its SensorLink. Frames other than this node's
// sensor frames pass through to the drive. The tick runs when the board's
// owner calls on_tick() (once per sample, or on without samples when the
// plant is gone), or from a driving tick source given at construction.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "kiwi/hal/analog.hpp"
#include "kiwi/hal/can.hpp"
#include "kiwi/hal/driver_lines.hpp"
#include "kiwi/hal/encoder.hpp"
#include "kiwi/hal/pwm.hpp"
#include "kiwi/hal/sensor_link.hpp"
#include "kiwi/hal/timing.hpp"
#include "kiwi/protocol/codec.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::board {

class HilBoard final : public hal::QuadratureEncoders,
                       public hal::AnalogInputs,
                       public hal::PwmOutput,
                       public hal::DriverLines,
                       public hal::CanBus,
                       public hal::TickSource,
                       public hal::TickHandler,
                       public hal::SensorLink {
 public:
  // `bus`: the CAN bus to the plant. `driving_tick`: a tick source that runs
  // this board's on_tick() (simulated time), or none when the owner calls it.
  explicit HilBoard(hal::CanBus& bus, hal::TickSource* driving_tick = nullptr)
      : bus_(bus), driving_tick_(driving_tick) {}

  // A complete sample waits for its tick.
  [[nodiscard]] bool sample_pending() const { return pending_; }

  // One control period: the drive's tick, with the pending sample if there is
  // one; that sample is then answered with what the tick wrote.
  void on_tick() override {
    ready_ = pending_;
    if (ready_) {
      current_ = next_;
      pending_ = false;
    }
    if (handler_ != nullptr) {
      handler_->on_tick();
    }
    if (ready_) {
      have_answer_ = true;
      answered_sequence_ = current_.sequence;
      send_answer();
    }
    ready_ = false;
  }

  // hal::SensorLink
  [[nodiscard]] bool sample_ready() const override { return ready_; }
  [[nodiscard]] hal::SensorLinkCounters counters() const override { return counters_; }
  void address(std::uint8_t node_id) override { node_id_ = node_id; }

  // hal::QuadratureEncoders, hal::AnalogInputs: the sample of this tick.
  [[nodiscard]] std::array<std::uint16_t, 3> counts() const override { return current_.counts; }
  [[nodiscard]] hal::AnalogSample latest() const override { return current_.analog; }

  // hal::PwmOutput: what the next answer carries. Written outside a sample's
  // tick (a stop while samples are missing), it also changes the answer a
  // retransmitted sample gets.
  void set_duties(const std::array<float, 3>& duty) override { duty_ = duty; }
  void set_mode(hal::BridgeMode mode) override { mode_ = mode; }
  [[nodiscard]] hal::BridgeMode mode() const override { return mode_; }

  // hal::DriverLines: the plant has no gate driver.
  void set_enable(bool /*enabled*/) override {}
  [[nodiscard]] bool fault_asserted() const override { return false; }

  // hal::CanBus: this node's sensor frames are taken off the bus here.
  bool send(const hal::CanFrame& frame) override { return bus_.send(frame); }
  bool receive(hal::CanFrame& frame) override {
    while (bus_.receive(frame)) {
      if (!take(frame)) {
        return true;
      }
    }
    return false;
  }
  bool set_filters(const hal::CanFilter* filters, std::size_t count) override {
    return bus_.set_filters(filters, count);
  }
  [[nodiscard]] hal::CanBusState state() const override { return bus_.state(); }
  [[nodiscard]] hal::CanErrorCounters error_counters() const override { return bus_.error_counters(); }
  void request_recovery() override { bus_.request_recovery(); }

  // hal::TickSource
  void start(std::uint32_t period_us, hal::TickHandler& handler) override {
    period_us_ = period_us;
    handler_ = &handler;
    if (driving_tick_ != nullptr) {
      driving_tick_->start(period_us, *this);
    }
  }
  void stop() override {
    if (driving_tick_ != nullptr) {
      driving_tick_->stop();
    }
    handler_ = nullptr;
  }
  [[nodiscard]] std::uint32_t period_us() const override { return period_us_; }

 private:
  struct Sample {
    std::array<std::uint16_t, 3> counts{};
    hal::AnalogSample analog{};
    std::uint8_t sequence = 0;
  };

  // True when the frame was this node's well-formed sensor frame (taken).
  bool take(const hal::CanFrame& frame) {
    protocol::MessageKind kind{};
    if (!protocol::kind_from_id(frame.id, kind) || protocol::node_id_of(frame.id) != node_id_) {
      return false;
    }
    if (kind == protocol::MessageKind::hil_sensor_encoders) {
      protocol::HilSensorEncoders message{};
      if (protocol::decode(frame, message) != protocol::DecodeStatus::ok) {
        return false;  // the drive counts what is malformed
      }
      if (have_analog_ && analog_.sequence != message.sequence) {
        count(counters_.sequence_errors);  // the other half of a sample never came
        have_analog_ = false;
      }
      encoders_ = message;
      have_encoders_ = true;
    } else if (kind == protocol::MessageKind::hil_sensor_analog) {
      protocol::HilSensorAnalog message{};
      if (protocol::decode(frame, message) != protocol::DecodeStatus::ok) {
        return false;
      }
      if (have_encoders_ && encoders_.sequence != message.sequence) {
        count(counters_.sequence_errors);
        have_encoders_ = false;
      }
      analog_ = message;
      have_analog_ = true;
    } else {
      return false;
    }
    count(counters_.received_frames);
    complete_sample();
    return true;
  }

  void complete_sample() {
    if (!have_encoders_ || !have_analog_) {
      return;
    }
    const std::uint8_t sequence = encoders_.sequence;
    have_encoders_ = false;
    have_analog_ = false;
    if (have_answer_ && !pending_ && sequence == answered_sequence_) {
      // The plant did not get our answer and sent the sample again: answer
      // again, do not tick (simulated time must advance once per sample).
      send_answer();
      return;
    }
    if (pending_ || (have_last_sequence_ && sequence != static_cast<std::uint8_t>(last_sequence_ + 1U))) {
      count(counters_.sequence_errors);  // an exchange was lost, repeated or reordered
    }
    next_.counts = {encoders_.encoder_count_1, encoders_.encoder_count_2, encoders_.encoder_count_3};
    next_.analog.motor_current_a = {analog_.motor_current_1_a, analog_.motor_current_2_a,
                                    analog_.motor_current_3_a};
    next_.analog.bus_voltage_v = analog_.bus_voltage_v;
    next_.analog.current_sensing_available = encoders_.currents_valid;
    next_.sequence = sequence;
    pending_ = true;
    have_last_sequence_ = true;
    last_sequence_ = sequence;
  }

  void send_answer() {
    protocol::HilActuator actuator;
    actuator.duty_1 = duty_[0];
    actuator.duty_2 = duty_[1];
    actuator.duty_3 = duty_[2];
    actuator.bridge_mode = static_cast<std::uint8_t>(bridge_code(mode_));
    actuator.sequence = answered_sequence_;
    hal::CanFrame frame;
    protocol::encode(actuator, node_id_, frame);
    if (bus_.send(frame)) {
      count(counters_.sent_frames);
    } else {
      count(counters_.dropped_frames);
    }
  }

  static protocol::BridgeModeCode bridge_code(hal::BridgeMode bridge) {
    switch (bridge) {
      case hal::BridgeMode::brake:
        return protocol::BridgeModeCode::brake;
      case hal::BridgeMode::drive:
        return protocol::BridgeModeCode::drive;
      case hal::BridgeMode::coast:
        break;
    }
    return protocol::BridgeModeCode::coast;
  }

  static void count(std::uint16_t& counter) { counter = static_cast<std::uint16_t>(counter + 1U); }

  hal::CanBus& bus_;
  hal::TickSource* driving_tick_;
  hal::TickHandler* handler_ = nullptr;
  std::uint32_t period_us_ = 0;
  std::uint8_t node_id_ = protocol::kDefaultNodeId;
  hal::SensorLinkCounters counters_{};

  protocol::HilSensorEncoders encoders_{};
  protocol::HilSensorAnalog analog_{};
  bool have_encoders_ = false;
  bool have_analog_ = false;
  Sample next_{};     // complete, waiting for its tick
  Sample current_{};  // the sample of the tick running (or the last one)
  bool pending_ = false;
  bool ready_ = false;
  bool have_last_sequence_ = false;
  std::uint8_t last_sequence_ = 0;

  std::array<float, 3> duty_{};
  hal::BridgeMode mode_ = hal::BridgeMode::coast;
  bool have_answer_ = false;
  std::uint8_t answered_sequence_ = 0;
};

}  // namespace kiwi::board
