// The run-time drive controllers, all with the same three member functions
// (reset, set_twist_command, step) so the firmware application can be a
// template over any of them:
//   DriveController<Scalar>      steady-state Kalman observer + cross-coupled LQR
//                                with integral action (double on the host, float
//                                on Cortex-M4F);
//   PerWheelPiController<Scalar> the baseline, three independent cascaded PI loops
//                                (per_wheel_pi.hpp);
//   FixedPointDriveController    the DriveController in Q-format integers for
//                                FPU-less MCUs (fixed_point_controller.hpp).
// No heap, no exceptions, no virtual calls; all state is fixed-size.
//
// Why the observer never sees an absolute wheel angle: at top speed a float
// angle loses a count of resolution within minutes. The observer keeps
// e = φ̂ − φ_measured instead, which stays within a few counts, and the
// encoder enters only as the integer-exact increment since the last tick:
//   predicted   e⁻ = e + Δφ̂ − Δφ_measured,   Δφ̂ = Ad(φ,[ω i])·x̂ + Bd(φ,u)·u
//   innovation  ν_φ = φ_measured − φ̂⁻ = −e⁻
#pragma once

#include <Eigen/Core>

#include "kiwi/control/drive_gains.hpp"
#include "kiwi/control/reference_shaper.hpp"
#include "kiwi/control/saturation.hpp"

namespace kiwi::control {

template <typename Scalar>
struct ControlInput {
  Eigen::Matrix<Scalar, 3, 1>
      wheel_angle_increment_rad;  // since the last tick, from encoder count differences
  Eigen::Matrix<Scalar, 3, 1> motor_current_a;
  bool currents_valid = false;
  Scalar bus_voltage_v{};
};

template <typename Scalar>
struct ControlOutput {
  Eigen::Matrix<Scalar, 3, 1> voltage_v;
  Eigen::Matrix<Scalar, 3, 1> estimated_wheel_speed_rad_s;
  Eigen::Matrix<Scalar, 3, 1> estimated_current_a;
  Eigen::Matrix<Scalar, 3, 1> angle_innovation_rad;
  bool voltage_saturated = false;
};

// Multiply-adds per tick of DriveController::step, counted from the code below.
struct TickCost {
  static constexpr int prediction = 6 * 6 + 6 * 3 + 3 * 6 + 3 * 3;  // Ad, Bd without the angle columns
  static constexpr int correction_with_currents = 9 * 6;
  static constexpr int correction_angles_only = 9 * 3;
  static constexpr int feedback = 3 * 9 + 3;  // K·[ω̃ ĩ z] and the integrator's ·ts
  static constexpr int observer_and_feedback = prediction + correction_with_currents + feedback;
  static constexpr int dense_observer_and_feedback = 9 * 9 + 9 * 3 + 9 * 6 + 3 * 9;  // 189
  // Reference path and feedforward: twist→wheel speed and accel (2·9), steady
  // current (3), acceleration current (9), rotating frame (twist 9, force 4,
  // currents 6), voltage (3 + 3), back-EMF for the limit (3) and its scaling (3).
  static constexpr int reference_and_feedforward = 18 + 3 + 9 + 19 + 6 + 6;
};

template <typename Scalar>
class DriveController {
 public:
  using Vector = Eigen::Matrix<Scalar, 3, 1>;
  using Input = ControlInput<Scalar>;
  using Output = ControlOutput<Scalar>;
  using Gains = DriveGains<Scalar>;

  explicit DriveController(const Gains& gains)
      : gains_(gains),
        shaper_(gains.wheel_speeds_from_twist, gains.pitch_radius_m, gains.wheel_speed_limit_rad_s,
                gains.twist_accel_limit, gains.twist_jerk_limit, gains.ts_s) {
    reset();
  }
  explicit DriveController(const ControllerGains<Scalar>& gains) : DriveController(gains.mimo) {}

  void reset() {
    shaper_.reset();
    angle_error_rad_.setZero();
    dynamics_.setZero();
    integrator_rad_.setZero();
    last_voltage_v_.setZero();
    angle_innovation_rad_.setZero();
    measured_increment_rad_.setZero();
    bus_voltage_v_ = Scalar(0);
  }

  void set_twist_command(const Vector& twist) { shaper_.set_command(twist); }

  void set_saturation_mode(SaturationMode mode) { saturation_mode_ = mode; }
  void set_rotating_frame_feedforward(bool enabled) { rotating_frame_feedforward_ = enabled; }

  // One tick: observe(in) then control(), split so each half can be timed
  // (instruction counts on target) on its own; step is exactly the two.
  Output step(const Input& in) {
    observe(in);
    return control();
  }

  // Observer half of the tick: predict with the voltage applied during the
  // last period, correct with the encoder increments (and currents). Keeps
  // what control() needs from the input.
  void observe(const Input& in) {
    const Eigen::Matrix<Scalar, 6, 1> predicted =
        gains_.dynamics.lazyProduct(dynamics_) + gains_.dynamics_from_voltage.lazyProduct(last_voltage_v_);
    const Vector predicted_increment = gains_.angle_from_dynamics.lazyProduct(dynamics_) +
                                       gains_.angle_from_voltage.lazyProduct(last_voltage_v_);
    const Vector predicted_angle_error =
        angle_error_rad_ + (predicted_increment - in.wheel_angle_increment_rad);
    const Vector angle_innovation = -predicted_angle_error;

    // --- correct.
    Eigen::Matrix<Scalar, 9, 1> correction;
    if (in.currents_valid) {
      Eigen::Matrix<Scalar, 6, 1> innovation;
      innovation.template head<3>() = angle_innovation;
      innovation.template tail<3>() = in.motor_current_a - predicted.template tail<3>();
      correction = gains_.observer_gain.lazyProduct(innovation);
    } else {
      correction = gains_.observer_gain_angles.lazyProduct(angle_innovation);
    }
    angle_error_rad_ = predicted_angle_error + correction.template head<3>();
    dynamics_ = predicted + correction.template tail<6>();
    angle_innovation_rad_ = angle_innovation;
    measured_increment_rad_ = in.wheel_angle_increment_rad;
    bus_voltage_v_ = in.bus_voltage_v;
  }

