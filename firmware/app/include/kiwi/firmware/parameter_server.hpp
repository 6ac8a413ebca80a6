// The parameter server: the drive parameters (loaded from flash at start),
// the ParameterRequest/ParameterResponse exchange over CAN, and the limits in
// SI units and ticks that the rest of the application reads from them.
#pragma once

#include <cstdint>

#include "kiwi/firmware/channel_wiring.hpp"
#include "kiwi/firmware/frame_sender.hpp"
#include "kiwi/firmware/parameter_store.hpp"
#include "kiwi/firmware/parameters.hpp"
#include "kiwi/firmware/safety_monitor.hpp"
#include "kiwi/firmware/store_job.hpp"
#include "kiwi/hal/storage.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

// What the parameters mean to the drive, at its tick rate.
struct DriveLimits {
  std::uint32_t command_timeout_ticks = 100;
  std::uint32_t first_command_timeout_ticks = 1000;
  float max_linear_speed = 0.0F;
  float max_angular_speed = 0.0F;
  float max_linear_accel = 0.0F;
  float max_angular_accel = 0.0F;
  float max_wheel_speed = 0.0F;
  float max_wheel_accel = 0.0F;
  float max_motor_voltage = 0.0F;
  float quick_stop_linear_decel = 0.0F;
  float quick_stop_angular_decel = 0.0F;
  float standstill_speed = 0.0F;
  std::uint32_t stop_limit_ticks = 0;  // the longest a ramped stop may take
  SafetyLimits safety;
};

class ParameterServer final : public StoreWriter {
 public:
  ParameterServer(hal::FlashPages& flash, std::uint32_t tick_period_us)
      : store_(flash), tick_period_us_(tick_period_us) {}

  // Loads the saved parameters (defaults without a valid record) and applies
  // them, the node id included.
  void load(FrameSender& out) {
    from_defaults_ = !store_.load(parameters_).loaded;
    apply();
    out.address(static_cast<std::uint8_t>(parameters_.whole(ParameterIndex::node_id)));
  }

  // Answers one request; true when the parameters changed (and apply now).
  // Writes are refused while the power stage is on and while a flash write
  // is pending. A save is queued on `job` and answered once it is written.
  bool serve(const protocol::ParameterRequest& message, bool power_stage_on, StoreJob& job,
             BadInputCounters& bad_input, FrameSender& out) {
    const auto operation = static_cast<protocol::ParameterOperation>(message.operation);
    const bool changes = operation != protocol::ParameterOperation::read;
    ParameterStatus status = ParameterStatus::ok;
    if (changes && (power_stage_on || job.pending())) {
      status = power_stage_on ? ParameterStatus::not_while_enabled : ParameterStatus::busy;
      count(bad_input.wrong_state);
    } else if (operation == protocol::ParameterOperation::save) {
      saving_index_ = message.index;
      job.queue(*this);
      return false;
    } else {
      status = execute(operation, message);
      if (status == ParameterStatus::unknown_index || status == ParameterStatus::out_of_range ||
          status == ParameterStatus::inconsistent) {
        count(bad_input.out_of_range);
      }
    }
    const std::uint8_t old_node_id = out.node_id();
    if (status == ParameterStatus::ok) {
      apply();
    }
    respond(message.operation, message.index, status, old_node_id, out);
    return status == ParameterStatus::ok;
  }

  // The save, in the main loop (StoreJob).
  bool write() override { return store_.save(parameters_); }

  void written(bool succeeded, FrameSender& out) override {
    from_defaults_ = from_defaults_ && !succeeded;
    respond(static_cast<std::uint8_t>(protocol::ParameterOperation::save), saving_index_,
            succeeded ? ParameterStatus::ok : ParameterStatus::storage_failed, out.node_id(), out);
  }

  [[nodiscard]] const Parameters& parameters() const { return parameters_; }
  [[nodiscard]] bool from_defaults() const { return from_defaults_; }
  [[nodiscard]] const DriveLimits& limits() const { return limits_; }
  [[nodiscard]] const ChannelWiring& wiring() const { return wiring_; }
  // The store, for the records saved beside the parameters (gain_upload.hpp).
  [[nodiscard]] ParameterStore& store() { return store_; }

  // A period parameter in ticks, at least one.
  [[nodiscard]] std::uint32_t ticks_for_ms(ParameterIndex index) const {
    const std::uint64_t ticks =
        static_cast<std::uint64_t>(parameters_.whole(index)) * 1000U / tick_period_us_;
    return ticks == 0 ? 1U : static_cast<std::uint32_t>(ticks);
  }

