// Dead-reckoning odometry: the body pose in the global frame F5 from wheel
// angle increments.
//
// Over one step the wheels turn by Δφ; the body displacement in F4 is
// [Δξ Δη Δφz] = T_robot Δφ (least squares for N > 3 wheels). For a twist that
// is constant over the step, the body frame turns uniformly by θ = Δφz while
// the F4 velocity stays fixed, so the F5 displacement is exactly
//     Δp = R(φz) · [ sinθ/θ   −(1−cosθ)/θ ;  (1−cosθ)/θ   sinθ/θ ] · [Δξ Δη]ᵀ
// (the SE(2) exponential), not the first-order R(φz)·[Δξ Δη]ᵀ that drifts on
// curved paths. Near θ = 0 the factors use their Taylor series.
//
// Target-compatible: header-only, templated on the scalar, fixed-size, no
// heap, no exceptions.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <cstddef>

#include "kiwi/model/constants.hpp"
#include "kiwi/model/kinematics.hpp"

namespace kiwi::model {

template <typename Scalar>
struct Pose {
  Scalar x_m = Scalar(0);          // in F5
  Scalar y_m = Scalar(0);          // in F5
  Scalar heading_rad = Scalar(0);  // φz, angle from x to ξ, wrapped to (−π, π]
};

// Wraps an angle to (−π, π].
template <typename Scalar>
Scalar wrap_angle(Scalar angle_rad) {
  const Scalar pi = Scalar(kPi);
  const Scalar two_pi = Scalar(2) * pi;
  Scalar wrapped = std::fmod(angle_rad + pi, two_pi);
  if (wrapped <= Scalar(0)) {
    wrapped += two_pi;
  }
  return wrapped - pi;
}

// Applies a body displacement [Δξ Δη Δφz] (F4, constant-twist step) to a pose.
template <typename Scalar>
Pose<Scalar> advance_pose(const Pose<Scalar>& pose, const Twist<Scalar>& body_displacement) {
  const Scalar theta = body_displacement(2);
  Scalar sin_term;  // sinθ/θ
  Scalar cos_term;  // (1 − cosθ)/θ
  if (std::fabs(theta) < Scalar(1e-4)) {
    const Scalar theta2 = theta * theta;
    sin_term = Scalar(1) - theta2 / Scalar(6);
    cos_term = theta / Scalar(2) - theta * theta2 / Scalar(24);
  } else {
    sin_term = std::sin(theta) / theta;
    const Scalar half_sin = std::sin(theta / Scalar(2));
    cos_term = Scalar(2) * half_sin * half_sin / theta;  // = (1 − cosθ)/θ without cancellation
  }
  const Scalar d_xi = body_displacement(0);
  const Scalar d_eta = body_displacement(1);
  // Displacement in the body frame at the start of the step.
  const Scalar local_x = sin_term * d_xi - cos_term * d_eta;
  const Scalar local_y = cos_term * d_xi + sin_term * d_eta;
  const Scalar c = std::cos(pose.heading_rad);
  const Scalar s = std::sin(pose.heading_rad);
  Pose<Scalar> next;
  next.x_m = pose.x_m + c * local_x - s * local_y;
  next.y_m = pose.y_m + s * local_x + c * local_y;
  next.heading_rad = wrap_angle(pose.heading_rad + theta);
  return next;
}

// Integrates the pose from wheel angle increments of N wheels.
template <typename Scalar, int N = 3>
class WheelOdometry {
 public:
  using WheelIncrements = Eigen::Matrix<Scalar, N, 1>;
  using ForwardMatrix = Eigen::Matrix<Scalar, 3, N>;

  // `twist_from_wheels`: T_robot (3 x N), e.g. robot_twist_from_wheels_matrix.
  explicit WheelOdometry(const ForwardMatrix& twist_from_wheels, const Pose<Scalar>& start = {})
      : forward_(twist_from_wheels), pose_(start) {}

  void reset(const Pose<Scalar>& pose) { pose_ = pose; }

  // `wheel_increments_rad`: how far each wheel turned since the last update.
  const Pose<Scalar>& update(const WheelIncrements& wheel_increments_rad) {
    const Twist<Scalar> displacement = forward_ * wheel_increments_rad;
    pose_ = advance_pose(pose_, displacement);
    return pose_;
  }

  [[nodiscard]] const Pose<Scalar>& pose() const { return pose_; }

 private:
  ForwardMatrix forward_;
  Pose<Scalar> pose_;
};

}  // namespace kiwi::model
