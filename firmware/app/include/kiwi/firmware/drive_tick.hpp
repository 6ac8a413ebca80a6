// The drive tick: one control period. Assembles the sensors (encoder
// increments from wrapping counters, offset-corrected currents, bus voltage,
// each channel's wiring applied), steps the controller (or passes voltages
// through in open loop), turns voltages into duties, runs the safety checks on
// what the tick saw, learns the current-sense offsets, writes the bridges,
// hands the tick to the excitation run and its capture, and keeps the
// estimates, the wheel speeds and encoder totals (published for the main
// loop's odometry and twist estimate) and tick timing. On a board whose
// sensors come over a link, a tick without a new sample only counts towards
// the sensor-loss fault.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>

#include "kiwi/control/current_offset.hpp"
#include "kiwi/firmware/app_config.hpp"
#include "kiwi/firmware/drive_controller_contract.hpp"
#include "kiwi/firmware/excitation_run.hpp"
#include "kiwi/firmware/float_bits.hpp"
#include "kiwi/firmware/motion_command.hpp"
#include "kiwi/firmware/odometry.hpp"
#include "kiwi/firmware/parameter_server.hpp"
#include "kiwi/firmware/safety_monitor.hpp"
#include "kiwi/firmware/spsc_slot.hpp"
#include "kiwi/firmware/state_machine.hpp"
#include "kiwi/firmware/stop_supervisor.hpp"
#include "kiwi/firmware/tick_report.hpp"
#include "kiwi/firmware/winding_constants.hpp"
#include "kiwi/hal/board.hpp"
#include "kiwi/hal/sensor_link.hpp"
#include "kiwi/model/kinematics.hpp"

namespace kiwi::firmware {

// Whether every entry is finite, without a branch per entry: x·0 is ±0 for a
// finite x (never an overflow, unlike a plain sum) and NaN for ±inf or NaN.
// One running sum, so each entry is one multiply-add (vfma) on an FPU;
// without one, the exponent fields' test on the bits (float_bits.hpp).
template <typename... Vectors>
[[nodiscard]] bool all_finite(const Vectors&... vectors) {
  if constexpr (kSoftFloat) {
    std::uint32_t carries = 0;
    const auto add = [&carries](const auto& vector) {
      for (Eigen::Index k = 0; k < vector.size(); ++k) {
        carries |= on_bits::not_finite_bit(static_cast<float>(vector(k)));
      }
    };
    (add(vectors), ...);
    return carries == 0;
  }
  float zero_when_finite = 0.0F;
  const auto add = [&zero_when_finite](const auto& vector) {
    for (Eigen::Index k = 0; k < vector.size(); ++k) {
      zero_when_finite += vector(k) * 0.0F;
    }
  };
  (add(vectors), ...);
  return zero_when_finite == 0.0F;
}

// The parts of a board the tick uses every period. hal::Board holds them
// as interfaces (virtual calls); a board whose parts are final classes may
// pass them by their own types (hal::TickParts), so the tick calls them
// directly and inlines them.
template <typename Board>
concept TickBoard = requires(const Board& board, const std::array<float, 3>& duty) {
  board.pwm.set_duties(duty);
  board.pwm.set_mode(hal::BridgeMode::coast);
  { board.pwm.mode() } -> std::same_as<hal::BridgeMode>;
  { board.encoders.counts() } -> std::same_as<std::array<std::uint16_t, 3>>;
  { board.analog.latest() } -> std::same_as<hal::AnalogSample>;
  { board.clock.cycle_count() } -> std::same_as<std::uint32_t>;
  board.watchdog.kick();
  board.driver.set_enable(true);
  { board.driver.fault_asserted() } -> std::same_as<bool>;
};

// What the tick hands the main loop (one lock-free slot): the encoder totals
// for the odometry, the wheel speeds (the last finite ones) for the twist
// estimate.
struct TickHandover {
  EncoderTotals encoder_totals;
  Vector3f wheel_speed_rad_s = Vector3f::Zero();
};

template <DriveControllerContract Controller, TickBoard Board = hal::Board>
class DriveTick {
  using Input = typename Controller::Input;
  using Output = typename Controller::Output;
  using Scalar = ControllerScalar<Controller>;

