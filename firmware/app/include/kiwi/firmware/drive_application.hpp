// The drive application: one control tick (sensors -> controller -> PWM),
// the CiA 402 state machine, the safety reactions, odometry, parameters and
// the CAN protocol, wired to a board through the HAL interfaces.
//
// Templated on the controller, which needs only the shape of the control
// contract (control/include/kiwi/control/drive_controller.hpp):
//   void reset();
//   void set_twist_command(const Eigen::Matrix<S, 3, 1>& twist);
//   Output step(const Input& in);   // Input/Output with the contract's fields
// and optionally `bool select_gain_set(std::size_t)`. So DriveController<float>,
// PerWheelPiController<float>, a fixed-point controller or a test fake plug in.
//
// Threading: on_tick() and poll_can() share state without locks and must not
// preempt each other. Call both from one context: e.g. the tick interrupt runs
// on_tick() then poll_can(), or a main loop runs poll_can() and calls on_tick()
// when the tick is due (a host process does that; in lock-step HIL it calls
// on_tick() when hil_sample_pending()).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "kiwi/control/current_offset.hpp"
#include "kiwi/firmware/motion_limits.hpp"
#include "kiwi/firmware/odometry.hpp"
#include "kiwi/firmware/parameter_store.hpp"
#include "kiwi/firmware/parameters.hpp"
#include "kiwi/firmware/safety_monitor.hpp"
#include "kiwi/firmware/state_machine.hpp"
#include "kiwi/hal/board.hpp"
#include "kiwi/model/kinematics.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

// The argument and result types of Controller::step, so the application
// depends on the contract's shape and not on a particular header.
template <typename Member>
struct StepSignature;
template <typename C, typename R, typename A>
struct StepSignature<R (C::*)(const A&)> {
  using Input = A;
  using Output = R;
};
template <typename C, typename R, typename A>
struct StepSignature<R (C::*)(const A&) noexcept> {
  using Input = A;
  using Output = R;
};

// Bad-input counters, wrapping at 2^16 like their CAN signals.
struct BadInputCounters {
  std::uint16_t wrong_length = 0;
  std::uint16_t unknown_id = 0;
  std::uint16_t out_of_range = 0;
  std::uint16_t other_node = 0;
  std::uint16_t stale_alive = 0;
  std::uint16_t wrong_state = 0;
  std::uint16_t hil_sequence_error = 0;
  std::uint16_t tx_dropped = 0;

  [[nodiscard]] std::uint16_t total() const {
    return static_cast<std::uint16_t>(wrong_length + unknown_id + out_of_range + other_node + stale_alive +
                                      wrong_state + hil_sequence_error + tx_dropped);
  }
};

inline void count(std::uint16_t& counter) {
  counter = static_cast<std::uint16_t>(counter + 1U);
}

struct AppConfig {
  model::Geometry geometry;                   // for the twist estimate, wheel-speed mode and odometry
  float encoder_counts_per_wheel_rev = 0.0F;  // quadrature counts per wheel revolution
  std::uint32_t tick_period_us = 1000;        // must match the controller's sample time
  std::uint32_t cycles_per_us = 1;            // rate of MonotonicClock::cycle_count
  bool hil_mode = false;                      // sensors and actuators over CAN instead of the HAL
  std::uint32_t watchdog_timeout_ms = 0;      // 0: the application does not start the watchdog
  std::uint32_t max_frames_per_poll = 32;     // bounds the time one poll_can() takes
  // Motor constants at the wheel for the current-sense plausibility checks
  // (open circuit, current-sense offset); 0 switches those checks off.
  float motor_back_emf_v_per_rad_s = 0.0F;  // back-EMF per wheel rad/s
  float motor_resistance_ohm = 0.0F;        // winding + bridge resistance
};

template <typename Controller>
class DriveApplication final : public hal::TickHandler {
  using Signature = StepSignature<decltype(&Controller::step)>;
  using Input = typename Signature::Input;
  using Output = typename Signature::Output;

 public:
  using Scalar = std::remove_cv_t<std::remove_reference_t<decltype(std::declval<Input&>().bus_voltage_v)>>;
  using Vector = Eigen::Matrix<Scalar, 3, 1>;

  DriveApplication(const hal::Board& board, Controller& controller, const AppConfig& config)
      : board_(board),
        controller_(controller),
        config_(config),
        store_(board.flash),
        wheel_from_twist_(model::wheel_speeds_from_twist_matrix<float>(config.geometry)),
        twist_from_wheel_(model::robot_twist_from_wheels_matrix<float>(config.geometry)),
        odometry_(config.geometry,
                  config.encoder_counts_per_wheel_rev > 0.0F
                      ? 6.283185307179586 / static_cast<double>(config.encoder_counts_per_wheel_rev)
                      : 0.0,
                  kOdometryBatchUs / (config.tick_period_us == 0 ? 1U : config.tick_period_us)),
        tick_period_s_(static_cast<float>(config.tick_period_us) * 1e-6F),
        rad_per_count_(config.encoder_counts_per_wheel_rev > 0.0F
                           ? 6.28318530717958647692F / config.encoder_counts_per_wheel_rev
                           : 0.0F) {}

  // Loads the parameters, programs the CAN filters, puts the outputs in a safe
  // state and finishes initialisation (state switch on disabled). Does not
  // start the tick: start() does, or the board calls on_tick() itself.
  void begin() {
    parameters_from_defaults_ = !store_.load(parameters_).loaded;
    apply_parameters();
    program_filters();
    outputs_off(hal::BridgeMode::coast);
    if (!config_.hil_mode) {
      previous_counts_ = board_.encoders.counts();
      have_previous_counts_ = true;
    }
    if (config_.watchdog_timeout_ms > 0) {
      board_.watchdog.start(config_.watchdog_timeout_ms);
    }
    state_machine_.initialised();
  }

  void start() {
    begin();
    board_.tick.start(config_.tick_period_us, *this);
  }

  // One control period.
  void on_tick() override {
    const std::uint32_t start_cycles = board_.clock.cycle_count();
    ++tick_count_;
    if (config_.watchdog_timeout_ms > 0) {
      board_.watchdog.kick();
    }
    Sensors sensors;
    if (read_sensors(sensors)) {
      control(sensors);
    }
    finish_tick(start_cycles);
  }

