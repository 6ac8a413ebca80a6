// The telemetry scheduler: the periodic frames (heartbeat, estimates, timing,
// diagnostics) at the rates the parameters set, staggered by a tick each, and
// the heartbeat at once whenever the state or the faults change (CiA 402
// drives send the statusword on change).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "kiwi/firmware/frame_sender.hpp"
#include "kiwi/firmware/odometry.hpp"
#include "kiwi/firmware/parameters.hpp"
#include "kiwi/firmware/state_machine.hpp"
#include "kiwi/firmware/tick_report.hpp"
#include "kiwi/firmware/twist_estimate.hpp"
#include "kiwi/hal/can.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

// The heartbeat's content.
struct DriveStatus {
  DriveState state = DriveState::not_ready_to_switch_on;
  std::uint16_t faults = 0;
  protocol::DriveMode mode = protocol::DriveMode::twist;
  bool voltage_saturated = false;
  bool command_limited = false;
  bool sensors_over_link = false;
  bool parameters_from_defaults = false;
  bool motion_command_seen = false;
};

// The bus's side of the diagnostics.
struct BusReport {
  hal::CanBusState state = hal::CanBusState::error_active;
  hal::CanErrorCounters errors;
  std::uint8_t bus_off_count = 0;
  std::uint16_t received_frames = 0;
  std::uint16_t sent_frames = 0;
};

// Slots start staggered by one tick each, so frames do not all queue at once.
constexpr std::array<std::uint64_t, protocol::kTelemetrySlotCount> staggered_telemetry_schedule() {
  std::array<std::uint64_t, protocol::kTelemetrySlotCount> schedule{};
  for (std::size_t slot = 0; slot < schedule.size(); ++slot) {
    schedule[slot] = slot;
  }
  return schedule;
}

class TelemetryScheduler {
 public:
  TelemetryScheduler(const Parameters& parameters, std::uint32_t tick_period_us, std::uint32_t cycles_per_us)
      : parameters_(parameters),
        tick_period_us_(tick_period_us),
        us_per_cycle_(1.0F / static_cast<float>(cycles_per_us == 0 ? 1U : cycles_per_us)) {}

  // A changed period applies now, not after the old one ran out.
  void restart(std::uint64_t tick) {
    for (std::size_t slot = 0; slot < next_send_tick_.size(); ++slot) {
      next_send_tick_[slot] = tick + 1U + slot;
    }
  }

  // At most one round per tick: sends what is due, then the heartbeat if the
  // state or faults changed since the last one. `pose` and `twist` are the
  // main loop's (odometry.hpp, twist_estimate.hpp; the twist is taken only
  // when its frame is due).
  void poll(std::uint64_t tick, const DriveStatus& status, TickReport& report, const PoseReport& pose,
            TwistEstimate& twist, const BadInputCounters& bad_input, const BusReport& bus, FrameSender& out) {
    if (tick != last_round_tick_) {
      last_round_tick_ = tick;
      send_due(tick, status, report, pose, twist, bad_input, bus, out);
    }
    if (!have_reported_ || reported_state_ != status.state || reported_faults_ != status.faults) {
      send_heartbeat(tick, status, bad_input, out);
    }
  }

 private:
  // Whether the period of Message's telemetry slot (protocol.json) has
  // elapsed, in ticks; a zero period sends nothing. The period's division
  // runs only when the slot is due (most rounds compare one number per slot).
  template <typename Message>
  bool due(std::uint64_t tick) {
    constexpr std::size_t slot = Message::kTelemetrySlot;
    if (tick < next_send_tick_[slot]) {
      return false;
    }
    const std::uint32_t period_ms = parameters_.whole(Message::kPeriodParameter);
    if (period_ms == 0) {
      return false;
    }
    std::uint64_t period_ticks = static_cast<std::uint64_t>(period_ms) * 1000U / tick_period_us_;
    if (period_ticks == 0) {
      period_ticks = 1;
    }
    next_send_tick_[slot] = tick + period_ticks;
    return true;
  }