 public:
  struct Parts {
    DriveStateMachine& state_machine;
    StopSupervisor& stops;
    MotionCommand& motion;
    const ParameterServer& parameters;
    ExcitationRun& excitation;
  };

  DriveTick(const Board& board, const hal::SensorLink* link, Controller& controller, const AppConfig& config,
            const Parts& parts)
      : board_(board),
        link_(link),
        controller_(controller),
        config_(config),
        state_machine_(parts.state_machine),
        stops_(parts.stops),
        motion_(parts.motion),
        parameters_(parts.parameters),
        excitation_(parts.excitation),
        twist_from_wheel_(model::robot_twist_from_wheels_matrix<float>(config.geometry)),
        tick_period_s_(static_cast<float>(config.tick_period_us) * 1e-6F),
        wheel_radius_m_(static_cast<float>(config.geometry.wheel_radius_m)),
        rad_per_count_(config.encoder_counts_per_wheel_rev > 0.0F
                           ? 6.28318530717958647692F / config.encoder_counts_per_wheel_rev
                           : 0.0F),
        rad_s_per_count_(rad_per_count_ / tick_period_s_),
        brake_settle_ticks_(kBrakeSettleUs / (config.tick_period_us > 0 ? config.tick_period_us : 1U)),
        winding_(config.motor_constants),
        have_motor_constants_(winding_.complete()) {
    if constexpr (control::TakesEncoderCounts<Controller>) {
      controller_.set_radians_per_count(rad_per_count_);
    }
  }

  // Outputs in a safe state; on pins, the first counts are the reference.
  void begin() {
    last_bridge_ = hal::BridgeMode::coast;
    board_.pwm.set_duties({});
    board_.pwm.set_mode(hal::BridgeMode::coast);
    board_.driver.set_enable(false);
    if (link_ == nullptr) {
      previous_counts_ = board_.encoders.counts();
      have_previous_counts_ = true;
    }
  }

  void run() {
    const std::uint32_t start_cycles = board_.clock.cycle_count();
    ++tick_count_;
    if (config_.watchdog_timeout_ms > 0) {
      board_.watchdog.kick();
    }
    Sensors sensors;
    if (read_sensors(sensors)) {
      control(sensors);
    }
    finish(start_cycles);
  }

  // The motor constants the winding checks use from now on: those of the
  // gain set the controller runs. The CAN poll's, at rest (the tick is not
  // running then).
  void use_winding_constants(const WindingConstants& constants) {
    winding_ = constants;
    have_motor_constants_ = winding_.complete();
  }
  [[nodiscard]] const WindingConstants& winding_constants() const { return winding_; }

  // A fault reset: every trip timer starts again.
  void restart_checks() {
    safety_.reset();
    ticks_without_sample_ = 0;
  }
  // A new enable: the sensor-loss timer starts again.
  void restart_sensor_watch() { ticks_without_sample_ = 0; }

  [[nodiscard]] std::uint64_t tick_count() const { return tick_count_; }
  [[nodiscard]] TickReport& report() { return report_; }
  [[nodiscard]] const TickReport& report() const { return report_; }
  // The encoder totals and wheel speeds, published every tick with a
  // sample; the main loop takes them.
  [[nodiscard]] SpscSlot<TickHandover>& handover() { return handover_; }
  [[nodiscard]] const control::CurrentOffsetEstimator<float>& current_offset() const {
    return current_offset_;
  }

 private:
  struct Sensors {
    std::array<std::uint16_t, 3> counts{};
    Vector3f current_a = Vector3f::Zero();
    bool currents_valid = false;
    float bus_voltage_v = 0.0F;
    bool driver_fault = false;
  };

