#include "drivetrain_plant.hpp"

#include <cmath>

namespace kiwi::hil {

control::PlantEffects realistic_effects(std::uint32_t noise_seed) {
  control::PlantEffects effects;
  effects.rotating_frame = true;
  effects.pwm_quantisation = true;
  effects.bus_sag = true;
  effects.encoder_quantisation = true;
  effects.current_noise = true;
  effects.current_offset = true;
  effects.friction = true;
  effects.noise_seed = noise_seed;
  return effects;
}

DrivetrainPlant::DrivetrainPlant(const model::Parameters& parameters, double period_s,
                                 const control::PlantEffects& effects)
    : simulator_(parameters, period_s, effects), period_s_(period_s) {
  simulator_.reset();
}

void DrivetrainPlant::step(const ActuatorCommand& command) {
  const Eigen::Vector3d twist_before = body_twist();
  const bool drive = command.mode == hal::BridgeMode::drive;
  const bool open = command.mode == hal::BridgeMode::coast;
  control::set_bridges(
      simulator_,
      drive ? Eigen::Vector3d(command.duty[0], command.duty[1], command.duty[2]) : Eigen::Vector3d::Zero(),
      {open, open, open});
  simulator_.advance();
  peak_current_a_ = std::fmax(peak_current_a_, simulator_.current_a().cwiseAbs().maxCoeff());
  // Pose: trapezoidal twist, rotated at the mid-period heading.
  const Eigen::Vector3d twist = 0.5 * (twist_before + body_twist());
  const double mid_heading = pose_.heading_rad + 0.5 * twist(2) * period_s_;
  const double c = std::cos(mid_heading);
  const double s = std::sin(mid_heading);
  pose_.x_m += (c * twist(0) - s * twist(1)) * period_s_;
  pose_.y_m += (s * twist(0) + c * twist(1)) * period_s_;
  pose_.heading_rad += twist(2) * period_s_;
  ++steps_;
}

SensorSample DrivetrainPlant::sample() const {
  SensorSample sample;
  sample.encoder_counts = simulator_.encoder_counts();
  const Eigen::Vector3d& current = simulator_.measured_currents_a();
  for (int i = 0; i < 3; ++i) {
    sample.motor_current_a[static_cast<std::size_t>(i)] = static_cast<float>(current(i));
  }
  sample.bus_voltage_v = static_cast<float>(simulator_.bus_voltage_v());
  sample.currents_valid = true;
  return sample;
}

}  // namespace kiwi::hil
