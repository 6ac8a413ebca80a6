// The simulated drivetrain behind kiwi-plant (and kiwi-fw --plant sim): the
// control library's PlantSimulator (continuous model of Raj & Czmerk 2017,
// RK4 sub-steps, optional friction, PWM quantisation, bus sag, current noise,
// rotating-frame load) driven by H-bridge commands, plus the true pose in the
// global frame, which the simulator itself does not track.
//
// Bridge modes: drive applies the duties, brake shorts the motors, coast opens
// the bridges (the control library's bridge model, kiwi/control/h_bridge.hpp).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "kiwi/control/h_bridge.hpp"
#include "kiwi/control/plant_simulator.hpp"
#include "kiwi/model/parameters.hpp"
#include "plant_link.hpp"
#include "wiring_faults.hpp"

namespace kiwi::hil {

struct Pose {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
};

// Everything the real robot has: friction, PWM steps, bus sag, noisy and
// offset current sensing, whole encoder counts, the rotating body frame.
control::PlantEffects realistic_effects(std::uint32_t noise_seed);

// The effects a tool's options ask for (kiwi-plant, kiwi-ident simulate):
// the linear model alone when ideal, else the realistic ones; a Coulomb
// friction of at least 0 replaces the default one at every wheel.
control::PlantEffects chosen_effects(bool ideal, std::uint32_t noise_seed, double coulomb_nm);

class DrivetrainPlant {
 public:
  DrivetrainPlant(const model::Parameters& parameters, double period_s, const control::PlantEffects& effects,
                  const WiringFaults& faults = {});

  // Wheels in the air (lifted: no body to move, as on blocks) or on the floor.
  // Starts the drivetrain afresh at rest (lift and set down a robot at rest);
  // the encoders keep their counts and the pose stays.
  void set_lifted(bool lifted);
  [[nodiscard]] bool lifted() const { return lifted_; }

  // One period with the bridges as commanded (held over the period), per channel.
  void step(const ActuatorCommand& command);
  // What the drive's inputs read, per channel (through the wiring faults).
  [[nodiscard]] SensorSample sample() const;

  [[nodiscard]] double time_s() const { return static_cast<double>(steps_) * period_s_; }
  [[nodiscard]] const Pose& pose() const { return pose_; }
  [[nodiscard]] Eigen::Vector3d body_twist() const { return simulator_.body_twist(); }  // [ξ̇ η̇ φ̇z]
  [[nodiscard]] Eigen::Vector3d wheel_speed_rad_s() const { return simulator_.wheel_speed_rad_s(); }
  [[nodiscard]] Eigen::Vector3d motor_current_a() const { return simulator_.current_a(); }
  [[nodiscard]] Eigen::Vector3d motor_voltage_v() const { return simulator_.applied_voltage_v(); }
  [[nodiscard]] double bus_voltage_v() const { return simulator_.bus_voltage_v(); }
  [[nodiscard]] double peak_current_a() const { return peak_current_a_; }

 private:
  model::Parameters parameters_;
  control::PlantEffects effects_;
  control::PlantSimulator<double> simulator_;
  WiringFaults faults_;
  std::array<std::uint16_t, 3> count_offset_{};  // counts before the last lift or set-down
  bool lifted_ = false;
  double period_s_;
  Pose pose_;
  std::uint64_t steps_ = 0;
  double peak_current_a_ = 0.0;
};

}  // namespace kiwi::hil