  bool read_sensors(Sensors& sensors) {
    if (link_ != nullptr && !link_->sample_ready()) {
      // No new sample: nothing to control with. Only time moves on.
      ++ticks_without_sample_;
      if (state_machine_.power_stage_on() &&
          ticks_without_sample_ >= parameters_.limits().command_timeout_ticks) {
        stops_.raise(protocol::fault::hil_sensor_lost);
      }
      // Nothing is driven without samples: the reaction is complete (else it
      // would wait for a sample that may never come), and a sample sent again
      // gets the bridges off, not the duties of before the fault.
      stops_.complete_immediate_reaction();
      if (stops_.immediate()) {
        board_.pwm.set_duties({});
        board_.pwm.set_mode(hal::BridgeMode::coast);
      }
      return false;
    }
    ticks_without_sample_ = 0;
    sensors.counts = board_.encoders.counts();
    const hal::AnalogSample analog = board_.analog.latest();
    sensors.current_a =
        Vector3f(analog.motor_current_a[0], analog.motor_current_a[1], analog.motor_current_a[2]);
    parameters_.wiring().currents_to_motor(sensors.current_a);
    sensors.currents_valid = analog.current_sensing_available;
    sensors.bus_voltage_v = analog.bus_voltage_v;
    sensors.driver_fault = board_.driver.fault_asserted();
    return true;
  }

