// The stop supervisor: how the motors stop when a fault latches or a quick
// stop is commanded. Command timeout and emergency stop ramp down (controlled
// stop, then brake); every other fault, or a fault while nothing is driven,
// stops at once (immediate stop, coast). It ends quick stops and controlled
// reactions at standstill, or when the slowest ramp's time has run out.
#pragma once

#include <cstdint>

#include "kiwi/firmware/state_machine.hpp"
#include "kiwi/hal/pwm.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

class StopSupervisor {
 public:
  explicit StopSupervisor(DriveStateMachine& state_machine) : state_machine_(state_machine) {}

  // Latches the faults and chooses how the motors stop.
  void raise(std::uint16_t bits) {
    if (bits == 0) {
      return;
    }
    const DriveState before = state_machine_.state();
    const bool was_driving = driving();
    state_machine_.raise_fault(bits);
    if ((bits & ~kControlledStopFaults) != 0 || !was_driving) {
      kind_ = Kind::immediate;
    } else if (before != DriveState::fault_reaction_active && before != DriveState::fault) {
      kind_ = Kind::controlled;
      stop_ticks_ = 0;
    }
    if (kind_ == Kind::immediate && state_machine_.state() == DriveState::fault_reaction_active &&
        before != DriveState::fault_reaction_active) {
      // Nothing to ramp down: the next tick completes the reaction with the bridges off.
      stop_ticks_ = 0;
    }
  }

  // The power stage is on and no immediate stop holds the motors.
  [[nodiscard]] bool driving() const { return state_machine_.power_stage_on() && kind_ != Kind::immediate; }
  [[nodiscard]] bool immediate() const { return kind_ == Kind::immediate; }

  // A quick stop or a controlled fault reaction: the reference ramps to zero.
  [[nodiscard]] bool ramping_down() const {
    const DriveState state = state_machine_.state();
    return state == DriveState::quick_stop_active ||
           (state == DriveState::fault_reaction_active && kind_ == Kind::controlled);
  }

  // Ramps at the quick-stop decelerations (quick stop, emergency stop).
  [[nodiscard]] bool at_quick_stop_rate() const {
    return state_machine_.state() == DriveState::quick_stop_active ||
           (state_machine_.faults() & protocol::fault::emergency_stop) != 0;
  }

  // A fault reset or a new enable: no stop in progress.
  void clear() { kind_ = Kind::none; }

  // An immediate reaction has nothing to wait for: it completes now.
  void complete_immediate_reaction() {
    if (state_machine_.state() == DriveState::fault_reaction_active && kind_ == Kind::immediate) {
      state_machine_.fault_reaction_complete();
    }
  }

  // Once per tick, after the outputs: ends the stop at rest or after limit_ticks.
  void complete(bool at_rest, std::uint32_t limit_ticks) {
    const DriveState state = state_machine_.state();
    if (state == DriveState::fault_reaction_active && kind_ == Kind::immediate) {
      state_machine_.fault_reaction_complete();
      return;
    }
    if (!ramping_down()) {
      stop_ticks_ = 0;
      return;
    }
    ++stop_ticks_;
    if (at_rest || stop_ticks_ > limit_ticks) {
      if (state == DriveState::quick_stop_active) {
        state_machine_.quick_stop_complete();
      } else {
        state_machine_.fault_reaction_complete();
      }
      stop_ticks_ = 0;
    }
  }

  // Hold (brake) after a controlled stop into fault; coast otherwise.
  [[nodiscard]] hal::BridgeMode resting_bridge_mode() const {
    return state_machine_.state() == DriveState::fault && kind_ == Kind::controlled ? hal::BridgeMode::brake
                                                                                    : hal::BridgeMode::coast;
  }

 private:
  enum class Kind : std::uint8_t { none, controlled, immediate };

  // Faults after which the motors must not be driven any more (the rest stop on a ramp).
  static constexpr std::uint16_t kControlledStopFaults =
      protocol::fault::command_timeout | protocol::fault::emergency_stop;

  DriveStateMachine& state_machine_;
  Kind kind_ = Kind::none;
  std::uint32_t stop_ticks_ = 0;
};

}  // namespace kiwi::firmware
