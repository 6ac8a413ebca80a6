// Dynamics and state-space form of the drivetrain, eqs. (21)-(37).
//
//   Kinetic energy (23): T = ½ m_r (ξ̇² + η̇²) + ¼ m_r R_r² φ̇z²
//   With [ξ̇ η̇ φ̇z]ᵀ = T_robot q̇:   M = T_robotᵀ diag(m_r, m_r, m_r R_r²/2) T_robot  (24)
//   Driving blocks (29), with τ_n = M q̈ (27):
//       L di/dt = u − R i − (k_e/n1) q̇
//       (Θ_Σ + n1 M) q̈ = k_t i − B_Σ q̇
//   As printed, (29) is a geared DC motor with reflected load: motor speed q̇/n1,
//   back-EMF k_e q̇/n1, load torque n1 τ at the motor shaft; it equals
//   Θ_m ω̇_m = k_t i − B_m ω_m − n1 τ with motor-side Θ_m = n1·Θ_Σ and
//   B_m = n1·B_Σ. A datasheet motor therefore converts as Θ_Σ = Θ_m / n1.
//
// State x = [φn1 φn2 φn3, φ̇n1 φ̇n2 φ̇n3, i1 i2 i3], input u = [u1 u2 u3],
// output y = [x; ξ̇ η̇ φ̇z] (12 outputs), D = 0.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cstddef>

#include "kiwi/model/kinematics.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::model {

inline constexpr int kStateCount = 9;
inline constexpr int kInputCount = 3;
inline constexpr int kOutputCount = 12;

// Index of the first element of each state block.
inline constexpr int kAngleIndex = 0;
inline constexpr int kSpeedIndex = 3;
inline constexpr int kCurrentIndex = 6;

template <typename Scalar>
struct StateSpace {
  Eigen::Matrix<Scalar, kStateCount, kStateCount> a;
  Eigen::Matrix<Scalar, kStateCount, kInputCount> b;
  Eigen::Matrix<Scalar, kOutputCount, kStateCount> c;
  Eigen::Matrix<Scalar, kOutputCount, kInputCount> d;
};

// Mass matrix M of eq. (24), in wheel coordinates [kg·m²].
inline Matrix3<double> mass_matrix(const Parameters& p) {
  const Matrix3<double> t_robot = robot_twist_from_wheels_matrix<double>(p.geometry);
  const double m = p.body.mass_kg;
  const Eigen::Vector3d body_inertia(m, m, p.body.yaw_inertia_kg_m2());
  return t_robot.transpose() * body_inertia.asDiagonal() * t_robot;
}

// Effective inertia seen by the motor torques: Θ_Σ + n1 M.
inline Matrix3<double> drive_inertia_matrix(const Parameters& p) {
  Matrix3<double> j = p.gear_ratio * mass_matrix(p);
  for (int i = 0; i < 3; ++i) {
    j(i, i) += p.motors[static_cast<std::size_t>(i)].resultant_inertia_kg_m2;
  }
  return j;
}

// The most current any motor needs per unit of body acceleration, in the
// worst direction of the weighted twist norm ‖(ξ̈, η̈, l·φ̈z)‖ [A per m/s²]:
// row r of diag(1/k_t)·(Θ_Σ + n1 M)·J⁻¹·diag(1, 1, 1/l) gives motor r's
// current for a unit direction d, and its largest |row·d| is the row's norm.
inline double worst_current_per_twist_accel(const Parameters& p) {
  const Eigen::Vector3d weighted_to_twist(1.0, 1.0, 1.0 / p.geometry.pitch_radius_m);
  const Matrix3<double> current_per_accel = drive_inertia_matrix(p) *
                                            wheel_speeds_from_twist_matrix<double>(p.geometry) *
                                            weighted_to_twist.asDiagonal();
  double worst = 0.0;
  for (std::size_t i = 0; i < kWheelCount; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    worst = std::max(worst, current_per_accel.row(r).norm() / p.motors[i].torque_constant_nm_per_a);
  }
  return worst;
}

// Continuous-time state space (30)-(37), computed in double, cast on request.
template <typename Scalar = double>
StateSpace<Scalar> continuous_state_space(const Parameters& p) {
  StateSpace<double> ss;
  ss.a.setZero();
  ss.b.setZero();
  ss.c.setZero();
  ss.d.setZero();

  Eigen::Vector3d damping;
  Eigen::Vector3d torque_constant;
  for (std::size_t i = 0; i < kWheelCount; ++i) {
    damping(static_cast<Eigen::Index>(i)) = p.motors[i].resultant_damping_nm_s_per_rad;
    torque_constant(static_cast<Eigen::Index>(i)) = p.motors[i].torque_constant_nm_per_a;
  }
  const Matrix3<double> inertia_inv = drive_inertia_matrix(p).inverse();

  ss.a.block<3, 3>(kAngleIndex, kSpeedIndex).setIdentity();
  ss.a.block<3, 3>(kSpeedIndex, kSpeedIndex) = -inertia_inv * damping.asDiagonal();           // A5
  ss.a.block<3, 3>(kSpeedIndex, kCurrentIndex) = inertia_inv * torque_constant.asDiagonal();  // A6
  for (std::size_t i = 0; i < kWheelCount; ++i) {
    const auto& motor = p.motors[i];
    const int row = kCurrentIndex + static_cast<int>(i);
    ss.a(row, kSpeedIndex + static_cast<int>(i)) =
        -motor.speed_constant_v_s_per_rad / (p.gear_ratio * motor.inductance_h);  // A8
    ss.a(row, row) = -motor.resistance_ohm / motor.inductance_h;                  // A9
    ss.b(row, static_cast<int>(i)) = 1.0 / motor.inductance_h;                    // B2
  }

  ss.c.block<9, 9>(0, 0).setIdentity();
  ss.c.block<3, 3>(9, kSpeedIndex) = robot_twist_from_wheels_matrix<double>(p.geometry);  // C11

  return StateSpace<Scalar>{ss.a.cast<Scalar>(), ss.b.cast<Scalar>(), ss.c.cast<Scalar>(),
                            ss.d.cast<Scalar>()};
}

}  // namespace kiwi::model