  // Written straight into what reads it (the controller's input, the safety
  // sample, the report): the tick copies no vector twice.
  void control(const Sensors& sensors) {
    SafetySample& sample = safety_sample_;
    const DriveLimits& limits = parameters_.limits();
    const ChannelWiring& wiring = parameters_.wiring();
    // Encoder increments from wrapping counters (int16 difference); the
    // period's mean speed from them.
    std::array<std::int16_t, 3> delta_counts{};
    const bool have_counts_before = have_previous_counts_;
    for (std::size_t w = 0; w < 3; ++w) {
      if (have_counts_before) {
        delta_counts[w] = wiring.wheel_increment(
            w,
            static_cast<std::int16_t>(static_cast<std::uint16_t>(sensors.counts[w] - previous_counts_[w])));
      }
      sample.encoder_speed_rad_s[w] = static_cast<float>(delta_counts[w]) * rad_s_per_count_;
    }
    previous_counts_ = sensors.counts;
    have_previous_counts_ = true;
    report_.bus_voltage_v = sensors.bus_voltage_v;

    std::uint16_t tripped = 0;
    const bool currents_finite = all_finite(sensors.current_a);
    if (!currents_finite || !is_finite(sensors.bus_voltage_v)) {
      tripped |= protocol::fault::non_finite;
    }
    // Command timeout: only while following commands.
    if (state_machine_.motion_allowed() && motion_.timed_out_after_tick(limits)) {
      tripped |= protocol::fault::command_timeout;
    }
    stops_.raise(tripped);
    tripped = 0;

    // Offset-corrected currents for the observer and the telemetry; the
    // safety checks below see the raw readings (an offset too large to learn
    // away is the current-sense fault).
    Vector3f current_a = sensors.current_a;
    current_offset_.correct(current_a);

    motion_.update_reference(state_machine_.power_stage_on(), stops_.ramping_down(),
                             stops_.at_quick_stop_rate(), limits, wheel_radius_m_, tick_period_s_);
    const Vector3f& reference = motion_.reference();

    // Controller or open loop, while the power stage is on. Without the
    // controller the speed is the encoders' and nothing is estimated.
    Vector3f voltage_v = Vector3f::Zero();
    Vector3f estimated_current_a = Vector3f::Zero();
    bool stepped = false;
    bool saturated = false;
    // Speeds from counts are finite; what the controller returns is checked.
    bool estimates_finite = true;
    bool speed_finite = true;
    const bool drive_motors = stops_.driving();
    // An excursion's brake runs the controller in open-loop voltage mode too.
    const bool braking = drive_motors && motion_.braking();
    if (braking && motion_.brake_starts()) {
      controller_.reset();
    }
    const bool closed_loop =
        drive_motors && (braking || motion_.mode() != protocol::DriveMode::open_loop_voltage);
    if (drive_motors && !closed_loop) {
      voltage_v = reference;
      estimates_finite = all_finite(voltage_v);
    } else if (closed_loop) {
      // A brake's reference is zero (an open-loop one taken as a twist).
      if (motion_.mode() == protocol::DriveMode::wheel_speed) {
        controller_.set_twist_command((twist_from_wheel_ * reference).template cast<Scalar>());
      } else {
        controller_.set_twist_command(reference.template cast<Scalar>());
      }
      if constexpr (control::TakesEncoderCounts<Controller>) {
        input_.wheel_increment_counts = delta_counts;
      } else {
        for (std::size_t w = 0; w < 3; ++w) {
          input_.wheel_angle_increment_rad(static_cast<Eigen::Index>(w)) =
              static_cast<Scalar>(static_cast<float>(delta_counts[w]) * rad_per_count_);
        }
      }
      input_.motor_current_a = current_a.template cast<Scalar>();
      input_.currents_valid = sensors.currents_valid;
      input_.bus_voltage_v = static_cast<Scalar>(sensors.bus_voltage_v);
      const Output output = controller_.step(input_);
      voltage_v = output.voltage_v.template cast<float>();
      estimated_current_a = output.estimated_current_a.template cast<float>();
      for (std::size_t w = 0; w < 3; ++w) {
        const auto i = static_cast<Eigen::Index>(w);
        sample.wheel_speed_rad_s[w] = static_cast<float>(output.estimated_wheel_speed_rad_s(i));
        sample.angle_innovation_rad[w] = static_cast<float>(output.angle_innovation_rad(i));
      }
      saturated = output.voltage_saturated;
      stepped = true;
      if constexpr (!control::FiniteOutputs<Controller>) {
        speed_finite = all_finite(Eigen::Map<const Vector3f>(sample.wheel_speed_rad_s.data()));
        estimates_finite =
            speed_finite && all_finite(voltage_v, estimated_current_a,
                                       Eigen::Map<const Vector3f>(sample.angle_innovation_rad.data()));
        if (!estimates_finite) {
          tripped |= protocol::fault::non_finite;
        }
      }
    }
    if (!stepped) {
      sample.wheel_speed_rad_s = sample.encoder_speed_rad_s;
      sample.angle_innovation_rad = {};
    }

    // Duties from the measured bus voltage.
    std::array<float, 3> duty{};
    if (drive_motors && above(sensors.bus_voltage_v, kMinimumBusVoltageV) && estimates_finite) {
      // One division, not one a wheel: a soft-float division is ~100
      // instructions on the M3, and vdiv takes 14 cycles on the M4F.
      const float per_bus_volt = 1.0F / sensors.bus_voltage_v;
      // Unsaturated, the bridge applies the demanded voltage (d·u_bus is it
      // again, to rounding); saturated, the whole bus.
      for (int w = 0; w < 3; ++w) {
        float d = voltage_v(w) * per_bus_volt;
        float applied_v = voltage_v(w);
        if (magnitude_above(d, 1.0F)) {
          const bool forward = above(d, 0.0F);
          d = forward ? 1.0F : -1.0F;
          applied_v = forward ? sensors.bus_voltage_v : -sensors.bus_voltage_v;
          saturated = true;
        }
        duty[static_cast<std::size_t>(w)] = d;
        sample.motor_voltage_v[static_cast<std::size_t>(w)] = applied_v;
      }
    } else {
      sample.motor_voltage_v = {};
    }

    fill_safety_sample(sensors, currents_finite, have_counts_before, estimated_current_a, stepped,
                       drive_motors);
    tripped |= safety_.check(sample, limits.safety);
    stops_.raise(tripped);
    learn_current_offsets(sample, sensors);

    // A fault that must stop the motors now also stops them in this tick.
    const bool still_driving = stops_.driving();
    if (!still_driving) {
      duty = {};
      sample.motor_voltage_v = {};
    }
    const Eigen::Map<const Vector3f> applied_v(sample.motor_voltage_v.data());
    write_outputs(duty, still_driving ? hal::BridgeMode::drive : stops_.resting_bridge_mode());
    if (excitation_.busy()) {
      excitation_.tick({delta_counts, sensors.current_a, applied_v, still_driving && !stops_.ramping_down()});
    }

    // Telemetry values, and the encoder totals and wheel speeds for the main
    // loop (odometry, twist estimate).
    report_.applied_voltage_v = applied_v;
    report_.voltage_saturated = saturated && still_driving;
    const Eigen::Map<const Vector3f> speed_rad_s(sample.wheel_speed_rad_s.data());
    if (speed_finite) {
      report_.wheel_speed_rad_s = speed_rad_s;
    }
    report_.motor_current_a = sensors.currents_valid ? current_a : estimated_current_a;
    publish_encoder_totals(delta_counts);

    // Only a stop in progress or a brake asks whether the robot is at rest; a
    // stop that brakes ends with its brake.
    const bool stopping = stops_.ramping_down();
    const bool wheels_at_rest =
        (stopping || braking) && speed_finite && speed_rad_s.cwiseAbs().maxCoeff() < limits.standstill_speed;
    if (braking) {
      motion_.brake_tick(wheels_at_rest, brake_settle_ticks_, limits.stop_limit_ticks);
    }
    stops_.complete(stopping && motion_.reference().isZero(0.0F) && wheels_at_rest && !motion_.braking(),
                    limits.stop_limit_ticks);
  }

