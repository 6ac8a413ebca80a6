// The frame dispatcher: CAN in. Programs the acceptance filters, supervises
// bus-off recovery, decodes each received frame and hands it to the drive,
// counting every frame it cannot use (unknown id, other node, wrong length,
// out of range, a frame only a drive sends, sensor frames without a link).
#pragma once

#include <concepts>
#include <cstdint>

#include "kiwi/firmware/frame_sender.hpp"
#include "kiwi/firmware/motion_limits.hpp"
#include "kiwi/hal/can.hpp"
#include "kiwi/protocol/codec.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

// What the drive does with a decoded frame; each returns false when it
// refused the frame (and counted why).
template <typename R>
concept FrameReceiver = requires(R& r, const protocol::StateCommand& state,
                                 const protocol::ParameterRequest& request, protocol::DriveMode mode,
                                 const Vector3f& value, std::uint8_t alive,
                                 const protocol::CaptureRequest& capture,
                                 const protocol::GainUploadRequest& gain_request,
                                 const protocol::GainUploadData& gain_data) {
  r.on_emergency_stop();
  { r.on_state_command(state) } -> std::same_as<bool>;
  { r.on_motion_command(mode, value, alive) } -> std::same_as<bool>;
  { r.on_parameter_request(request) } -> std::same_as<bool>;
  { r.on_capture_request(capture) } -> std::same_as<bool>;
  { r.on_gain_upload_request(gain_request) } -> std::same_as<bool>;
  { r.on_gain_upload_data(gain_data) } -> std::same_as<bool>;
};

class FrameDispatcher {
 public:
  FrameDispatcher(hal::CanBus& can, BadInputCounters& bad_input) : can_(can), bad_input_(bad_input) {}

  void program_filters() {
    // The drive's acceptance filters of protocol.json; a controller with too
    // few filter banks takes everything and the dispatcher sorts it out.
    if (!can_.set_filters(protocol::kDriveAcceptanceFilters, protocol::kDriveFilterCount)) {
      static constexpr hal::CanFilter kAcceptAll[] = {{0x000, 0x000}};
      can_.set_filters(kAcceptAll, 1);
    }
  }

  // Starts bus-off recovery once per bus-off, then handles up to max_frames
  // received frames addressed to node_id.
  template <FrameReceiver Receiver>
  void poll(Receiver& receiver, std::uint8_t node_id, std::uint32_t max_frames) {
    const bool bus_off = can_.state() == hal::CanBusState::bus_off;
    if (bus_off && !was_bus_off_) {
      bus_off_count_ = static_cast<std::uint8_t>(bus_off_count_ + 1U);
      can_.request_recovery();
    }
    was_bus_off_ = bus_off;
    hal::CanFrame frame;
    for (std::uint32_t i = 0; i < max_frames && can_.receive(frame); ++i) {
      received_frames_ = static_cast<std::uint16_t>(received_frames_ + 1U);
      dispatch(receiver, node_id, frame);
    }
  }

  // Frames a sensor link took off the bus before they reached the dispatcher.
  void add_received(std::uint16_t frames) {
    received_frames_ = static_cast<std::uint16_t>(received_frames_ + frames);
  }

  [[nodiscard]] std::uint8_t bus_off_count() const { return bus_off_count_; }
  [[nodiscard]] std::uint16_t received_frames() const { return received_frames_; }

 private:
  template <typename Receiver>
  void dispatch(Receiver& receiver, std::uint8_t node_id, const hal::CanFrame& frame) {
    protocol::MessageKind kind{};
    if (!protocol::kind_from_id(frame.id, kind)) {
      count(bad_input_.unknown_id);
      return;
    }
    if (protocol::node_id_of(frame.id) != node_id) {
      count(bad_input_.other_node);
      return;
    }
    switch (kind) {
      case protocol::MessageKind::emergency_stop:
        return receive<protocol::EmergencyStop>(frame, [&](const auto&) {
          receiver.on_emergency_stop();
          return true;
        });
      case protocol::MessageKind::state_command:
        return receive<protocol::StateCommand>(frame,
                                               [&](const auto& m) { return receiver.on_state_command(m); });
      case protocol::MessageKind::twist_command:
        return receive<protocol::TwistCommand>(frame, [&](const auto& m) {
          return receiver.on_motion_command(protocol::DriveMode::twist,
                                            Vector3f(m.xi_dot_m_s, m.eta_dot_m_s, m.omega_rad_s),
                                            m.alive_counter);
        });
      case protocol::MessageKind::wheel_speed_command:
        return receive<protocol::WheelSpeedCommand>(frame, [&](const auto& m) {
          return receiver.on_motion_command(
              protocol::DriveMode::wheel_speed,
              Vector3f(m.wheel_speed_1_rad_s, m.wheel_speed_2_rad_s, m.wheel_speed_3_rad_s), m.alive_counter);
        });
      case protocol::MessageKind::voltage_command:
        return receive<protocol::VoltageCommand>(frame, [&](const auto& m) {
          return receiver.on_motion_command(protocol::DriveMode::open_loop_voltage,
                                            Vector3f(m.voltage_1_v, m.voltage_2_v, m.voltage_3_v),
                                            m.alive_counter);
        });
      case protocol::MessageKind::hil_sensor_encoders:
        return receive<protocol::HilSensorEncoders>(frame, [this](const auto&) { return no_sensor_link(); });
      case protocol::MessageKind::hil_sensor_analog:
        return receive<protocol::HilSensorAnalog>(frame, [this](const auto&) { return no_sensor_link(); });
      case protocol::MessageKind::parameter_request:
        return receive<protocol::ParameterRequest>(
            frame, [&](const auto& m) { return receiver.on_parameter_request(m); });
      case protocol::MessageKind::capture_request:
        return receive<protocol::CaptureRequest>(
            frame, [&](const auto& m) { return receiver.on_capture_request(m); });
      case protocol::MessageKind::gain_upload_request:
        return receive<protocol::GainUploadRequest>(
            frame, [&](const auto& m) { return receiver.on_gain_upload_request(m); });
      case protocol::MessageKind::gain_upload_data:
        return receive<protocol::GainUploadData>(
            frame, [&](const auto& m) { return receiver.on_gain_upload_data(m); });
      default:
        // A frame only drives send, with our node id: another drive shares it.
        count(bad_input_.other_node);
        return;
    }
  }

  // Decodes, counts what is malformed, and hands the rest to handler.
  template <typename Message, typename Handler>
  void receive(const hal::CanFrame& frame, Handler&& handler) {
    Message message{};
    switch (protocol::decode(frame, message)) {
      case protocol::DecodeStatus::wrong_length:
        count(bad_input_.wrong_length);
        return;
      case protocol::DecodeStatus::out_of_range:
        count(bad_input_.out_of_range);
        return;
      case protocol::DecodeStatus::ok:
        break;
    }
    handler(message);
  }

  // Sensor frames reach the application only on a board without a sensor
  // link (a HIL board takes its own off the bus).
  bool no_sensor_link() {
    count(bad_input_.wrong_state);
    return false;
  }

  hal::CanBus& can_;
  BadInputCounters& bad_input_;
  std::uint16_t received_frames_ = 0;
  std::uint8_t bus_off_count_ = 0;
  bool was_bus_off_ = false;
};

}  // namespace kiwi::firmware
