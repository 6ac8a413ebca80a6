// Limits and ramps for the motion reference: commands are clamped to the
// configured speeds (keeping their direction) and approached at the
// configured accelerations, and every stop is a ramp to zero.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace kiwi::firmware {

using Vector3f = Eigen::Matrix<float, 3, 1>;

// Scales a body twist [ξ̇ η̇ ω] so that |(ξ̇, η̇)| <= max_linear, |ω| <= max_angular
// and no wheel exceeds max_wheel (through wheel_from_twist); the linear and
// angular parts are limited separately, the wheel limit scales the whole
// twist so the path's shape is kept. Returns whether anything was limited.
inline bool limit_twist(Vector3f& twist, float max_linear_m_s, float max_angular_rad_s,
                        const Eigen::Matrix3f& wheel_from_twist, float max_wheel_rad_s) {
  bool limited = false;
  // hypot (a library call, soft float on an FPU-less core) only near or over
  // the limit: the squared norm's rounding is far inside the 1 % margin, so
  // what is limited, and by how much, is hypot's decision as before.
  const float linear_squared = twist(0) * twist(0) + twist(1) * twist(1);
  if (!(linear_squared <= 0.99F * max_linear_m_s * max_linear_m_s)) {
    const float linear = std::hypot(twist(0), twist(1));
    if (linear > max_linear_m_s) {
      twist.head<2>() *= max_linear_m_s / linear;
      limited = true;
    }
  }
  if (std::fabs(twist(2)) > max_angular_rad_s) {
    twist(2) = std::copysign(max_angular_rad_s, twist(2));
    limited = true;
  }
  const float fastest = (wheel_from_twist * twist).cwiseAbs().maxCoeff();
  if (fastest > max_wheel_rad_s) {
    twist *= max_wheel_rad_s / fastest;
    limited = true;
  }
  return limited;
}

// Each component clamped to [-limit, limit]; returns whether any was.
inline bool limit_each(Vector3f& value, float limit) {
  const Vector3f clamped = value.cwiseMax(-limit).cwiseMin(limit);
  const bool limited = clamped != value;
  value = clamped;
  return limited;
}

// Moves a twist toward target by at most max_linear_step in (ξ̇, η̇) (as a
// vector, so diagonal moves are not faster) and max_angular_step in ω.
inline Vector3f ramp_twist(const Vector3f& current, const Vector3f& target, float max_linear_step,
                           float max_angular_step) {
  Vector3f next = target;
  const Eigen::Vector2f linear_change = target.head<2>() - current.head<2>();
  const float linear_norm = linear_change.norm();
  if (linear_norm > max_linear_step) {
    next.head<2>() = current.head<2>() + linear_change * (max_linear_step / linear_norm);
  }
  const float angular_change = target(2) - current(2);
  if (std::fabs(angular_change) > max_angular_step) {
    next(2) = current(2) + std::copysign(max_angular_step, angular_change);
  }
  return next;
}

// Moves each component toward target by at most max_step.
inline Vector3f ramp_each(const Vector3f& current, const Vector3f& target, float max_step) {
  return current + (target - current).cwiseMax(-max_step).cwiseMin(max_step);
}

}  // namespace kiwi::firmware
