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
                                 const control::PlantEffects& effects, const WiringFaults& faults)
    : simulator_(parameters, period_s, effects), faults_(faults), period_s_(period_s) {
  for (int i = 0; i < 3; ++i) {
    const auto& motor = parameters.motors[static_cast<std::size_t>(i)];
    back_emf_v_per_rad_s_(i) = motor.speed_constant_v_s_per_rad / parameters.gear_ratio;
  }
  simulator_.reset();
}

void DrivetrainPlant::step(const ActuatorCommand& command) {
  const Eigen::Vector3d twist_before = body_twist();
  switch (command.mode) {
    case hal::BridgeMode::drive:
      if (faults_.any()) {
        drive_through_faults(command);
      } else {
        simulator_.set_duties(Eigen::Vector3d(command.duty[0], command.duty[1], command.duty[2]));
      }
      break;
    case hal::BridgeMode::brake:
      simulator_.set_duties(Eigen::Vector3d::Zero());
      break;
    case hal::BridgeMode::coast:
      simulator_.set_voltages(back_emf_v_per_rad_s_.cwiseProduct(simulator_.wheel_speed_rad_s()));
      break;
  }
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

void DrivetrainPlant::drive_through_faults(const ActuatorCommand& command) {
  // An open lead leaves its motor coasting: bridge voltage = back-EMF, no current.
  Eigen::Vector3d voltage_v = back_emf_v_per_rad_s_.cwiseProduct(simulator_.wheel_speed_rad_s());
  for (std::size_t c = 0; c < 3; ++c) {
    if (!faults_.open_lead[c]) {
      const double polarity = faults_.motor_reversed[c] ? -1.0 : 1.0;
      voltage_v(static_cast<Eigen::Index>(faults_.motor_of_channel[c])) =
          polarity * static_cast<double>(command.duty[c]) * simulator_.bus_voltage_v();
    }
  }
  simulator_.set_voltages(voltage_v);
}

SensorSample DrivetrainPlant::sample() const {
  SensorSample sample;
  sample.encoder_counts = simulator_.encoder_counts();
  const Eigen::Vector3d& current = simulator_.measured_currents_a();
  for (std::size_t c = 0; c < 3; ++c) {
    // The current sense sits in the channel's bridge: it sees its motor's current, reversed with the leads.
    const double polarity = faults_.motor_reversed[c] ? -1.0 : 1.0;
    sample.motor_current_a[c] =
        static_cast<float>(polarity * current(static_cast<Eigen::Index>(faults_.motor_of_channel[c])));
    if (faults_.dead_encoder[c]) {
      sample.encoder_counts[c] = 0;
    } else if (faults_.encoder_reversed[c]) {
      sample.encoder_counts[c] = static_cast<std::uint16_t>(-sample.encoder_counts[c]);
    }
  }
  sample.bus_voltage_v = static_cast<float>(simulator_.bus_voltage_v());
  sample.currents_valid = true;
  return sample;
}

}  // namespace kiwi::hil