  // Control half of the tick, on the state observe() left: reference and
  // feedforward, state feedback, saturation, integrators.
  Output control() {
    Output out;
    // --- reference and feedforward.
    shaper_.step();
    const Vector speed_ref = shaper_.wheel_speeds();
    Vector current_ref = gains_.current_per_wheel_speed.cwiseProduct(speed_ref) +
                         gains_.current_per_wheel_accel.lazyProduct(shaper_.wheel_accels());
    if (rotating_frame_feedforward_) {
      // The body needs m·ω×v to turn its velocity with it; the linear model has
      // no such term. Taken from the estimated twist, so it cancels the load
      // the wheels actually feel, also while the twist lags its reference.
      const Vector twist = gains_.twist_from_wheel_speeds.lazyProduct(dynamics_.template head<3>());
      const Eigen::Matrix<Scalar, 2, 1> force(-gains_.body_mass_kg * twist(2) * twist(1),
                                              gains_.body_mass_kg * twist(2) * twist(0));
      current_ref += gains_.current_per_body_force.lazyProduct(force);
    }
    const Vector voltage_ff =
        gains_.resistance_ohm.cwiseProduct(current_ref) + gains_.back_emf_v_per_rad_s.cwiseProduct(speed_ref);

    // --- state feedback on the deviation from the reference state, with the
    // integrator z_k of the design model (z_{k+1} = z_k + ts·ω_r − Δφ_k).
    const Vector speed_estimate = dynamics_.template head<3>();
    Eigen::Matrix<Scalar, 9, 1> deviation;
    deviation.template head<3>() = speed_estimate - speed_ref;
    deviation.template segment<3>(3) = dynamics_.template tail<3>() - current_ref;
    deviation.template tail<3>() = integrator_rad_;
    const Vector demand = voltage_ff - gains_.feedback.lazyProduct(deviation);

    // --- voltage and current limit that keep the torque direction.
    switch (saturation_mode_) {
      case SaturationMode::keep_direction: {
        const Vector back_emf = gains_.back_emf_v_per_rad_s.cwiseProduct(speed_estimate);
        const Vector drive_limit = gains_.resistance_ohm * gains_.current_limit_a;
        const auto limited =
            limit_keeping_torque_direction<Scalar>(demand, back_emf, drive_limit, bus_voltage_v_);
        out.voltage_v = limited.voltage_v;
        out.voltage_saturated = limited.saturated;
        break;
      }
      case SaturationMode::scale_voltage: {
        const auto limited = saturate_keeping_direction<Scalar>(demand, bus_voltage_v_);
        out.voltage_v = limited.voltage_v;
        out.voltage_saturated = limited.saturated;
        break;
      }
      case SaturationMode::clip_each_wheel:
        out.voltage_v = clip_each_wheel<Scalar>(demand, bus_voltage_v_);
        out.voltage_saturated = (out.voltage_v - demand).cwiseAbs().maxCoeff() > Scalar(0);
        break;
    }
    last_voltage_v_ = out.voltage_v;
    // Integral of the wheel-angle error from the encoder itself, not from the
    // estimate: an unmodelled load (friction, the rotating frame) biases ω̂,
    // never the counted angle, so the robot's true speed reaches the command.
    // Anti-windup: conditional integration (frozen while the output is limited), and a clamp.
    if (!out.voltage_saturated) {
      integrator_rad_ += speed_ref * gains_.ts_s - measured_increment_rad_;
      integrator_rad_ =
          integrator_rad_.cwiseMax(-gains_.integrator_limit_rad).cwiseMin(gains_.integrator_limit_rad);
    }

    out.estimated_wheel_speed_rad_s = speed_estimate;
    out.estimated_current_a = dynamics_.template tail<3>();
    out.angle_innovation_rad = angle_innovation_rad_;
    return out;
  }

  [[nodiscard]] const Vector& integrator_rad() const { return integrator_rad_; }
  [[nodiscard]] const Vector& angle_error_rad() const { return angle_error_rad_; }
  [[nodiscard]] const ReferenceShaper<Scalar>& reference() const { return shaper_; }
  [[nodiscard]] const Gains& gains() const { return gains_; }

 private:
  Gains gains_;
  ReferenceShaper<Scalar> shaper_;
  Vector angle_error_rad_;
  Eigen::Matrix<Scalar, 6, 1> dynamics_;  // [ω̂; î]
  Vector integrator_rad_;
  Vector last_voltage_v_;
  // Handed from observe() to control() within one tick.
  Vector angle_innovation_rad_;
  Vector measured_increment_rad_;
  Scalar bus_voltage_v_{};
  SaturationMode saturation_mode_ = SaturationMode::keep_direction;
  bool rotating_frame_feedforward_ = true;
};

}  // namespace kiwi::control

#include "kiwi/control/fixed_point_controller.hpp"
#include "kiwi/control/per_wheel_pi.hpp"