  // Handles up to max_frames_per_poll received frames and sends what is due.
  void poll_can() {
    supervise_bus();
    hal::CanFrame frame;
    for (std::uint32_t i = 0; i < config_.max_frames_per_poll && board_.can.receive(frame); ++i) {
      received_frames_ = static_cast<std::uint16_t>(received_frames_ + 1U);
      handle_frame(frame);
    }
    send_telemetry();
    // A state or fault change is reported at once (CiA 402 drives send the
    // statusword on change), not at the next heartbeat period.
    if (heartbeat_stale()) {
      send_heartbeat();
    }
  }

  // HIL: a complete sensor sample is waiting for on_tick().
  [[nodiscard]] bool hil_sample_pending() const { return hil_.pending; }

  [[nodiscard]] DriveState state() const { return state_machine_.state(); }
  [[nodiscard]] std::uint16_t faults() const { return state_machine_.faults(); }
  [[nodiscard]] protocol::DriveMode mode() const { return mode_; }
  [[nodiscard]] const Parameters& parameters() const { return parameters_; }
  [[nodiscard]] bool parameters_from_defaults() const { return parameters_from_defaults_; }
  [[nodiscard]] const BadInputCounters& bad_input() const { return bad_input_; }
  [[nodiscard]] std::uint8_t node_id() const { return node_id_; }
  [[nodiscard]] std::uint64_t tick_count() const { return tick_count_; }
  [[nodiscard]] std::uint32_t overrun_count() const { return overrun_count_; }
  [[nodiscard]] float last_tick_time_us() const { return last_tick_time_us_; }
  [[nodiscard]] Pose pose() const { return odometry_.pose(); }
  [[nodiscard]] const Vector3f& applied_voltage_v() const { return applied_voltage_v_; }
  [[nodiscard]] const Vector3f& wheel_speed_estimate_rad_s() const { return wheel_speed_rad_s_; }
  [[nodiscard]] const Vector3f& twist_estimate() const { return twist_estimate_; }
  [[nodiscard]] const Vector3f& motion_reference() const { return reference_; }
  [[nodiscard]] const control::CurrentOffsetEstimator<float>& current_offset() const {
    return current_offset_;
  }

 private:
  enum class StopKind : std::uint8_t { none, controlled, immediate };

  struct Sensors {
    std::array<std::uint16_t, 3> counts{};
    Vector3f current_a = Vector3f::Zero();
    bool currents_valid = false;
    float bus_voltage_v = 0.0F;
    bool driver_fault = false;
    std::uint8_t sequence = 0;
  };

  struct HilState {
    protocol::HilSensorEncoders encoders{};
    protocol::HilSensorAnalog analog{};
    bool have_encoders = false;
    bool have_analog = false;
    Sensors sample{};
    bool pending = false;
    bool have_last_sequence = false;
    std::uint8_t last_sequence = 0;
    std::uint32_t ticks_without_sample = 0;
    hal::CanFrame answer{};  // the last HilActuator frame, for retransmitted samples
    bool have_answer = false;
    std::uint8_t answered_sequence = 0;
  };

  // Faults after which the motors must not be driven any more (the rest stop on a ramp).
  static constexpr std::uint16_t kControlledStopFaults =
      protocol::fault::command_timeout | protocol::fault::emergency_stop;

  // ------------------------------------------------------------------ tick

  bool read_sensors(Sensors& sensors) {
    if (config_.hil_mode) {
      if (!hil_.pending) {
        // No new sample: nothing to control with. Only time moves on.
        ++hil_.ticks_without_sample;
        if (state_machine_.power_stage_on() && hil_.ticks_without_sample >= timeout_ticks_) {
          raise_faults(protocol::fault::hil_sensor_lost);
        }
        if (state_machine_.state() == DriveState::fault_reaction_active &&
            stop_kind_ == StopKind::immediate) {
          // Nothing is driven without samples: the reaction is complete (else
          // it would wait for a sample that may never come).
          state_machine_.fault_reaction_complete();
        }
        return false;
      }
      hil_.pending = false;
      hil_.ticks_without_sample = 0;
      sensors = hil_.sample;
      return true;
    }
    sensors.counts = board_.encoders.counts();
    const hal::AnalogSample analog = board_.analog.latest();
    sensors.current_a =
        Vector3f(analog.motor_current_a[0], analog.motor_current_a[1], analog.motor_current_a[2]);
    sensors.currents_valid = analog.current_sensing_available;
    sensors.bus_voltage_v = analog.bus_voltage_v;
    sensors.driver_fault = board_.driver.fault_asserted();
    return true;
  }

