// Reference path: body twist command → shaped twist → wheel-speed reference.
//
// Every limit acts on the twist as a whole vector, so the direction of travel
// (and the ratio of rotation to translation) is what was commanded:
//   1. wheel-speed limit: scale the command until the fastest wheel is at the limit;
//   2. acceleration and jerk limits in the norm ‖(ξ̈, η̈, l·ω̇)‖ (ω weighted by the
//      pitch radius l, so 1 rad/s of rotation counts like l m/s of wheel travel).
// From rest towards a fixed command every intermediate twist is a positive
// multiple of the command; a new command mid-way bends the path smoothly.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace kiwi::control {

template <typename Scalar>
class ReferenceShaper {
 public:
  using Vector = Eigen::Matrix<Scalar, 3, 1>;
  using Matrix = Eigen::Matrix<Scalar, 3, 3>;

  ReferenceShaper() = default;
  ReferenceShaper(const Matrix& wheel_speeds_from_twist, Scalar pitch_radius_m,
                  Scalar wheel_speed_limit_rad_s, Scalar accel_limit, Scalar jerk_limit, Scalar ts_s)
      : wheel_speeds_from_twist_(wheel_speeds_from_twist),
        pitch_radius_m_(pitch_radius_m),
        wheel_speed_limit_rad_s_(wheel_speed_limit_rad_s),
        accel_limit_(accel_limit),
        jerk_limit_(jerk_limit),
        ts_s_(ts_s) {
    reset();
  }

  void reset() {
    command_.setZero();
    twist_.setZero();
    twist_accel_.setZero();
    last_command_.setZero();
    last_limited_ = false;
  }

  // Returns true when the command had to be scaled to respect the wheel-speed limit.
  // The same twist as last time (a tick sets it every period) changes nothing.
  bool set_command(const Vector& twist) {
    if (twist == last_command_) {
      return last_limited_;
    }
    last_command_ = twist;
    const Vector wheels = wheel_speeds_from_twist_ * twist;
    const Scalar fastest = wheels.cwiseAbs().maxCoeff();
    last_limited_ = fastest > wheel_speed_limit_rad_s_;
    command_ = last_limited_ ? Vector(twist * (wheel_speed_limit_rad_s_ / fastest)) : twist;
    return last_limited_;
  }

  // One tick. The shaped twist approaches the command with a bounded
  // acceleration whose change per tick is bounded by the jerk; near the target
  // the acceleration demand falls off like a critically damped approach, so
  // the shaped twist does not overshoot.
  void step() {
    const Vector error = command_ - twist_;
    const Scalar distance = weighted_norm(error);
    Vector accel_target = Vector::Zero();
    if (distance > Scalar(0)) {
      // Speed at which a jerk-limited deceleration from accel a stops in time: a²/(2j).
      const Scalar braking_accel = std::sqrt(Scalar(2) * jerk_limit_ * distance);
      const Scalar magnitude = braking_accel < accel_limit_ ? braking_accel : accel_limit_;
      accel_target = error * (magnitude / distance);
    }
    Vector accel_change = accel_target - twist_accel_;
    const Scalar change = weighted_norm(accel_change);
    const Scalar max_change = jerk_limit_ * ts_s_;
    if (change > max_change) {
      accel_change *= max_change / change;
    }
    twist_accel_ += accel_change;
    Vector next = twist_ + twist_accel_ * ts_s_;
    // Never step past the command (the last tick of an approach).
    if (weighted_norm(next - twist_) >= distance) {
      next = command_;
      twist_accel_.setZero();
    }
    twist_ = next;
  }

  [[nodiscard]] const Vector& command() const { return command_; }
  [[nodiscard]] const Vector& twist() const { return twist_; }
  [[nodiscard]] const Vector& twist_accel() const { return twist_accel_; }
  [[nodiscard]] Vector wheel_speeds() const { return wheel_speeds_from_twist_ * twist_; }
  [[nodiscard]] Vector wheel_accels() const { return wheel_speeds_from_twist_ * twist_accel_; }

 private:
  [[nodiscard]] Scalar weighted_norm(const Vector& v) const {
    const Scalar rot = v(2) * pitch_radius_m_;
    return std::sqrt(v(0) * v(0) + v(1) * v(1) + rot * rot);
  }

  Matrix wheel_speeds_from_twist_ = Matrix::Zero();
  Scalar pitch_radius_m_{};
  Scalar wheel_speed_limit_rad_s_{};
  Scalar accel_limit_{};
  Scalar jerk_limit_{};
  Scalar ts_s_{};
  Vector command_ = Vector::Zero();
  Vector twist_ = Vector::Zero();
  Vector twist_accel_ = Vector::Zero();
  Vector last_command_ = Vector::Zero();
  bool last_limited_ = false;
};

}  // namespace kiwi::control
