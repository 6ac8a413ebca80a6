#include "drivetrain_plant.hpp"

#include <cmath>

#include "kiwi/ident/capture.hpp"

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

control::PlantEffects chosen_effects(bool ideal, std::uint32_t noise_seed, double coulomb_nm) {
  control::PlantEffects effects = ideal ? control::PlantEffects{} : realistic_effects(noise_seed);
  if (coulomb_nm >= 0.0) {
    effects.coulomb_torque_nm = coulomb_nm;
  }
  return effects;
}

namespace {

// A drive whose tick spans several PWM periods averages its PWM-rate current
// samples over the tick; at one PWM period per tick it has the one sample.
// The capture record (ident/capture.hpp) and its fit rest on exactly that.
control::PlantEffects with_drive_current_sense(control::PlantEffects effects, double period_s) {
  effects.current_sense_period_mean = ident::is_decimated(period_s);
  return effects;
}

}  // namespace

DrivetrainPlant::DrivetrainPlant(const model::Parameters& parameters, double period_s,
                                 const control::PlantEffects& effects, const WiringFaults& faults)
    : parameters_(parameters),
      effects_(with_drive_current_sense(effects, period_s)),
      simulator_(parameters, period_s, effects_),
      faults_(faults),
      period_s_(period_s) {
  simulator_.reset();
}

void DrivetrainPlant::set_lifted(bool lifted) {
  if (lifted == lifted_) {
    return;
  }
  const std::array<std::uint16_t, 3> counts = simulator_.encoder_counts();
  for (std::size_t w = 0; w < 3; ++w) {
    count_offset_[w] = static_cast<std::uint16_t>(count_offset_[w] + counts[w]);
  }
  model::Parameters p = parameters_;
  if (lifted) {
    p.body.mass_kg = 0.0;  // wheels in the air: no body to move
  }
  simulator_ = control::PlantSimulator<double>(p, period_s_, effects_);
  simulator_.reset();
  lifted_ = lifted;
}

void DrivetrainPlant::step(const ActuatorCommand& command) {
  const Eigen::Vector3d twist_before = body_twist();
  // The bridges of the channels, wired to the motors as faults_ says: an open
  // lead or a coasting bridge leaves its motor's terminals to the back-EMF.
  Eigen::Vector3d duty = Eigen::Vector3d::Zero();
  std::array<bool, 3> open{};
  for (std::size_t c = 0; c < 3; ++c) {
    const std::size_t motor = faults_.motor_of_channel[c];
    const double polarity = faults_.motor_reversed[c] ? -1.0 : 1.0;
    open[motor] = command.mode == hal::BridgeMode::coast || faults_.open_lead[c];
    if (command.mode == hal::BridgeMode::drive && !open[motor]) {
      duty(static_cast<Eigen::Index>(motor)) = polarity * static_cast<double>(command.duty[c]);
    }
  }
  control::set_bridges(simulator_, duty, open);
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
  for (std::size_t w = 0; w < 3; ++w) {
    sample.encoder_counts[w] = static_cast<std::uint16_t>(sample.encoder_counts[w] + count_offset_[w]);
  }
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
