// The run-time drive controllers, all with the same three member functions
// (reset, set_twist_command, step: DriveControllerContract in
// controller_contract.hpp) so the firmware application can be a template over
// any of them:
//   DriveController<Scalar>      steady-state Kalman observer + cross-coupled LQR
//                                with integral action (double on the host, float
//                                on Cortex-M4F);
//   PerWheelPiController<Scalar> the baseline, three independent cascaded PI loops
//                                (per_wheel_pi.hpp);
//   FixedPointDriveController    the DriveController in Q-format integers for
//                                FPU-less MCUs (fixed_point_controller.hpp),
//                                behind FixedPointAdapter (fixed_point_adapter.hpp).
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
#include <array>
#include <cmath>
#include <cstddef>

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

// Identical motors and wheels 120° apart make the drivetrain invariant under
// permuting the wheels, so every 3×3 block of the ZOH model, of the Kalman gains
// and of the LQR gain is a·I + b·(11ᵀ − I) (checked when the controller is
// built). Such a block costs 4 multiply-adds on a 3-vector instead of 9:
// B·x = (a − b)·x + b·(x₁ + x₂ + x₃), the sum shared by every block it feeds.
template <typename Scalar>
struct WheelSymmetricBlock {
  Scalar own{};     // a − b
  Scalar common{};  // b

  // Nearest block of this form (mean diagonal, mean off-diagonal) and the
  // largest entry error of that projection.
  template <typename Derived>
  static WheelSymmetricBlock project(const Eigen::MatrixBase<Derived>& m, Scalar& largest_error) {
    const Scalar diagonal = (m(0, 0) + m(1, 1) + m(2, 2)) / Scalar(3);
    const Scalar off = (m(0, 1) + m(0, 2) + m(1, 0) + m(1, 2) + m(2, 0) + m(2, 1)) / Scalar(6);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        const Scalar error = std::fabs(m(r, c) - (r == c ? diagonal : off));
        largest_error = error > largest_error ? error : largest_error;
      }
    }
    return {diagonal - off, off};
  }
};

// Multiply-adds per tick of the observer and the state feedback
// (DriveController::observe and the feedback in control), counted from the code below.
struct TickCost {
  static constexpr int symmetric_block = 3 + 1;  // (a − b)·x and b·Σx
  // Wheel-symmetric form (what runs for the parameter sets in model/params):
  // prediction 3×3 blocks [ω i Δφ] ← [ω̂ î u], correction [e ω i] ← [ν_φ ν_i]
  // (angles only: ← ν_φ), feedback u ← [ω̃ ĩ z], the integrator's ·ts.
  static constexpr int symmetric_prediction = 9 * symmetric_block;
  static constexpr int symmetric_correction_with_currents = 6 * symmetric_block;
  static constexpr int symmetric_correction_angles_only = 3 * symmetric_block;
  static constexpr int symmetric_feedback = 3 * symmetric_block + 3;
  static constexpr int symmetric_observer_and_feedback =
      symmetric_prediction + symmetric_correction_with_currents + symmetric_feedback;  // 75
  // Dense blocks (motors that differ): the same without the angle columns of
  // Ad (an identity: the angle error only accumulates increments).
  static constexpr int prediction = 6 * 6 + 6 * 3 + 3 * 6 + 3 * 3;
  static constexpr int correction_with_currents = 9 * 6;
  static constexpr int correction_angles_only = 9 * 3;
  static constexpr int feedback = 3 * 9 + 3;
  static constexpr int observer_and_feedback = prediction + correction_with_currents + feedback;  // 165
  // The plain 9-state form x⁺ = Ad·x + Bd·u + L·ν, u = −K·x̃.
  static constexpr int dense_observer_and_feedback = 9 * 9 + 9 * 3 + 9 * 6 + 3 * 9;  // 189
  // Reference path and feedforward: twist→wheel speed (9), steady current
  // (3), acceleration current from the twist's (9, folded at construction),
  // rotating frame (twist 9, ω×v 2, currents 6), voltage (3 + 3), back-EMF
  // and hold voltage for the limit (3 + 3) and its scaling (3).
  static constexpr int reference_and_feedforward = 9 + 3 + 9 + 17 + 6 + 9;
};

template <typename Scalar>
class DriveController {
 public:
  using Vector = Eigen::Matrix<Scalar, 3, 1>;
  using Input = ControlInput<Scalar>;
  using Output = ControlOutput<Scalar>;
  using Gains = DriveGains<Scalar>;