  void control(const Sensors& sensors) {
    // Encoder increments from wrapping counters (int16 difference).
    std::array<std::int16_t, 3> delta_counts{};
    Vector3f increment_rad = Vector3f::Zero();
    const bool have_counts_before = have_previous_counts_;
    if (have_previous_counts_) {
      for (std::size_t w = 0; w < 3; ++w) {
        delta_counts[w] =
            static_cast<std::int16_t>(static_cast<std::uint16_t>(sensors.counts[w] - previous_counts_[w]));
        increment_rad(static_cast<Eigen::Index>(w)) = static_cast<float>(delta_counts[w]) * rad_per_count_;
      }
    }
    previous_counts_ = sensors.counts;
    have_previous_counts_ = true;
    bus_voltage_v_ = sensors.bus_voltage_v;

    std::uint16_t tripped = 0;
    if (!sensors.current_a.allFinite() || !std::isfinite(sensors.bus_voltage_v)) {
      tripped |= protocol::fault::non_finite;
    }

    // Command timeout: only while following commands. Until the first motion
    // frame after enabling the drive holds zero for the longer first-command
    // window, so a commander may wait for the heartbeat before it streams.
    if (state_machine_.motion_allowed()) {
      ++ticks_since_command_;
      if (ticks_since_command_ > (motion_command_seen_ ? timeout_ticks_ : first_command_timeout_ticks_)) {
        tripped |= protocol::fault::command_timeout;
      }
    }
    raise_faults(tripped);
    tripped = 0;

    // Offset-corrected currents for the observer and the telemetry; the
    // safety checks below see the raw readings (an offset too large to learn
    // away is the current-sense fault).
    Vector3f current_a = sensors.current_a;
    current_offset_.correct(current_a);

    update_reference();

    // Controller or open loop, while the power stage is on.
    Vector3f voltage_v = Vector3f::Zero();
    Vector3f speed_rad_s = increment_rad / tick_period_s_;
    Vector3f estimated_current_a = Vector3f::Zero();
    Vector3f innovation_rad = Vector3f::Zero();
    bool stepped = false;
    bool saturated = false;
    const bool drive_motors = state_machine_.power_stage_on() && stop_kind_ != StopKind::immediate;
    if (drive_motors && mode_ == protocol::DriveMode::open_loop_voltage) {
      voltage_v = reference_;
    } else if (drive_motors) {
      const Vector3f twist =
          mode_ == protocol::DriveMode::wheel_speed ? Vector3f(twist_from_wheel_ * reference_) : reference_;
      controller_.set_twist_command(twist.template cast<Scalar>());
      Input input{};
      input.wheel_angle_increment_rad = increment_rad.template cast<Scalar>();
      input.motor_current_a = current_a.template cast<Scalar>();
      input.currents_valid = sensors.currents_valid;
      input.bus_voltage_v = static_cast<Scalar>(sensors.bus_voltage_v);
      const Output output = controller_.step(input);
      voltage_v = output.voltage_v.template cast<float>();
      speed_rad_s = output.estimated_wheel_speed_rad_s.template cast<float>();
      estimated_current_a = output.estimated_current_a.template cast<float>();
      innovation_rad = output.angle_innovation_rad.template cast<float>();
      saturated = output.voltage_saturated;
      stepped = true;
      if (!voltage_v.allFinite() || !speed_rad_s.allFinite() || !estimated_current_a.allFinite() ||
          !innovation_rad.allFinite()) {
        tripped |= protocol::fault::non_finite;
      }
    }

    // Duties from the measured bus voltage.
    std::array<float, 3> duty{};
    Vector3f applied_v = Vector3f::Zero();
    if (drive_motors && sensors.bus_voltage_v > kMinimumBusVoltageV && voltage_v.allFinite()) {
      for (int w = 0; w < 3; ++w) {
        float d = voltage_v(w) / sensors.bus_voltage_v;
        if (d > 1.0F || d < -1.0F) {
          d = d > 1.0F ? 1.0F : -1.0F;
          saturated = true;
        }
        duty[static_cast<std::size_t>(w)] = d;
        applied_v(w) = d * sensors.bus_voltage_v;
      }
    }

    // Safety checks on what this tick saw.
    SafetySample sample;
    const Vector3f current_for_checks = sensors.currents_valid ? sensors.current_a : estimated_current_a;
    for (int w = 0; w < 3; ++w) {
      const auto i = static_cast<std::size_t>(w);
      sample.motor_current_a[i] = current_for_checks(w);
      sample.motor_voltage_v[i] = applied_v(w);
      sample.wheel_speed_rad_s[i] = speed_rad_s(w);
      sample.angle_innovation_rad[i] = innovation_rad(w);
    }
    sample.innovation_valid = stepped;
    sample.bus_voltage_v = sensors.bus_voltage_v;
    sample.power_stage_on = drive_motors;
    sample.tick_overran = last_tick_overran_;
    sample.driver_fault = sensors.driver_fault;
    // The current this tick measured flowed during the previous period, under
    // the bridge mode and voltages written last tick and the period's mean
    // speed (the encoder increment).
    sample.currents_measured = sensors.currents_valid;
    sample.winding_valid =
        last_bridge_ == hal::BridgeMode::drive && have_motor_constants() && sensors.current_a.allFinite();
    sample.encoders_valid = have_counts_before;
    for (int w = 0; w < 3; ++w) {
      const auto i = static_cast<std::size_t>(w);
      const float encoder_speed_rad_s = increment_rad(w) / tick_period_s_;
      const float back_emf_v = config_.motor_back_emf_v_per_rad_s * encoder_speed_rad_s;
      sample.encoder_speed_rad_s[i] = encoder_speed_rad_s;
      sample.winding_voltage_v[i] = applied_voltage_v_(w) - back_emf_v;
      sample.winding_drop_v[i] = config_.motor_resistance_ohm * sensors.current_a(w);
      // Without motor constants only a wheel at rest is known to be currentless.
      const bool diodes_block = have_motor_constants() ? std::fabs(back_emf_v) < 0.5F * sensors.bus_voltage_v
                                                       : std::fabs(encoder_speed_rad_s) < standstill_speed_;
      sample.currentless[i] = last_bridge_ == hal::BridgeMode::coast && diodes_block;
    }
    tripped |= safety_.check(sample, safety_limits_);
    raise_faults(tripped);
    learn_current_offsets(sample, sensors);

    // A fault that must stop the motors now also stops them in this tick.
    const bool still_driving = state_machine_.power_stage_on() && stop_kind_ != StopKind::immediate;
    if (!still_driving) {
      duty = {};
      applied_v.setZero();
    }
    const hal::BridgeMode bridge = still_driving ? hal::BridgeMode::drive : resting_bridge_mode();
    write_outputs(duty, bridge, sensors.sequence);

    // Telemetry values and odometry.
    applied_voltage_v_ = applied_v;
    voltage_saturated_ = saturated && still_driving;
    if (speed_rad_s.allFinite()) {
      wheel_speed_rad_s_ = speed_rad_s;
      twist_estimate_ = twist_from_wheel_ * speed_rad_s;
    }
    motor_current_a_ = sensors.currents_valid ? current_a : estimated_current_a;
    odometry_.add(delta_counts);

    complete_stops(speed_rad_s);
  }

  void learn_current_offsets(const SafetySample& sample, const Sensors& sensors) {
    for (std::size_t w = 0; w < 3; ++w) {
      const float reading_a = sensors.current_a(static_cast<Eigen::Index>(w));
      if (sample.currents_measured && sample.currentless[w] && std::isfinite(reading_a)) {
        current_offset_.add_currentless_sample(w, reading_a);
      } else {
        current_offset_.restart_block(w);
      }
    }
  }