  // The rest of what this tick saw, for the safety checks, in safety_sample_
  // (every field written each tick; a member, so no tick clears a new one
  // first). The current this tick measured flowed during the previous period,
  // under the bridge mode and voltages written last tick and the period's
  // mean speed (the encoder increment).
  void fill_safety_sample(const Sensors& sensors, bool currents_finite, bool encoders_valid,
                          const Vector3f& estimated_current_a, bool stepped, bool drive_motors) {
    SafetySample& sample = safety_sample_;
    sample.innovation_valid = stepped;
    sample.bus_voltage_v = sensors.bus_voltage_v;
    sample.power_stage_on = drive_motors;
    sample.tick_overran = last_tick_overran_;
    sample.driver_fault = sensors.driver_fault;
    sample.currents_measured = sensors.currents_valid;
    sample.winding_valid = last_bridge_ == hal::BridgeMode::drive && have_motor_constants_ && currents_finite;
    sample.encoders_valid = encoders_valid;
    sample.motor_constants_under_test = excitation_.running();
    const bool coasted = last_bridge_ == hal::BridgeMode::coast;
    const float standstill_speed = parameters_.limits().standstill_speed;
    // Half the bus as a limit: the compare on the bits needs it finite and
    // ≥ 0 (else no wheel is currentless), as the float compare gives.
    const float diode_limit_v =
        !kSoftFloat || above(sensors.bus_voltage_v, 0.0F) ? 0.5F * sensors.bus_voltage_v : 0.0F;
    for (std::size_t w = 0; w < 3; ++w) {
      const auto i = static_cast<Eigen::Index>(w);
      sample.motor_current_a[w] = sensors.currents_valid ? sensors.current_a(i) : estimated_current_a(i);
      const float back_emf_v = winding_.back_emf_v_per_rad_s[w] * sample.encoder_speed_rad_s[w];
      sample.winding_voltage_v[w] = report_.applied_voltage_v(i) - back_emf_v;
      sample.winding_drop_v[w] = winding_.resistance_ohm[w] * sensors.current_a(i);
      // Without motor constants only a wheel at rest is known to be currentless.
      const bool diodes_block = have_motor_constants_
                                    ? magnitude_below(back_emf_v, diode_limit_v)
                                    : magnitude_below(sample.encoder_speed_rad_s[w], standstill_speed);
      sample.currentless[w] = coasted && diodes_block;
    }
  }