  explicit DriveController(const Gains& gains)
      : shaper_(gains.wheel_speeds_from_twist, gains.pitch_radius_m, gains.wheel_speed_limit_rad_s,
                gains.twist_accel_limit, gains.twist_jerk_limit, gains.ts_s),
        drive_limit_v_(gains.resistance_ohm * gains.current_limit_a),
        current_per_twist_accel_(gains.current_per_wheel_accel * gains.wheel_speeds_from_twist),
        hold_current_per_turn_(gains.current_per_body_force * gains.body_mass_kg),
        gains_(gains) {
    project_blocks();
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
    if (wheel_symmetric_) {
      observe_symmetric(in);
      return;
    }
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
                         current_per_twist_accel_.lazyProduct(shaper_.twist_accel());
    Vector hold_current = Vector::Zero();
    if (rotating_frame_feedforward_) {
      // The body needs m·ω×v to turn its velocity with it; the linear model has
      // no such term. Taken from the estimated twist, so it cancels the load
      // the wheels actually feel, also while the twist lags its reference.
      const Vector twist = gains_.twist_from_wheel_speeds.lazyProduct(dynamics_.template head<3>());
      const Eigen::Matrix<Scalar, 2, 1> turn(-twist(2) * twist(1), twist(2) * twist(0));  // ω×v
      hold_current = hold_current_per_turn_.lazyProduct(turn);
      current_ref += hold_current;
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
    const Vector demand = voltage_ff - feedback(deviation);

    // --- voltage and current limit that keep the torque direction.
    switch (saturation_mode_) {
      case SaturationMode::keep_direction: {
        // The limit scales only what changes the motion: the back-EMF and the
        // rotating-frame current hold the present twist and stay whole, else
        // the body drifts sideways by the scaled-away part of m·ω×v.
        const Vector back_emf = gains_.back_emf_v_per_rad_s.cwiseProduct(speed_estimate);
        const Vector hold_drive = gains_.resistance_ohm.cwiseProduct(hold_current);
        const auto limited = limit_keeping_torque_direction<Scalar>(demand, back_emf, hold_drive,
                                                                    drive_limit_v_, bus_voltage_v_);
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

  // True when the wheel-symmetric blocks run (TickCost::symmetric_*), false
  // for gains of differing motors (the dense blocks, TickCost::observer_and_feedback).
  [[nodiscard]] bool wheel_symmetric() const { return wheel_symmetric_; }
  // Runs the dense blocks even for wheel-symmetric gains (to compare the forms).
  void use_dense_blocks() { wheel_symmetric_ = false; }
  [[nodiscard]] const Vector& integrator_rad() const { return integrator_rad_; }
  [[nodiscard]] const Vector& angle_error_rad() const { return angle_error_rad_; }
  [[nodiscard]] const ReferenceShaper<Scalar>& reference() const { return shaper_; }
  [[nodiscard]] const Gains& gains() const { return gains_; }

 private:
  using Block = WheelSymmetricBlock<Scalar>;
  template <std::size_t N>
  using BlockRow = std::array<Block, N>;

  static Scalar sum(const Vector& x) { return x(0) + x(1) + x(2); }

  // y = Σ_j B_j·x_j for wheel-symmetric B_j, sums Σx_j given.
  template <std::size_t N>
  static Vector apply(const BlockRow<N>& row, const std::array<const Vector*, N>& x,
                      const std::array<Scalar, N>& sums) {
    Vector y = row[0].own * *x[0];
    Scalar common = row[0].common * sums[0];
    for (std::size_t j = 1; j < N; ++j) {
      y += row[j].own * *x[j];
      common += row[j].common * sums[j];
    }
    return y + Vector::Constant(common);
  }

  void project_blocks() {
    Scalar largest_error(0);
    Scalar largest_entry(0);
    auto take = [&](const auto& matrix, int r, int c) {
      largest_entry = std::fmax(largest_entry, matrix.cwiseAbs().maxCoeff());
      return Block::project(matrix.template block<3, 3>(3 * r, 3 * c), largest_error);
    };
    Scalar error(0);
    auto relative = [&]() {
      error = std::fmax(error, largest_error / largest_entry);
      largest_error = Scalar(0);
      largest_entry = Scalar(0);
    };
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 2; ++c) {
        predict_[r][c] = take(gains_.dynamics, r, c);
      }
    }
    relative();
    for (int r = 0; r < 2; ++r) {
      predict_[r][2] = take(gains_.dynamics_from_voltage, r, 0);
    }
    relative();
    for (int c = 0; c < 2; ++c) {
      predict_[2][c] = take(gains_.angle_from_dynamics, 0, c);
    }
    relative();
    predict_[2][2] = take(gains_.angle_from_voltage, 0, 0);
    relative();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 2; ++c) {
        correct_[r][c] = take(gains_.observer_gain, r, c);
      }
    }
    relative();
    for (int r = 0; r < 3; ++r) {
      correct_angles_[r][0] = take(gains_.observer_gain_angles, r, 0);
    }
    relative();
    for (int c = 0; c < 3; ++c) {
      feedback_[c] = take(gains_.feedback, 0, c);
    }
    relative();
    // Relative to each matrix's largest entry: float rounding is ~1e-7, the
    // design's roundoff smaller; differing motors give ~1e-2.
    wheel_symmetric_ = error < Scalar(1e-5);
  }