  // The motion reference of this tick: towards the command while enabled, a
  // ramp to zero during quick stop and controlled fault reactions.
  void update_reference() {
    const DriveState state = state_machine_.state();
    const bool stopping = state == DriveState::quick_stop_active ||
                          (state == DriveState::fault_reaction_active && stop_kind_ == StopKind::controlled);
    if (!state_machine_.power_stage_on()) {
      reference_.setZero();
      return;
    }
    const bool quick = state == DriveState::quick_stop_active ||
                       (state_machine_.faults() & protocol::fault::emergency_stop) != 0;
    const Vector3f target = stopping ? Vector3f::Zero() : target_;
    switch (mode_) {
      case protocol::DriveMode::twist:
        reference_ = ramp_twist(reference_, target,
                                (quick ? quick_stop_linear_decel_ : max_linear_accel_) * tick_period_s_,
                                (quick ? quick_stop_angular_decel_ : max_angular_accel_) * tick_period_s_);
        break;
      case protocol::DriveMode::wheel_speed: {
        // Quick stops decelerate the wheels as fast as the quick-stop linear
        // deceleration allows at the wheel rim.
        const float accel =
            quick ? quick_stop_linear_decel_ / static_cast<float>(config_.geometry.wheel_radius_m)
                  : max_wheel_accel_;
        reference_ = ramp_each(reference_, target, accel * tick_period_s_);
        break;
      }
      case protocol::DriveMode::open_loop_voltage:
        reference_ = target;  // identification wants steps; stops are immediate
        break;
    }
  }

  // Ends quick stops and controlled fault reactions at standstill (or after
  // kStopGraceTicks more, so a robot that keeps rolling still ends up braked).
  void complete_stops(const Vector3f& speed_rad_s) {
    const DriveState state = state_machine_.state();
    if (state == DriveState::fault_reaction_active && stop_kind_ == StopKind::immediate) {
      state_machine_.fault_reaction_complete();
      return;
    }
    const bool stopping = state == DriveState::quick_stop_active ||
                          (state == DriveState::fault_reaction_active && stop_kind_ == StopKind::controlled);
    if (!stopping) {
      stop_ticks_ = 0;
      return;
    }
    ++stop_ticks_;
    const bool at_rest = reference_.isZero(0.0F) && speed_rad_s.allFinite() &&
                         speed_rad_s.cwiseAbs().maxCoeff() < standstill_speed_;
    if (at_rest || stop_ticks_ > stop_limit_ticks_) {
      if (state == DriveState::quick_stop_active) {
        state_machine_.quick_stop_complete();
      } else {
        state_machine_.fault_reaction_complete();
      }
      stop_ticks_ = 0;
    }
  }

  void finish_tick(std::uint32_t start_cycles) {
    const std::uint32_t cycles = board_.clock.cycle_count() - start_cycles;
    last_tick_time_us_ = static_cast<float>(cycles) / static_cast<float>(config_.cycles_per_us);
    if (last_tick_time_us_ > max_tick_time_us_) {
      max_tick_time_us_ = last_tick_time_us_;
    }
    last_tick_overran_ = cycles > config_.tick_period_us * config_.cycles_per_us;
    if (last_tick_overran_) {
      ++overrun_count_;
    }
  }

  hal::BridgeMode resting_bridge_mode() const {
    // Hold (brake) after a controlled stop into fault; coast otherwise.
    return state_machine_.state() == DriveState::fault && stop_kind_ == StopKind::controlled
               ? hal::BridgeMode::brake
               : hal::BridgeMode::coast;
  }

  [[nodiscard]] bool have_motor_constants() const {
    return config_.motor_back_emf_v_per_rad_s > 0.0F && config_.motor_resistance_ohm > 0.0F;
  }

  void write_outputs(const std::array<float, 3>& duty, hal::BridgeMode bridge, std::uint8_t sequence) {
    last_bridge_ = bridge;
    if (config_.hil_mode) {
      protocol::HilActuator actuator;
      actuator.duty_1 = duty[0];
      actuator.duty_2 = duty[1];
      actuator.duty_3 = duty[2];
      actuator.bridge_mode = static_cast<std::uint8_t>(bridge_code(bridge));
      actuator.sequence = sequence;
      protocol::encode(actuator, node_id_, hil_.answer);
      hil_.have_answer = true;
      hil_.answered_sequence = sequence;
      send_frame(hil_.answer);
      return;
    }
    board_.pwm.set_duties(duty);
    if (board_.pwm.mode() != bridge) {
      board_.pwm.set_mode(bridge);
    }
    board_.driver.set_enable(bridge != hal::BridgeMode::coast);
  }