  void learn_current_offsets(const SafetySample& sample, const Sensors& sensors) {
    for (std::size_t w = 0; w < 3; ++w) {
      const float reading_a = sensors.current_a(static_cast<Eigen::Index>(w));
      if (sample.currents_measured && sample.currentless[w] && is_finite(reading_a)) {
        current_offset_.add_currentless_sample(w, reading_a);
      } else {
        current_offset_.restart_block(w);
      }
    }
  }

  void publish_encoder_totals(const std::array<std::int16_t, 3>& delta_counts) {
    for (std::size_t w = 0; w < 3; ++w) {
      totals_.counts[w] += static_cast<std::uint32_t>(static_cast<std::int32_t>(delta_counts[w]));
    }
    ++totals_.ticks;
    TickHandover& handed = handover_.writable();
    handed.encoder_totals = totals_;
    handed.wheel_speed_rad_s = report_.wheel_speed_rad_s;
    handover_.publish();
  }

  void write_outputs(const std::array<float, 3>& duty, hal::BridgeMode bridge) {
    last_bridge_ = bridge;
    board_.pwm.set_duties(parameters_.wiring().duties_to_bridge(duty));
    if (board_.pwm.mode() != bridge) {
      board_.pwm.set_mode(bridge);
    }
    board_.driver.set_enable(bridge != hal::BridgeMode::coast);
  }

  void finish(std::uint32_t start_cycles) {
    const std::uint32_t cycles = board_.clock.cycle_count() - start_cycles;
    report_.last_tick_cycles = cycles;
    report_.max_tick_cycles = cycles > report_.max_tick_cycles ? cycles : report_.max_tick_cycles;
    report_.sum_tick_cycles += cycles;
    ++report_.timed_ticks;
    last_tick_overran_ = cycles > config_.tick_period_us * config_.cycles_per_us;
    if (last_tick_overran_) {
      ++report_.overrun_count;
    }
  }

  static constexpr float kMinimumBusVoltageV = 0.5F;
  // A brake's controller starts from rest: its observer needs this long to
  // see the wheels turn before their estimated speeds can say they stopped.
  static constexpr std::uint32_t kBrakeSettleUs = 50000;

  Board board_;
  const hal::SensorLink* link_;
  Controller& controller_;
  const AppConfig& config_;
  DriveStateMachine& state_machine_;
  StopSupervisor& stops_;
  MotionCommand& motion_;
  const ParameterServer& parameters_;
  ExcitationRun& excitation_;
  SafetyMonitor safety_;
  SafetySample safety_sample_;
  Input input_{};  // the controller's, filled in place each tick
  control::CurrentOffsetEstimator<float> current_offset_;
  Eigen::Matrix3f twist_from_wheel_;  // wheel-speed mode's reference -> the controller's twist
  EncoderTotals totals_;
  SpscSlot<TickHandover> handover_;
  float tick_period_s_;
  float wheel_radius_m_;  // the geometry's double, converted once
  float rad_per_count_;
  float rad_s_per_count_;  // a count in one tick as a speed: a multiply, not a division a wheel
  std::uint32_t brake_settle_ticks_;
  WindingConstants winding_;
  bool have_motor_constants_;  // the winding checks run

  std::array<std::uint16_t, 3> previous_counts_{};
  bool have_previous_counts_ = false;
  hal::BridgeMode last_bridge_ = hal::BridgeMode::coast;  // what the bridges did in the last period
  bool last_tick_overran_ = false;
  std::uint32_t ticks_without_sample_ = 0;
  std::uint64_t tick_count_ = 0;
  TickReport report_;
};

}  // namespace kiwi::firmware