  void send_due(std::uint64_t tick, const DriveStatus& status, TickReport& report, const PoseReport& now,
                TwistEstimate& twist_estimate, const BadInputCounters& bad_input, const BusReport& bus,
                FrameSender& out) {
    if (due<protocol::Heartbeat>(tick)) {
      send_heartbeat(tick, status, bad_input, out);
    }
    if (due<protocol::WheelSpeeds>(tick)) {
      protocol::WheelSpeeds speeds;
      speeds.wheel_speed_1_rad_s = report.wheel_speed_rad_s(0);
      speeds.wheel_speed_2_rad_s = report.wheel_speed_rad_s(1);
      speeds.wheel_speed_3_rad_s = report.wheel_speed_rad_s(2);
      out.send(speeds);
    }
    if (due<protocol::MotorCurrents>(tick)) {
      protocol::MotorCurrents currents;
      currents.motor_current_1_a = report.motor_current_a(0);
      currents.motor_current_2_a = report.motor_current_a(1);
      currents.motor_current_3_a = report.motor_current_a(2);
      out.send(currents);
    }
    if (due<protocol::MotorVoltages>(tick)) {
      protocol::MotorVoltages voltages;
      voltages.motor_voltage_1_v = report.applied_voltage_v(0);
      voltages.motor_voltage_2_v = report.applied_voltage_v(1);
      voltages.motor_voltage_3_v = report.applied_voltage_v(2);
      out.send(voltages);
    }
    if (due<protocol::EstimatedTwist>(tick)) {
      const Vector3f& twist = twist_estimate.latest();
      protocol::EstimatedTwist estimate;
      estimate.xi_dot_m_s = twist(0);
      estimate.eta_dot_m_s = twist(1);
      estimate.omega_rad_s = twist(2);
      out.send(estimate);
    }
    if (due<protocol::OdometryPose>(tick)) {
      protocol::OdometryPose pose;
      pose.x_m = now.x_m;
      pose.y_m = now.y_m;
      pose.heading_rad = now.heading_rad;
      out.send(pose);
    }
    if (due<protocol::BusTiming>(tick)) {
      protocol::BusTiming timing;
      timing.bus_voltage_v = report.bus_voltage_v;
      const std::uint32_t ticks = report.timed_ticks == 0 ? 1U : report.timed_ticks;
      timing.tick_time_us =
          static_cast<float>(report.sum_tick_cycles) / static_cast<float>(ticks) * us_per_cycle_;
      timing.tick_time_max_us = static_cast<float>(report.max_tick_cycles) * us_per_cycle_;
      timing.overrun_count = static_cast<std::uint16_t>(report.overrun_count);
      out.send(timing);
      report.max_tick_cycles = 0;
      report.sum_tick_cycles = 0;
      report.timed_ticks = 0;
    }
    if (due<protocol::DiagnosticsInput>(tick)) {
      send_diagnostics(bad_input, bus, out);
    }
  }

  static void send_diagnostics(const BadInputCounters& bad_input, const BusReport& bus, FrameSender& out) {
    protocol::DiagnosticsInput input;
    input.wrong_length_count = bad_input.wrong_length;
    input.unknown_id_count = bad_input.unknown_id;
    input.out_of_range_count = bad_input.out_of_range;
    input.other_node_count = bad_input.other_node;
    out.send(input);
    protocol::DiagnosticsProtocol protocol_counters;
    protocol_counters.stale_alive_count = bad_input.stale_alive;
    protocol_counters.wrong_state_count = bad_input.wrong_state;
    protocol_counters.hil_sequence_error_count = bad_input.hil_sequence_error;
    protocol_counters.tx_dropped_count = bad_input.tx_dropped;
    out.send(protocol_counters);
    protocol::DiagnosticsBus frame;
    frame.bus_state = static_cast<std::uint8_t>(bus_state_code(bus.state));
    frame.transmit_error_counter =
        static_cast<std::uint8_t>(bus.errors.transmit > 255 ? 255 : bus.errors.transmit);
    frame.receive_error_counter =
        static_cast<std::uint8_t>(bus.errors.receive > 255 ? 255 : bus.errors.receive);
    frame.bus_off_count = bus.bus_off_count;
    frame.received_frame_count = bus.received_frames;
    frame.sent_frame_count = bus.sent_frames;
    out.send(frame);
  }

  // Sends the heartbeat now; the periodic one follows a full period later.
  void send_heartbeat(std::uint64_t tick, const DriveStatus& status, const BadInputCounters& bad_input,
                      FrameSender& out) {
    protocol::Heartbeat frame;
    frame.state = static_cast<std::uint8_t>(status.state);
    frame.mode = static_cast<std::uint8_t>(status.mode);
    frame.fault_bits = status.faults;
    frame.alive_counter = alive_++;
    frame.voltage_saturated = status.voltage_saturated;
    frame.command_limited = status.command_limited;
    frame.hil_mode = status.sensors_over_link;
    frame.parameters_from_defaults = status.parameters_from_defaults;
    frame.motion_command_seen = status.motion_command_seen;
    frame.bad_input_total = bad_input.total();
    out.send(frame);
    have_reported_ = true;
    reported_state_ = status.state;
    reported_faults_ = status.faults;
    next_send_tick_[protocol::Heartbeat::kTelemetrySlot] =
        tick + ticks_for_ms(protocol::Heartbeat::kPeriodParameter);
  }

  [[nodiscard]] std::uint32_t ticks_for_ms(ParameterIndex index) const {
    const std::uint64_t ticks =
        static_cast<std::uint64_t>(parameters_.whole(index)) * 1000U / tick_period_us_;
    return ticks == 0 ? 1U : static_cast<std::uint32_t>(ticks);
  }

  static protocol::CanBusStateCode bus_state_code(hal::CanBusState state) {
    switch (state) {
      case hal::CanBusState::error_passive:
        return protocol::CanBusStateCode::error_passive;
      case hal::CanBusState::bus_off:
        return protocol::CanBusStateCode::bus_off;
      case hal::CanBusState::error_active:
        break;
    }
    return protocol::CanBusStateCode::error_active;
  }

  const Parameters& parameters_;
  std::uint32_t tick_period_us_;
  float us_per_cycle_;
  std::array<std::uint64_t, protocol::kTelemetrySlotCount> next_send_tick_ = staggered_telemetry_schedule();
  std::uint64_t last_round_tick_ = ~std::uint64_t{0};
  std::uint8_t alive_ = 0;
  bool have_reported_ = false;
  DriveState reported_state_ = DriveState::not_ready_to_switch_on;
  std::uint16_t reported_faults_ = 0;
};

}  // namespace kiwi::firmware