 private:
  ParameterStatus execute(protocol::ParameterOperation operation, const protocol::ParameterRequest& message) {
    switch (operation) {
      case protocol::ParameterOperation::read:
        return message.index < kParameterCount ? ParameterStatus::ok : ParameterStatus::unknown_index;
      case protocol::ParameterOperation::write:
        return parameters_.write(message.index, message.value_milli);
      case protocol::ParameterOperation::save:
        return ParameterStatus::ok;  // serve() queues it
      case protocol::ParameterOperation::restore_defaults:
        parameters_.restore_defaults();
        return ParameterStatus::ok;
    }
    return ParameterStatus::ok;
  }

  // From the old node id, so the host sees the answer; then the new one.
  void respond(std::uint8_t operation, std::uint8_t index, ParameterStatus status, std::uint8_t old_node_id,
               FrameSender& out) const {
    protocol::ParameterResponse response;
    response.operation = operation;
    response.index = index;
    response.status = static_cast<std::uint8_t>(status);
    response.value_milli = index < kParameterCount ? parameters_.read(index) : 0;
    const auto new_node_id = static_cast<std::uint8_t>(parameters_.whole(ParameterIndex::node_id));
    out.address(old_node_id);
    out.send(response);
    out.address(new_node_id);
  }

  void apply() {
    const Parameters& p = parameters_;
    DriveLimits& l = limits_;
    l.command_timeout_ticks = ticks_for_ms(ParameterIndex::command_timeout_ms);
    l.first_command_timeout_ticks = ticks_for_ms(ParameterIndex::first_command_timeout_ms);
    l.max_linear_speed = p.value(ParameterIndex::max_linear_speed_m_s);
    l.max_angular_speed = p.value(ParameterIndex::max_angular_speed_rad_s);
    l.max_linear_accel = p.value(ParameterIndex::max_linear_accel_m_s2);
    l.max_angular_accel = p.value(ParameterIndex::max_angular_accel_rad_s2);
    l.max_wheel_speed = p.value(ParameterIndex::max_wheel_speed_rad_s);
    l.max_wheel_accel = p.value(ParameterIndex::max_wheel_accel_rad_s2);
    l.max_motor_voltage = p.value(ParameterIndex::max_motor_voltage_v);
    l.quick_stop_linear_decel = p.value(ParameterIndex::quick_stop_linear_decel_m_s2);
    l.quick_stop_angular_decel = p.value(ParameterIndex::quick_stop_angular_decel_rad_s2);
    l.standstill_speed = p.value(ParameterIndex::standstill_speed_rad_s);
    l.safety.over_current_a = p.value(ParameterIndex::over_current_a);
    l.safety.over_current_ticks = ticks_for_ms(ParameterIndex::over_current_trip_ms);
    l.safety.stall_voltage_v = p.value(ParameterIndex::stall_voltage_v);
    l.safety.stall_speed_rad_s = p.value(ParameterIndex::stall_speed_rad_s);
    l.safety.stall_ticks = ticks_for_ms(ParameterIndex::stall_time_ms);
    l.safety.innovation_limit_rad = p.value(ParameterIndex::innovation_limit_rad);
    l.safety.innovation_ticks = ticks_for_ms(ParameterIndex::innovation_trip_ms);
    l.safety.bus_under_voltage_v = p.value(ParameterIndex::bus_under_voltage_v);
    l.safety.bus_over_voltage_v = p.value(ParameterIndex::bus_over_voltage_v);
    l.safety.bus_voltage_ticks = ticks_for_ms(ParameterIndex::bus_voltage_trip_ms);
    l.safety.overrun_trip_count = p.whole(ParameterIndex::overrun_trip_count);
    // A stop gets the time the slowest ramp needs from full speed, plus a second.
    const float linear_s =
        l.max_linear_speed /
        (l.max_linear_accel < l.quick_stop_linear_decel ? l.max_linear_accel : l.quick_stop_linear_decel);
    const float wheel_s = l.max_wheel_speed / l.max_wheel_accel;
    const float ramp_s = (linear_s > wheel_s ? linear_s : wheel_s) + 1.0F;
    const float tick_period_s = static_cast<float>(tick_period_us_) * 1e-6F;
    l.stop_limit_ticks = static_cast<std::uint32_t>(ramp_s / tick_period_s);
    wiring_ = ChannelWiring(p);
  }

  Parameters parameters_;
  ParameterStore store_;
  std::uint8_t saving_index_ = 0;  // the index the save request named, echoed in its answer
  std::uint32_t tick_period_us_;
  bool from_defaults_ = true;
  DriveLimits limits_;
  ChannelWiring wiring_;
};

}  // namespace kiwi::firmware
