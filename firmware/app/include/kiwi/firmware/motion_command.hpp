// The motion command and the reference that follows it: accepts twist,
// wheel-speed and voltage frames (alive counter, limits), watches for the
// command timeout, and ramps the reference towards the command (or to zero
// during a stop) at the acceleration limits. An excitation the drive runs
// itself (excitation_run.hpp) sets the open-loop voltage in place of the
// frames', which then only keep the command alive.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "kiwi/firmware/float_bits.hpp"
#include "kiwi/firmware/frame_sender.hpp"
#include "kiwi/firmware/motion_limits.hpp"
#include "kiwi/firmware/parameter_server.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

class MotionCommand {
 public:
  // Before enabling in `mode`: zero reference, no command yet, a fresh timer.
  void start(protocol::DriveMode mode) {
    mode_ = mode;
    stop();
    have_alive_ = false;
    seen_ = false;
    ticks_since_command_ = 0;
  }

  // The power stage went off: nothing to follow.
  void stop() {
    reference_.setZero();
    target_.setZero();
    end_excitation();
    braking_ = false;
  }

  // The open-loop voltage of an excitation the drive runs, from the next tick on.
  void excite(const Vector3f& voltage_v) {
    excitation_v_ = voltage_v;
    excited_ = true;
  }
  void end_excitation() {
    excitation_v_.setZero();
    excited_ = false;
  }

  // In open-loop voltage mode, a floor run that ended beyond its excursion
  // bound or in a controlled stop (excitation_run.hpp): the controller brakes
  // the wheels to rest from this tick on, where 0 V would let a robot roll
  // on for metres. The host's voltages apply again once the brake ends
  // (brake_tick); a power stage that goes off ends it too.
  void brake() {
    end_excitation();
    braking_ = mode_ == protocol::DriveMode::open_loop_voltage;
    brake_ticks_ = 0;
  }
  [[nodiscard]] bool braking() const { return braking_; }
  // Whether the brake starts in this tick (its controller starts afresh):
  // no braking tick has been counted yet.
  [[nodiscard]] bool brake_starts() const { return braking_ && brake_ticks_ == 0; }
  // Once per braking tick: the brake ends at rest once the controller had
  // settle_ticks to take hold, or after limit_ticks.
  void brake_tick(bool at_rest, std::uint32_t settle_ticks, std::uint32_t limit_ticks) {
    ++brake_ticks_;
    if ((at_rest && brake_ticks_ > settle_ticks) || brake_ticks_ > limit_ticks) {
      braking_ = false;
    }
  }

  // A motion frame; false when refused (and counted).
  bool accept(protocol::DriveMode mode, Vector3f value, std::uint8_t alive, bool motion_allowed,
              const DriveLimits& limits, const Eigen::Matrix3f& wheel_from_twist,
              BadInputCounters& bad_input) {
    if (!motion_allowed || mode != mode_) {
      count(bad_input.wrong_state);
      return false;
    }
    if (have_alive_) {
      const auto advance = static_cast<std::uint8_t>(alive - last_alive_);
      if (advance == 0 || advance > kMaxAliveAdvance) {
        count(bad_input.stale_alive);
        // A longer jump forward (more frames lost than a frame may skip) is
        // refused, and the next frame after it is in sequence again: else one
        // burst of lost frames locks the commander out until its counter wraps.
        if (advance != 0 && advance < kBackwards) {
          last_alive_ = alive;
        }
        return false;
      }
    }
    switch (mode) {
      case protocol::DriveMode::twist:
        limited_ = limit_twist(value, limits.max_linear_speed, limits.max_angular_speed, wheel_from_twist,
                               limits.max_wheel_speed);
        break;
      case protocol::DriveMode::wheel_speed:
        limited_ = limit_each(value, limits.max_wheel_speed);
        break;
      case protocol::DriveMode::open_loop_voltage:
        limited_ = limit_each(value, limits.max_motor_voltage);
        break;
    }
    target_ = value;
    have_alive_ = true;
    last_alive_ = alive;
    seen_ = true;
    ticks_since_command_ = 0;
    return true;
  }

  // One tick while following commands; true when the command timed out. Until
  // the first motion frame after enabling the drive holds zero for the longer
  // first-command window, so a commander may wait for the heartbeat first.
  bool timed_out_after_tick(const DriveLimits& limits) {
    ++ticks_since_command_;
    return ticks_since_command_ > (seen_ ? limits.command_timeout_ticks : limits.first_command_timeout_ticks);
  }

  // The reference of this tick: towards the command, or to zero when stopping or braking
  // (at the quick-stop rate when `quick`).
  void update_reference(bool power_stage_on, bool stopping, bool quick, const DriveLimits& limits,
                        float wheel_radius_m, float tick_period_s) {
    if (!power_stage_on) {
      reference_.setZero();
      return;
    }
    Vector3f target = stopping || braking_ ? Vector3f::Zero() : target_;
    if (excited_ && !stopping && mode_ == protocol::DriveMode::open_loop_voltage) {
      target = excitation_v_;  // the drive's own excitation, not the host's voltages
    }
    if (equal3(reference_, target)) {
      return;  // every ramp below leaves a reference at its target
    }
    switch (mode_) {
      case protocol::DriveMode::twist:
        reference_ =
            ramp_twist(reference_, target,
                       (quick ? limits.quick_stop_linear_decel : limits.max_linear_accel) * tick_period_s,
                       (quick ? limits.quick_stop_angular_decel : limits.max_angular_accel) * tick_period_s);
        break;
      case protocol::DriveMode::wheel_speed: {
        // Quick stops decelerate the wheels as fast as the quick-stop linear
        // deceleration allows at the wheel rim.
        const float accel = quick ? limits.quick_stop_linear_decel / wheel_radius_m : limits.max_wheel_accel;
        reference_ = ramp_each(reference_, target, accel * tick_period_s);
        break;
      }
      case protocol::DriveMode::open_loop_voltage:
        // Identification wants steps; stops are immediate.
        reference_ = target;
        break;
    }
  }

  [[nodiscard]] protocol::DriveMode mode() const { return mode_; }
  [[nodiscard]] const Vector3f& reference() const { return reference_; }
  [[nodiscard]] bool seen() const { return seen_; }
  [[nodiscard]] bool limited() const { return limited_; }

 private:
  static constexpr std::uint8_t kMaxAliveAdvance = 8;
  static constexpr std::uint8_t kBackwards = 128;  // an advance from here on is a step back (mod 256)

  protocol::DriveMode mode_ = protocol::DriveMode::twist;
  Vector3f target_ = Vector3f::Zero();
  Vector3f reference_ = Vector3f::Zero();
  Vector3f excitation_v_ = Vector3f::Zero();
  bool excited_ = false;
  bool braking_ = false;
  std::uint32_t brake_ticks_ = 0;
  bool have_alive_ = false;
  std::uint8_t last_alive_ = 0;
  bool seen_ = false;
  bool limited_ = false;
  std::uint32_t ticks_since_command_ = 0;
};

}  // namespace kiwi::firmware
