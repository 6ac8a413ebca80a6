// The per-tick safety checks. Each check trips only after its condition held
// for its trip time (counted in ticks), so one noisy sample does not stop the
// robot; what trips is latched by the state machine until fault reset.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "kiwi/firmware/float_bits.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

struct SafetyLimits {
  float over_current_a = 15.0F;
  std::uint32_t over_current_ticks = 5;
  float stall_voltage_v = 6.0F;
  float stall_speed_rad_s = 0.5F;
  std::uint32_t stall_ticks = 500;
  float innovation_limit_rad = 0.5F;
  std::uint32_t innovation_ticks = 20;
  // An encoder speed (count difference per tick) that changes by more than
  // this from one tick to the next is a glitch: 50 rad/s in 1 ms is over ten
  // times what the motors can do even to a wheel in the air, and 125 counts
  // at 15 748 counts per wheel revolution.
  float encoder_jump_rad_s = 50.0F;
  float bus_under_voltage_v = 9.0F;
  float bus_over_voltage_v = 30.0F;
  std::uint32_t bus_voltage_ticks = 10;
  std::uint32_t overrun_trip_count = 3;
  // Current-sense plausibility (docs/firmware.md, "Safety reactions"). A
  // healthy winding carries |u - k_e*w| / R; at 4 V that is >= 1.8 A even
  // with R 30 % high, so < 0.3 A means no current path (noise is ~0.02 A).
  float open_circuit_voltage_v = 4.0F;
  float open_circuit_current_a = 0.3F;
  std::uint32_t open_circuit_ticks = 20;
  // Bridges open: no current can flow, so a reading is the sensor's offset.
  float current_offset_limit_a = 0.5F;
  std::uint32_t current_offset_ticks = 50;
  // Driving: the winding equation u - k_e*w = R*i must hold within
  // limit + fraction * |u - k_e*w| (the fraction covers R's tolerance and a
  // hot winding: copper +0.39 %/K).
  float current_residual_limit_v = 1.5F;
  float current_residual_fraction = 0.3F;
  std::uint32_t current_residual_ticks = 50;
};

// What one tick saw. Speeds, voltages and innovations count only while the
// drive controls the motors (power_stage_on).
struct SafetySample {
  std::array<float, 3> motor_current_a{};
  std::array<float, 3> motor_voltage_v{};
  std::array<float, 3> wheel_speed_rad_s{};
  std::array<float, 3> angle_innovation_rad{};
  bool innovation_valid = false;  // false in open-loop voltage mode: no observer
  float bus_voltage_v = 0.0F;
  bool power_stage_on = false;
  bool tick_overran = false;  // the previous tick took longer than the period
  bool driver_fault = false;
  // Current-sense plausibility, from the measured currents (false: no shunts
  // or no motor constants configured).
  bool currents_measured = false;
  // The bridges were open over the last period and the wheel's back-EMF is
  // well below the bus (the freewheel diodes block): no current can flow.
  std::array<bool, 3> currentless{};
  bool winding_valid = false;  // the previous period was driven: winding_voltage_v is meaningful
  std::array<float, 3> winding_voltage_v{};  // u - k_e*w over the previous period
  std::array<float, 3> winding_drop_v{};     // R * measured current
  // An excitation run measures the very constants (R, k_e) the winding
  // equation takes from the parameter set: its residual is not a sensor
  // fault then. The open-circuit and offset checks need no constants and stay.
  bool motor_constants_under_test = false;
  // Wheel speed from this tick's encoder increment (encoders_valid: there was a previous count).
  std::array<float, 3> encoder_speed_rad_s{};
  bool encoders_valid = false;
};

class SafetyMonitor {
 public:
  // Fault bits (protocol::fault::*) whose condition has now lasted its trip time.
  // Inline: the tick's sample is still in registers.
  [[gnu::always_inline]] inline std::uint16_t check(const SafetySample& sample, const SafetyLimits& limits);
  void reset() { *this = SafetyMonitor{}; }

