// Kinematics of the Kiwi drive, eqs. (1)-(16) of Raj & Czmerk (2017).
//
// Frames: wheel frames F1..F3 {n_i along the shaft (radial), t_i = ζ × n_i,
// b_i vertical}, robot frame F4 {ξ, η, ζ} at the centre of mass, global F5.
// Wheel i's centre moves at  n_i·ṅ_i − r·φ̇_ni·t_i  (eq. 5), and rigid-body
// motion gives  v + ω ζ × (l n_i) = v + l ω t_i  (eq. 9), so projecting on t_i
//
//     φ̇_ni = −(t_i · v + l ω) / r.                                 (inverse)
//
// With n1 at +β, n2 on −ξ and n3 at −β (eqs. 6, 7, 12-14) this is the matrix
// below; T_robot (eq. 16) is its inverse, expressed in F4.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstddef>

#include "kiwi/model/constants.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::model {

template <typename Scalar>
using Twist = Eigen::Matrix<Scalar, 3, 1>;  // [ξ̇ m/s, η̇ m/s, φ̇z rad/s] in F4
template <typename Scalar>
using WheelVector = Eigen::Matrix<Scalar, 3, 1>;
template <typename Scalar>
using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;

// Direction of wheel i's shaft n_i in F4, measured from ξ (paper layout).
inline double paper_shaft_angle_rad(std::size_t wheel, double half_angle_rad) {
  switch (wheel) {
    case 0:
      return half_angle_rad;
    case 1:
      return kPi;
    default:
      return -half_angle_rad;
  }
}

// Wheel speeds from a body twist: J_inv with rows −(1/r)[t_iξ, t_iη, l].
template <typename Scalar = double>
Matrix3<Scalar> wheel_speeds_from_twist_matrix(const Geometry& geometry) {
  Matrix3<double> j_inv;
  for (std::size_t i = 0; i < kWheelCount; ++i) {
    const double alpha = paper_shaft_angle_rad(i, geometry.half_angle_rad);
    // t_i = ζ × n_i = (−sin α, cos α)
    j_inv(static_cast<Eigen::Index>(i), 0) = std::sin(alpha) / geometry.wheel_radius_m;
    j_inv(static_cast<Eigen::Index>(i), 1) = -std::cos(alpha) / geometry.wheel_radius_m;
    j_inv(static_cast<Eigen::Index>(i), 2) = -geometry.pitch_radius_m / geometry.wheel_radius_m;
  }
  return j_inv.cast<Scalar>();
}

// T_robot of eq. (16), in F4: body twist from wheel angular velocities.
template <typename Scalar = double>
Matrix3<Scalar> robot_twist_from_wheels_matrix(const Geometry& geometry) {
  return wheel_speeds_from_twist_matrix<double>(geometry).inverse().template cast<Scalar>();
}

}  // namespace kiwi::model

// ---------------------------------------------------------------------------
// Generalisation to N >= 3 omni wheels at arbitrary shaft angles and pitch
// radii (all wheels' shafts through the centre of mass, as the paper assumes).
// Row i of the inverse is the same −(1/r)[t_iξ, t_iη, l_i] as above; for N > 3
// the forward kinematics is the least-squares solution (J_invᵀ J_inv)⁻¹ J_invᵀ,
// the body twist that best explains N possibly inconsistent wheel speeds.
namespace kiwi::model {

template <std::size_t N>
struct WheelLayout {
  static_assert(N >= 3, "a planar body needs at least three omni wheels");
  std::array<double, N> shaft_angle_rad{};  // direction of n_i from ξ
  std::array<double, N> pitch_radius_m{};   // l_i
  double wheel_radius_m = 0.0;              // r
};

// The paper's three-wheel layout as a WheelLayout.
inline WheelLayout<3> paper_layout(const Geometry& geometry) {
  WheelLayout<3> layout;
  for (std::size_t i = 0; i < 3; ++i) {
    layout.shaft_angle_rad[i] = paper_shaft_angle_rad(i, geometry.half_angle_rad);
    layout.pitch_radius_m[i] = geometry.pitch_radius_m;
  }
  layout.wheel_radius_m = geometry.wheel_radius_m;
  return layout;
}

// N wheels equally spaced, wheel 1 at `first_angle_rad`.
template <std::size_t N>
WheelLayout<N> symmetric_layout(double pitch_radius_m, double wheel_radius_m, double first_angle_rad) {
  WheelLayout<N> layout;
  for (std::size_t i = 0; i < N; ++i) {
    layout.shaft_angle_rad[i] = first_angle_rad + 2.0 * kPi * static_cast<double>(i) / static_cast<double>(N);
    layout.pitch_radius_m[i] = pitch_radius_m;
  }
  layout.wheel_radius_m = wheel_radius_m;
  return layout;
}

template <typename Scalar, std::size_t N>
Eigen::Matrix<Scalar, static_cast<int>(N), 3> wheel_speeds_from_twist_matrix(const WheelLayout<N>& layout) {
  Eigen::Matrix<double, static_cast<int>(N), 3> j_inv;
  for (std::size_t i = 0; i < N; ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    const double alpha = layout.shaft_angle_rad[i];
    j_inv(row, 0) = std::sin(alpha) / layout.wheel_radius_m;
    j_inv(row, 1) = -std::cos(alpha) / layout.wheel_radius_m;
    j_inv(row, 2) = -layout.pitch_radius_m[i] / layout.wheel_radius_m;
  }
  return j_inv.template cast<Scalar>();
}

// Smallest over largest singular value of the inverse kinematics; 0 when the
// layout cannot produce (or observe) some body twist.
template <std::size_t N>
double layout_conditioning(const WheelLayout<N>& layout) {
  const Eigen::Matrix<double, static_cast<int>(N), 3> j_inv = wheel_speeds_from_twist_matrix<double>(layout);
  const Eigen::Matrix3d normal = j_inv.transpose() * j_inv;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(normal, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d& eigenvalues = solver.eigenvalues();  // ascending, = σ²
  if (!(eigenvalues(2) > 0.0) || eigenvalues(0) <= 0.0) {
    return 0.0;
  }
  return std::sqrt(eigenvalues(0) / eigenvalues(2));
}

// Least-squares forward kinematics (3 x N); for N = 3 the exact inverse.
template <typename Scalar, std::size_t N>
Eigen::Matrix<Scalar, 3, static_cast<int>(N)> robot_twist_from_wheels_matrix(const WheelLayout<N>& layout) {
  const Eigen::Matrix<double, static_cast<int>(N), 3> j_inv = wheel_speeds_from_twist_matrix<double>(layout);
  const Eigen::Matrix3d normal = j_inv.transpose() * j_inv;
  // 3 x 3 closed-form inverse: no blocked solver on the target.
  const Eigen::Matrix<double, 3, static_cast<int>(N)> forward = normal.inverse() * j_inv.transpose();
  return forward.template cast<Scalar>();
}

}  // namespace kiwi::model
