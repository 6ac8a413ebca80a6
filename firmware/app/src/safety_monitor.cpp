#include "kiwi/firmware/safety_monitor.hpp"

#include <cmath>

#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {
namespace {

// Counts consecutive ticks of a condition; true once it lasted trip_ticks.
bool persists(bool condition, std::uint32_t& count, std::uint32_t trip_ticks) {
  if (!condition) {
    count = 0;
    return false;
  }
  if (count < trip_ticks) {
    ++count;
  }
  return count >= trip_ticks;
}

}  // namespace

std::uint16_t SafetyMonitor::check(const SafetySample& sample, const SafetyLimits& limits) {
  namespace fault = protocol::fault;
  std::uint16_t tripped = 0;
  const auto trip = [&tripped](bool condition, std::uint16_t bit) {
    if (condition) {
      tripped = static_cast<std::uint16_t>(tripped | bit);
    }
  };

  bool over_current = false;
  bool innovation_high = false;
  for (std::size_t w = 0; w < 3; ++w) {
    over_current = over_current || std::fabs(sample.motor_current_a[w]) > limits.over_current_a;
    innovation_high =
        innovation_high || std::fabs(sample.angle_innovation_rad[w]) > limits.innovation_limit_rad;
    const bool stalled = sample.power_stage_on &&
                         std::fabs(sample.motor_voltage_v[w]) > limits.stall_voltage_v &&
                         std::fabs(sample.wheel_speed_rad_s[w]) < limits.stall_speed_rad_s;
    trip(persists(stalled, stall_ticks_[w], limits.stall_ticks), fault::stalled_wheel);
  }
  trip(persists(over_current, over_current_ticks_, limits.over_current_ticks), fault::over_current);
  trip(persists(sample.power_stage_on && sample.innovation_valid && innovation_high, innovation_ticks_,
                limits.innovation_ticks),
       fault::encoder_fault);
  // A glitch trips at once: the observer absorbs a jump within a few ticks,
  // too fast for the innovation check, but the controller has already
  // answered it with a current spike.
  if (sample.encoders_valid) {
    bool jumped = false;
    for (std::size_t w = 0; w < 3; ++w) {
      jumped = jumped || (have_previous_encoder_speed_ &&
                          std::fabs(sample.encoder_speed_rad_s[w] - previous_encoder_speed_rad_s_[w]) >
                              limits.encoder_jump_rad_s);
    }
    trip(sample.power_stage_on && jumped, fault::encoder_fault);
    previous_encoder_speed_rad_s_ = sample.encoder_speed_rad_s;
    have_previous_encoder_speed_ = true;
  }
  // Under-voltage matters only while the power stage is on: the logic may run
  // from USB or a separate supply while the motor supply is still off.
  trip(persists(sample.power_stage_on && sample.bus_voltage_v < limits.bus_under_voltage_v,
                under_voltage_ticks_, limits.bus_voltage_ticks),
       fault::bus_under_voltage);
  trip(persists(sample.bus_voltage_v > limits.bus_over_voltage_v, over_voltage_ticks_,
                limits.bus_voltage_ticks),
       fault::bus_over_voltage);
  trip(persists(sample.tick_overran, consecutive_overruns_, limits.overrun_trip_count), fault::tick_overrun);
  trip(sample.driver_fault, fault::driver_fault);

  bool offset_seen = false;
  bool residual_high = false;
  for (std::size_t w = 0; w < 3; ++w) {
    const bool measured = sample.currents_measured;
    const bool open = measured && sample.winding_valid &&
                      std::fabs(sample.winding_voltage_v[w]) > limits.open_circuit_voltage_v &&
                      std::fabs(sample.motor_current_a[w]) < limits.open_circuit_current_a;
    trip(persists(open, open_circuit_ticks_[w], limits.open_circuit_ticks), fault::motor_open_circuit);
    offset_seen = offset_seen || (measured && sample.currentless[w] &&
                                  std::fabs(sample.motor_current_a[w]) > limits.current_offset_limit_a);
    // An open winding also breaks the equation; open_circuit names it better.
    const float residual_limit_v = limits.current_residual_limit_v +
                                   limits.current_residual_fraction * std::fabs(sample.winding_voltage_v[w]);
    residual_high = residual_high ||
                    (measured && sample.winding_valid && !open &&
                     std::fabs(sample.winding_voltage_v[w] - sample.winding_drop_v[w]) > residual_limit_v);
  }
  trip(persists(offset_seen, current_offset_ticks_, limits.current_offset_ticks), fault::current_sense);
  trip(persists(residual_high, current_residual_ticks_, limits.current_residual_ticks), fault::current_sense);
  return tripped;
}

void SafetyMonitor::reset() {
  *this = SafetyMonitor{};
}

}  // namespace kiwi::firmware