  // observe() in the wheel-symmetric form; same steps as the dense one.
  // Inlined: the form every tick runs pays no second call and register save.
  [[gnu::always_inline]] void observe_symmetric(const Input& in) {
    const Vector speed = dynamics_.template head<3>();
    const Vector current = dynamics_.template tail<3>();
    const std::array<const Vector*, 3> model_in{&speed, &current, &last_voltage_v_};
    const std::array<Scalar, 3> model_sums{sum(speed), sum(current), sum(last_voltage_v_)};
    const Vector predicted_speed = apply(predict_[0], model_in, model_sums);
    const Vector predicted_current = apply(predict_[1], model_in, model_sums);
    const Vector predicted_increment = apply(predict_[2], model_in, model_sums);
    const Vector predicted_angle_error =
        angle_error_rad_ + (predicted_increment - in.wheel_angle_increment_rad);
    const Vector angle_innovation = -predicted_angle_error;
    Vector correction_angle;
    Vector correction_speed;
    Vector correction_current;
    if (in.currents_valid) {
      const Vector current_innovation = in.motor_current_a - predicted_current;
      const std::array<const Vector*, 2> nu{&angle_innovation, &current_innovation};
      const std::array<Scalar, 2> nu_sums{sum(angle_innovation), sum(current_innovation)};
      correction_angle = apply(correct_[0], nu, nu_sums);
      correction_speed = apply(correct_[1], nu, nu_sums);
      correction_current = apply(correct_[2], nu, nu_sums);
    } else {
      const std::array<const Vector*, 1> nu{&angle_innovation};
      const std::array<Scalar, 1> nu_sums{sum(angle_innovation)};
      correction_angle = apply(correct_angles_[0], nu, nu_sums);
      correction_speed = apply(correct_angles_[1], nu, nu_sums);
      correction_current = apply(correct_angles_[2], nu, nu_sums);
    }
    angle_error_rad_ = predicted_angle_error + correction_angle;
    dynamics_.template head<3>() = predicted_speed + correction_speed;
    dynamics_.template tail<3>() = predicted_current + correction_current;
    angle_innovation_rad_ = angle_innovation;
    measured_increment_rad_ = in.wheel_angle_increment_rad;
    bus_voltage_v_ = in.bus_voltage_v;
  }

  // K·[ω̃ ĩ z].
  Vector feedback(const Eigen::Matrix<Scalar, 9, 1>& deviation) const {
    if (!wheel_symmetric_) {
      return gains_.feedback.lazyProduct(deviation);
    }
    const Vector speed = deviation.template head<3>();
    const Vector current = deviation.template segment<3>(3);
    const Vector integrator = deviation.template tail<3>();
    return apply(feedback_, std::array<const Vector*, 3>{&speed, &current, &integrator},
                 std::array<Scalar, 3>{sum(speed), sum(current), sum(integrator)});
  }

  // What every tick reads comes first and the gains (their dense blocks
  // last) after it, so the tick's loads reach their fields by an immediate
  // offset (at most 1020 bytes for a float load) from the controller.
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
  bool wheel_symmetric_ = false;
  std::array<BlockRow<3>, 3> predict_{};         // [ω⁻ i⁻ Δφ̂] ← [ω̂ î u]
  std::array<BlockRow<2>, 3> correct_{};         // [e ω i] ← [ν_φ ν_i]
  std::array<BlockRow<1>, 3> correct_angles_{};  // [e ω i] ← ν_φ
  BlockRow<3> feedback_{};                       // u ← [ω̃ ĩ z]
  ReferenceShaper<Scalar> shaper_;
  Vector drive_limit_v_;  // R·I_max: the drive voltage of the current limit
  // Folded at construction, so the tick skips a product: the acceleration
  // current straight from the shaped twist's acceleration, and m·ω×v's
  // current with the body mass in it.
  Eigen::Matrix<Scalar, 3, 3> current_per_twist_accel_;  // current_per_wheel_accel · wheel_speeds_from_twist
  Eigen::Matrix<Scalar, 3, 2> hold_current_per_turn_;    // current_per_body_force · body_mass_kg
  Gains gains_;
};

}  // namespace kiwi::control

#include "kiwi/control/fixed_point_controller.hpp"
#include "kiwi/control/per_wheel_pi.hpp"