  void outputs_off(hal::BridgeMode bridge) {
    last_bridge_ = bridge;
    board_.pwm.set_duties({});
    board_.pwm.set_mode(bridge);
    board_.driver.set_enable(false);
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

  void raise_faults(std::uint16_t bits) {
    if (bits == 0) {
      return;
    }
    const DriveState before = state_machine_.state();
    const bool was_driving = state_machine_.power_stage_on() && stop_kind_ != StopKind::immediate;
    state_machine_.raise_fault(bits);
    if ((bits & ~kControlledStopFaults) != 0 || !was_driving) {
      stop_kind_ = StopKind::immediate;
    } else if (before != DriveState::fault_reaction_active && before != DriveState::fault) {
      stop_kind_ = StopKind::controlled;
      stop_ticks_ = 0;
    }
    if (stop_kind_ == StopKind::immediate && state_machine_.state() == DriveState::fault_reaction_active &&
        before != DriveState::fault_reaction_active) {
      // Nothing to ramp down: the next tick completes the reaction with the bridges off.
      stop_ticks_ = 0;
    }
    if (config_.hil_mode && stop_kind_ == StopKind::immediate && hil_.have_answer) {
      // A retransmitted sample must not get the duties answered before the fault.
      protocol::HilActuator actuator;
      actuator.bridge_mode = static_cast<std::uint8_t>(bridge_code(hal::BridgeMode::coast));
      actuator.sequence = hil_.answered_sequence;
      protocol::encode(actuator, node_id_, hil_.answer);
    }
  }

  // ------------------------------------------------------------------ CAN in

  void handle_frame(const hal::CanFrame& frame) {
    protocol::MessageKind kind{};
    if (!protocol::kind_from_id(frame.id, kind)) {
      count(bad_input_.unknown_id);
      return;
    }
    if (protocol::node_id_of(frame.id) != node_id_) {
      count(bad_input_.other_node);
      return;
    }
    switch (kind) {
      case protocol::MessageKind::emergency_stop:
        return receive<protocol::EmergencyStop>(frame, [this](const auto&) {
          raise_faults(protocol::fault::emergency_stop);
          return true;
        });
      case protocol::MessageKind::state_command:
        return receive<protocol::StateCommand>(frame, [this](const auto& m) { return on_state_command(m); });
      case protocol::MessageKind::twist_command:
        return receive<protocol::TwistCommand>(frame, [this](const auto& m) {
          return on_motion_command(protocol::DriveMode::twist,
                                   Vector3f(m.xi_dot_m_s, m.eta_dot_m_s, m.omega_rad_s), m.alive_counter);
        });
      case protocol::MessageKind::wheel_speed_command:
        return receive<protocol::WheelSpeedCommand>(frame, [this](const auto& m) {
          return on_motion_command(
              protocol::DriveMode::wheel_speed,
              Vector3f(m.wheel_speed_1_rad_s, m.wheel_speed_2_rad_s, m.wheel_speed_3_rad_s), m.alive_counter);
        });
      case protocol::MessageKind::voltage_command:
        return receive<protocol::VoltageCommand>(frame, [this](const auto& m) {
          return on_motion_command(protocol::DriveMode::open_loop_voltage,
                                   Vector3f(m.voltage_1_v, m.voltage_2_v, m.voltage_3_v), m.alive_counter);
        });
      case protocol::MessageKind::hil_sensor_encoders:
        return receive<protocol::HilSensorEncoders>(frame,
                                                    [this](const auto& m) { return on_hil_encoders(m); });
      case protocol::MessageKind::hil_sensor_analog:
        return receive<protocol::HilSensorAnalog>(frame, [this](const auto& m) { return on_hil_analog(m); });
      case protocol::MessageKind::parameter_request:
        return receive<protocol::ParameterRequest>(frame,
                                                   [this](const auto& m) { return on_parameter_request(m); });
      default:
        // A frame only drives send, with our node id: another drive shares it.
        count(bad_input_.other_node);
        return;
    }
  }

  // Decodes, counts what is malformed, and hands the rest to handler, which
  // returns false when it refused the frame (and counted why).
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

  bool on_state_command(const protocol::StateCommand& message) {
    const auto command = static_cast<StateCommandCode>(message.command);
    const DriveState before = state_machine_.state();
    if (command == StateCommandCode::enable_operation && before == DriveState::switched_on &&
        !prepare_enable(static_cast<protocol::DriveMode>(message.mode))) {
      count(bad_input_.wrong_state);
      return false;
    }
    if (command == StateCommandCode::enable_operation && before == DriveState::operation_enabled &&
        static_cast<protocol::DriveMode>(message.mode) != mode_) {
      count(bad_input_.wrong_state);  // change modes through switched on
      return false;
    }
    const RequestResult result = state_machine_.request(command);
    if (result == RequestResult::refused) {
      count(bad_input_.wrong_state);
      return false;
    }
    if (result == RequestResult::applied && before == DriveState::fault) {
      // Fault reset: every trip timer starts again.
      safety_.reset();
      stop_kind_ = StopKind::none;
      hil_.ticks_without_sample = 0;
    }
    if (!state_machine_.power_stage_on()) {
      reference_.setZero();
      target_.setZero();
    }
    return true;
  }

  // Before transition 4: gain set, fresh controller, zero reference, timer.
  bool prepare_enable(protocol::DriveMode mode) {
    const auto gain_set = static_cast<std::size_t>(parameters_.whole(ParameterIndex::gain_set));
    if constexpr (requires(Controller & c) { c.select_gain_set(std::size_t{}); }) {
      if (!controller_.select_gain_set(gain_set)) {
        return false;
      }
    } else if (gain_set != 0) {
      return false;  // this controller has one gain set
    }
    mode_ = mode;
    controller_.reset();
    reference_.setZero();
    target_.setZero();
    have_alive_ = false;
    motion_command_seen_ = false;
    ticks_since_command_ = 0;
    stop_kind_ = StopKind::none;
    hil_.ticks_without_sample = 0;
    return true;
  }

  bool on_motion_command(protocol::DriveMode mode, Vector3f value, std::uint8_t alive) {
    if (!state_machine_.motion_allowed() || mode != mode_) {
      count(bad_input_.wrong_state);
      return false;
    }
    if (have_alive_) {
      const auto advance = static_cast<std::uint8_t>(alive - last_alive_);
      if (advance == 0 || advance > kMaxAliveAdvance) {
        count(bad_input_.stale_alive);
        return false;
      }
    }
    bool limited = false;
    switch (mode) {
      case protocol::DriveMode::twist:
        limited =
            limit_twist(value, max_linear_speed_, max_angular_speed_, wheel_from_twist_, max_wheel_speed_);
        break;
      case protocol::DriveMode::wheel_speed:
        limited = limit_each(value, max_wheel_speed_);
        break;
      case protocol::DriveMode::open_loop_voltage:
        limited = limit_each(value, max_motor_voltage_);
        break;
    }
    command_limited_ = limited;
    target_ = value;
    have_alive_ = true;
    last_alive_ = alive;
    motion_command_seen_ = true;
    ticks_since_command_ = 0;
    return true;
  }

  bool on_hil_encoders(const protocol::HilSensorEncoders& message) {
    if (!config_.hil_mode) {
      count(bad_input_.wrong_state);
      return false;
    }
    if (hil_.have_analog && hil_.analog.sequence != message.sequence) {
      count(bad_input_.hil_sequence_error);  // the other half of a sample never came
      hil_.have_analog = false;
    }
    hil_.encoders = message;
    hil_.have_encoders = true;
    complete_hil_sample();
    return true;
  }

  bool on_hil_analog(const protocol::HilSensorAnalog& message) {
    if (!config_.hil_mode) {
      count(bad_input_.wrong_state);
      return false;
    }
    if (hil_.have_encoders && hil_.encoders.sequence != message.sequence) {
      count(bad_input_.hil_sequence_error);
      hil_.have_encoders = false;
    }
    hil_.analog = message;
    hil_.have_analog = true;
    complete_hil_sample();
    return true;
  }

  void complete_hil_sample() {
    if (!hil_.have_encoders || !hil_.have_analog) {
      return;
    }
    const std::uint8_t sequence = hil_.encoders.sequence;
    hil_.have_encoders = false;
    hil_.have_analog = false;
    if (hil_.have_answer && !hil_.pending && sequence == hil_.answered_sequence) {
      // The plant did not get our answer and sent the sample again: answer
      // again, do not tick (simulated time must advance once per sample).
      send_frame(hil_.answer);
      return;
    }
    if (hil_.pending ||
        (hil_.have_last_sequence && sequence != static_cast<std::uint8_t>(hil_.last_sequence + 1U))) {
      count(bad_input_.hil_sequence_error);  // an exchange was lost, repeated or reordered
    }
    Sensors& s = hil_.sample;
    s.counts = {hil_.encoders.encoder_count_1, hil_.encoders.encoder_count_2, hil_.encoders.encoder_count_3};
    s.current_a =
        Vector3f(hil_.analog.motor_current_1_a, hil_.analog.motor_current_2_a, hil_.analog.motor_current_3_a);
    s.currents_valid = hil_.encoders.currents_valid;
    s.bus_voltage_v = hil_.analog.bus_voltage_v;
    s.driver_fault = false;
    s.sequence = sequence;
    hil_.pending = true;
    hil_.have_last_sequence = true;
    hil_.last_sequence = sequence;
  }

  bool on_parameter_request(const protocol::ParameterRequest& message) {
    protocol::ParameterResponse response;
    response.operation = message.operation;
    response.index = message.index;
    const auto operation = static_cast<protocol::ParameterOperation>(message.operation);
    const bool enabled = state_machine_.power_stage_on();
    ParameterStatus status = ParameterStatus::ok;
    std::uint8_t new_node_id = node_id_;
    if (operation != protocol::ParameterOperation::read && enabled) {
      status = ParameterStatus::not_while_enabled;
      count(bad_input_.wrong_state);
    } else {
      switch (operation) {
        case protocol::ParameterOperation::read:
          status = message.index < kParameterCount ? ParameterStatus::ok : ParameterStatus::unknown_index;
          break;
        case protocol::ParameterOperation::write:
          status = parameters_.write(message.index, message.value_milli);
          break;
        case protocol::ParameterOperation::save:
          status = store_.save(parameters_) ? ParameterStatus::ok : ParameterStatus::storage_failed;
          if (status == ParameterStatus::ok) {
            parameters_from_defaults_ = false;
          }
          break;
        case protocol::ParameterOperation::restore_defaults:
          parameters_.restore_defaults();
          break;
      }
      if (status == ParameterStatus::unknown_index || status == ParameterStatus::out_of_range ||
          status == ParameterStatus::inconsistent) {
        count(bad_input_.out_of_range);
      }
      if (status == ParameterStatus::ok) {
        new_node_id = static_cast<std::uint8_t>(parameters_.whole(ParameterIndex::node_id));
        apply_parameters_except_node_id();
        restart_telemetry_schedule();  // a shorter period applies now, not after the old one ran out
      }
    }
    response.status = static_cast<std::uint8_t>(status);
    response.value_milli = message.index < kParameterCount ? parameters_.read(message.index) : 0;
    send(response);  // from the old node id, so the host sees the answer
    if (new_node_id != node_id_) {
      node_id_ = new_node_id;
    }
    return status == ParameterStatus::ok;
  }

  // ------------------------------------------------------------------ CAN out

  template <typename Message>
  void send(const Message& message) {
    hal::CanFrame frame;
    protocol::encode(message, node_id_, frame);  // saturates what does not fit
    send_frame(frame);
  }

  void send_frame(const hal::CanFrame& frame) {
    if (board_.can.send(frame)) {
      sent_frames_ = static_cast<std::uint16_t>(sent_frames_ + 1U);
    } else {
      count(bad_input_.tx_dropped);
    }
  }

  // Sends frame kind `slot` when its period has elapsed (in ticks).
  bool due(std::size_t slot, ParameterIndex period) {
    const std::uint32_t period_ms = parameters_.whole(period);
    if (period_ms == 0) {
      return false;
    }
    std::uint64_t period_ticks = static_cast<std::uint64_t>(period_ms) * 1000U / config_.tick_period_us;
    if (period_ticks == 0) {
      period_ticks = 1;
    }
    if (tick_count_ < next_send_tick_[slot]) {
      return false;
    }
    // Slots are staggered by one tick each so frames do not all queue at once.
    next_send_tick_[slot] = tick_count_ + period_ticks;
    return true;
  }

  void restart_telemetry_schedule() {
    for (std::size_t slot = 0; slot < next_send_tick_.size(); ++slot) {
      next_send_tick_[slot] = tick_count_ + 1U + slot;
    }
  }

  void send_telemetry() {
    if (tick_count_ == last_telemetry_tick_) {
      return;  // at most one round per tick
    }
    last_telemetry_tick_ = tick_count_;
    if (due(0, ParameterIndex::heartbeat_period_ms)) {
      send_heartbeat();
    }
    if (due(1, ParameterIndex::wheel_speed_period_ms)) {
      protocol::WheelSpeeds speeds;
      speeds.wheel_speed_1_rad_s = wheel_speed_rad_s_(0);
      speeds.wheel_speed_2_rad_s = wheel_speed_rad_s_(1);
      speeds.wheel_speed_3_rad_s = wheel_speed_rad_s_(2);
      send(speeds);
    }
    if (due(2, ParameterIndex::current_period_ms)) {
      protocol::MotorCurrents currents;
      currents.motor_current_1_a = motor_current_a_(0);
      currents.motor_current_2_a = motor_current_a_(1);
      currents.motor_current_3_a = motor_current_a_(2);
      send(currents);
    }
    if (due(3, ParameterIndex::voltage_period_ms)) {
      protocol::MotorVoltages voltages;
      voltages.motor_voltage_1_v = applied_voltage_v_(0);
      voltages.motor_voltage_2_v = applied_voltage_v_(1);
      voltages.motor_voltage_3_v = applied_voltage_v_(2);
      send(voltages);
    }
    if (due(4, ParameterIndex::twist_period_ms)) {
      protocol::EstimatedTwist twist;
      twist.xi_dot_m_s = twist_estimate_(0);
      twist.eta_dot_m_s = twist_estimate_(1);
      twist.omega_rad_s = twist_estimate_(2);
      send(twist);
    }
    if (due(5, ParameterIndex::pose_period_ms)) {
      const Pose now = odometry_.pose();
      protocol::OdometryPose pose;
      pose.x_m = static_cast<float>(now.x_m);
      pose.y_m = static_cast<float>(now.y_m);
      pose.heading_rad = static_cast<float>(now.heading_rad);
      send(pose);
    }
    if (due(6, ParameterIndex::bus_timing_period_ms)) {
      protocol::BusTiming timing;
      timing.bus_voltage_v = bus_voltage_v_;
      timing.tick_time_us = last_tick_time_us_;
      timing.tick_time_max_us = max_tick_time_us_;
      timing.overrun_count = static_cast<std::uint16_t>(overrun_count_);
      send(timing);
      max_tick_time_us_ = 0.0F;
    }
    if (due(7, ParameterIndex::diagnostics_period_ms)) {
      protocol::DiagnosticsInput input;
      input.wrong_length_count = bad_input_.wrong_length;
      input.unknown_id_count = bad_input_.unknown_id;
      input.out_of_range_count = bad_input_.out_of_range;
      input.other_node_count = bad_input_.other_node;
      send(input);
      protocol::DiagnosticsProtocol protocol_counters;
      protocol_counters.stale_alive_count = bad_input_.stale_alive;
      protocol_counters.wrong_state_count = bad_input_.wrong_state;
      protocol_counters.hil_sequence_error_count = bad_input_.hil_sequence_error;
      protocol_counters.tx_dropped_count = bad_input_.tx_dropped;
      send(protocol_counters);
      protocol::DiagnosticsBus bus;
      bus.bus_state = static_cast<std::uint8_t>(bus_state_code(board_.can.state()));
      const hal::CanErrorCounters errors = board_.can.error_counters();
      bus.transmit_error_counter = static_cast<std::uint8_t>(errors.transmit > 255 ? 255 : errors.transmit);
      bus.receive_error_counter = static_cast<std::uint8_t>(errors.receive > 255 ? 255 : errors.receive);
      bus.bus_off_count = bus_off_count_;
      bus.received_frame_count = received_frames_;
      bus.sent_frame_count = sent_frames_;
      send(bus);
    }
  }

  [[nodiscard]] bool heartbeat_stale() const {
    return !have_reported_state_ || reported_state_ != state_machine_.state() ||
           reported_faults_ != state_machine_.faults();
  }

  // Sends the heartbeat now; the periodic one follows a full period later.
  void send_heartbeat() {
    protocol::Heartbeat heartbeat;
    heartbeat.state = static_cast<std::uint8_t>(state_machine_.state());
    heartbeat.mode = static_cast<std::uint8_t>(mode_);
    heartbeat.fault_bits = state_machine_.faults();
    heartbeat.alive_counter = heartbeat_alive_++;
    heartbeat.voltage_saturated = voltage_saturated_;
    heartbeat.command_limited = command_limited_;
    heartbeat.hil_mode = config_.hil_mode;
    heartbeat.parameters_from_defaults = parameters_from_defaults_;
    heartbeat.motion_command_seen = motion_command_seen_;
    heartbeat.bad_input_total = bad_input_.total();
    send(heartbeat);
    have_reported_state_ = true;
    reported_state_ = state_machine_.state();
    reported_faults_ = state_machine_.faults();
    next_send_tick_[0] = tick_count_ + ticks_for_ms(ParameterIndex::heartbeat_period_ms);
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

  void supervise_bus() {
    const bool bus_off = board_.can.state() == hal::CanBusState::bus_off;
    if (bus_off && !was_bus_off_) {
      bus_off_count_ = static_cast<std::uint8_t>(bus_off_count_ + 1U);
      board_.can.request_recovery();
    }
    was_bus_off_ = bus_off;
  }

  void program_filters() {
    // The three kiwidrive ranges (docs/protocol.md): 0x000-0x07F, 0x100-0x17F, 0x780-0x7FF.
    static constexpr hal::CanFilter kFilters[] = {{0x000, 0x780}, {0x100, 0x780}, {0x780, 0x780}};
    if (!board_.can.set_filters(kFilters, 3)) {
      static constexpr hal::CanFilter kAcceptAll[] = {{0x000, 0x000}};
      board_.can.set_filters(kAcceptAll, 1);
    }
  }

  // ------------------------------------------------------------------ parameters

  void apply_parameters() {
    node_id_ = static_cast<std::uint8_t>(parameters_.whole(ParameterIndex::node_id));
    apply_parameters_except_node_id();
  }

  std::uint32_t ticks_for_ms(ParameterIndex index) const {
    const std::uint64_t ticks =
        static_cast<std::uint64_t>(parameters_.whole(index)) * 1000U / config_.tick_period_us;
    return ticks == 0 ? 1U : static_cast<std::uint32_t>(ticks);
  }

  void apply_parameters_except_node_id() {
    const Parameters& p = parameters_;
    timeout_ticks_ = ticks_for_ms(ParameterIndex::command_timeout_ms);
    first_command_timeout_ticks_ = ticks_for_ms(ParameterIndex::first_command_timeout_ms);
    max_linear_speed_ = p.value(ParameterIndex::max_linear_speed_m_s);
    max_angular_speed_ = p.value(ParameterIndex::max_angular_speed_rad_s);
    max_linear_accel_ = p.value(ParameterIndex::max_linear_accel_m_s2);
    max_angular_accel_ = p.value(ParameterIndex::max_angular_accel_rad_s2);
    max_wheel_speed_ = p.value(ParameterIndex::max_wheel_speed_rad_s);
    max_wheel_accel_ = p.value(ParameterIndex::max_wheel_accel_rad_s2);
    max_motor_voltage_ = p.value(ParameterIndex::max_motor_voltage_v);
    quick_stop_linear_decel_ = p.value(ParameterIndex::quick_stop_linear_decel_m_s2);
    quick_stop_angular_decel_ = p.value(ParameterIndex::quick_stop_angular_decel_rad_s2);
    standstill_speed_ = p.value(ParameterIndex::standstill_speed_rad_s);
    safety_limits_.over_current_a = p.value(ParameterIndex::over_current_a);
    safety_limits_.over_current_ticks = ticks_for_ms(ParameterIndex::over_current_trip_ms);
    safety_limits_.stall_voltage_v = p.value(ParameterIndex::stall_voltage_v);
    safety_limits_.stall_speed_rad_s = p.value(ParameterIndex::stall_speed_rad_s);
    safety_limits_.stall_ticks = ticks_for_ms(ParameterIndex::stall_time_ms);
    safety_limits_.innovation_limit_rad = p.value(ParameterIndex::innovation_limit_rad);
    safety_limits_.innovation_ticks = ticks_for_ms(ParameterIndex::innovation_trip_ms);
    safety_limits_.bus_under_voltage_v = p.value(ParameterIndex::bus_under_voltage_v);
    safety_limits_.bus_over_voltage_v = p.value(ParameterIndex::bus_over_voltage_v);
    safety_limits_.bus_voltage_ticks = ticks_for_ms(ParameterIndex::bus_voltage_trip_ms);
    safety_limits_.overrun_trip_count = p.whole(ParameterIndex::overrun_trip_count);
    // A stop gets the time the slowest ramp needs from full speed, plus a second.
    const float linear_s =
        max_linear_speed_ /
        (max_linear_accel_ < quick_stop_linear_decel_ ? max_linear_accel_ : quick_stop_linear_decel_);
    const float wheel_s = max_wheel_speed_ / max_wheel_accel_;
    const float ramp_s = (linear_s > wheel_s ? linear_s : wheel_s) + 1.0F;
    stop_limit_ticks_ = static_cast<std::uint32_t>(ramp_s / tick_period_s_);
  }

  static constexpr float kMinimumBusVoltageV = 0.5F;
  static constexpr std::uint32_t kOdometryBatchUs = 10000;
  static constexpr std::uint8_t kMaxAliveAdvance = 8;

  hal::Board board_;
  Controller& controller_;
  AppConfig config_;
  Parameters parameters_;
  ParameterStore store_;
  DriveStateMachine state_machine_;
  SafetyMonitor safety_;
  control::CurrentOffsetEstimator<float> current_offset_;
  SafetyLimits safety_limits_;
  Eigen::Matrix3f wheel_from_twist_;
  Eigen::Matrix3f twist_from_wheel_;
  Odometry odometry_;
  float tick_period_s_;
  float rad_per_count_;

  std::uint8_t node_id_ = protocol::kDefaultNodeId;
  bool parameters_from_defaults_ = true;
  protocol::DriveMode mode_ = protocol::DriveMode::twist;
  StopKind stop_kind_ = StopKind::none;
  std::uint32_t stop_ticks_ = 0;
  std::uint32_t stop_limit_ticks_ = 0;

  // Motion command and reference (twist, wheel speeds or voltages by mode).
  Vector3f target_ = Vector3f::Zero();
  Vector3f reference_ = Vector3f::Zero();
  bool have_alive_ = false;
  std::uint8_t last_alive_ = 0;
  bool motion_command_seen_ = false;
  bool command_limited_ = false;
  std::uint32_t ticks_since_command_ = 0;
  std::uint32_t timeout_ticks_ = 100;
  std::uint32_t first_command_timeout_ticks_ = 1000;

  // Limits from the parameters, in SI units.
  float max_linear_speed_ = 0.0F;
  float max_angular_speed_ = 0.0F;
  float max_linear_accel_ = 0.0F;
  float max_angular_accel_ = 0.0F;
  float max_wheel_speed_ = 0.0F;
  float max_wheel_accel_ = 0.0F;
  float max_motor_voltage_ = 0.0F;
  float quick_stop_linear_decel_ = 0.0F;
  float quick_stop_angular_decel_ = 0.0F;
  float standstill_speed_ = 0.0F;

  // Sensors and estimates of the last tick.
  std::array<std::uint16_t, 3> previous_counts_{};
  bool have_previous_counts_ = false;
  HilState hil_;
  float bus_voltage_v_ = 0.0F;
  Vector3f applied_voltage_v_ = Vector3f::Zero();
  hal::BridgeMode last_bridge_ = hal::BridgeMode::coast;  // what the bridges did in the last period
  Vector3f wheel_speed_rad_s_ = Vector3f::Zero();
  Vector3f motor_current_a_ = Vector3f::Zero();
  Vector3f twist_estimate_ = Vector3f::Zero();
  bool voltage_saturated_ = false;

  // Tick timing.
  std::uint64_t tick_count_ = 0;
  float last_tick_time_us_ = 0.0F;
  float max_tick_time_us_ = 0.0F;
  bool last_tick_overran_ = false;
  std::uint32_t overrun_count_ = 0;

  // CAN.
  BadInputCounters bad_input_;
  std::array<std::uint64_t, 8> next_send_tick_{0, 1, 2, 3, 4, 5, 6, 7};
  std::uint64_t last_telemetry_tick_ = ~std::uint64_t{0};
  std::uint8_t heartbeat_alive_ = 0;
  bool have_reported_state_ = false;
  DriveState reported_state_ = DriveState::not_ready_to_switch_on;
  std::uint16_t reported_faults_ = 0;
  std::uint16_t received_frames_ = 0;
  std::uint16_t sent_frames_ = 0;
  std::uint8_t bus_off_count_ = 0;
  bool was_bus_off_ = false;
};

}  // namespace kiwi::firmware