 private:
  // Counts consecutive ticks of a condition; true once it lasted trip_ticks.
  static bool persists(bool condition, std::uint32_t& count, std::uint32_t trip_ticks) {
    if (!condition) {
      count = 0;
      return false;
    }
    if (count < trip_ticks) {
      ++count;
    }
    return count >= trip_ticks;
  }

  std::uint32_t over_current_ticks_ = 0;
  std::array<std::uint32_t, 3> stall_ticks_{};
  std::uint32_t innovation_ticks_ = 0;
  std::uint32_t under_voltage_ticks_ = 0;
  std::uint32_t over_voltage_ticks_ = 0;
  std::uint32_t consecutive_overruns_ = 0;
  std::array<std::uint32_t, 3> open_circuit_ticks_{};
  std::uint32_t current_offset_ticks_ = 0;
  std::uint32_t current_residual_ticks_ = 0;
  std::array<float, 3> previous_encoder_speed_rad_s_{};
  bool have_previous_encoder_speed_ = false;
};

inline std::uint16_t SafetyMonitor::check(const SafetySample& sample, const SafetyLimits& limits) {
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
    over_current = over_current || magnitude_above(sample.motor_current_a[w], limits.over_current_a);
    innovation_high =
        innovation_high || magnitude_above(sample.angle_innovation_rad[w], limits.innovation_limit_rad);
    const bool stalled = sample.power_stage_on &&
                         magnitude_above(sample.motor_voltage_v[w], limits.stall_voltage_v) &&
                         magnitude_below(sample.wheel_speed_rad_s[w], limits.stall_speed_rad_s);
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
                          magnitude_above(sample.encoder_speed_rad_s[w] - previous_encoder_speed_rad_s_[w],
                                          limits.encoder_jump_rad_s));
    }
    trip(sample.power_stage_on && jumped, fault::encoder_fault);
    previous_encoder_speed_rad_s_ = sample.encoder_speed_rad_s;
    have_previous_encoder_speed_ = true;
  }
  // Under-voltage matters only while the power stage is on: the logic may run
  // from USB or a separate supply while the motor supply is still off.
  trip(persists(sample.power_stage_on && below(sample.bus_voltage_v, limits.bus_under_voltage_v),
                under_voltage_ticks_, limits.bus_voltage_ticks),
       fault::bus_under_voltage);
  trip(persists(above(sample.bus_voltage_v, limits.bus_over_voltage_v), over_voltage_ticks_,
                limits.bus_voltage_ticks),
       fault::bus_over_voltage);
  trip(persists(sample.tick_overran, consecutive_overruns_, limits.overrun_trip_count), fault::tick_overrun);
  trip(sample.driver_fault, fault::driver_fault);

  bool offset_seen = false;
  bool residual_high = false;
  for (std::size_t w = 0; w < 3; ++w) {
    const bool measured = sample.currents_measured;
    const bool open = measured && sample.winding_valid &&
                      magnitude_above(sample.winding_voltage_v[w], limits.open_circuit_voltage_v) &&
                      magnitude_below(sample.motor_current_a[w], limits.open_circuit_current_a);
    trip(persists(open, open_circuit_ticks_[w], limits.open_circuit_ticks), fault::motor_open_circuit);
    offset_seen = offset_seen || (measured && sample.currentless[w] &&
                                  magnitude_above(sample.motor_current_a[w], limits.current_offset_limit_a));
    // An open winding also breaks the equation; open_circuit names it better.
    const float residual_limit_v = limits.current_residual_limit_v +
                                   limits.current_residual_fraction * std::fabs(sample.winding_voltage_v[w]);
    residual_high =
        residual_high ||
        (measured && sample.winding_valid && !open && !sample.motor_constants_under_test &&
         magnitude_above(sample.winding_voltage_v[w] - sample.winding_drop_v[w], residual_limit_v));
  }
  trip(persists(offset_seen, current_offset_ticks_, limits.current_offset_ticks), fault::current_sense);
  trip(persists(residual_high, current_residual_ticks_, limits.current_residual_ticks), fault::current_sense);
  return tripped;
}

}  // namespace kiwi::firmware
