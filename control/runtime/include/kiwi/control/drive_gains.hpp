// The numbers the run-time controllers need, designed on the host in double
// (control/design/src/design.cpp) and cast to the scalar the target runs.
//
// Every field is listed once in visit_fields(); packing into a flat array (the
// compiled-in gain sets), the gain-file reader/writer and the casts all walk
// that list, so adding a field cannot desynchronise them.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <type_traits>

namespace kiwi::control {

template <typename Scalar>
using Vector3 = Eigen::Matrix<Scalar, 3, 1>;

// Observer + cross-coupled state feedback (the MIMO controller).
//
// Observer state: e = φ̂ − φ_measured (bounded, see drive_controller.hpp),
// ω̂ (wheel speeds, rad/s) and î (motor currents, A). The wheel angles enter
// the ZOH model only through the identity block Ad(φ,φ), so the structured
// form stores the other blocks only.
template <typename Scalar>
struct DriveGains {
  Scalar ts_s{};
  Eigen::Matrix<Scalar, 3, 3> wheel_speeds_from_twist;  // inverse kinematics
  Eigen::Matrix<Scalar, 3, 3> twist_from_wheel_speeds;  // T_robot
  Eigen::Matrix<Scalar, 3, 3> current_per_wheel_accel;  // diag(n1/k_t)·(Θ_Σ/n1 + M)·n1 … see design.cpp
  Eigen::Matrix<Scalar, 3, 2> current_per_body_force;   // rotating-frame feedforward, [F_ξ F_η] → i
  Vector3<Scalar> current_per_wheel_speed;              // steady state: B_Σ/k_t (viscous load)
  Vector3<Scalar> back_emf_v_per_rad_s;                 // k_e/n1
  Vector3<Scalar> resistance_ohm;
  Scalar body_mass_kg{};
  Scalar pitch_radius_m{};
  Scalar wheel_speed_limit_rad_s{};
  Scalar twist_accel_limit{};  // in the weighted norm ‖(ξ̈, η̈, l·ω̇)‖, m/s²
  Scalar twist_jerk_limit{};   // m/s³, same norm
  Scalar integrator_limit_rad{};
  Scalar current_limit_a{};
  // The dense blocks last: the fields every tick reads stay within a load's
  // immediate offset of the controller (visit_fields fixes the packed order).
  Eigen::Matrix<Scalar, 3, 6> angle_from_dynamics;    // Ad(φ, [ω i])
  Eigen::Matrix<Scalar, 3, 3> angle_from_voltage;     // Bd(φ, u)
  Eigen::Matrix<Scalar, 6, 6> dynamics;               // Ad([ω i], [ω i])
  Eigen::Matrix<Scalar, 6, 3> dynamics_from_voltage;  // Bd([ω i], u)
  Eigen::Matrix<Scalar, 9, 6> observer_gain;          // steady-state Kalman, y = [φ; i]
  Eigen::Matrix<Scalar, 9, 3> observer_gain_angles;   // steady-state Kalman, y = φ only
  Eigen::Matrix<Scalar, 3, 9> feedback;               // LQR over [ω − ω_r, i − i_r, z]
};

// Per-wheel cascaded PI (the baseline): current PI inside a speed PI.
template <typename Scalar>
struct PiGains {
  Scalar ts_s{};
  Vector3<Scalar> speed_kp_a_per_rad_s;
  Vector3<Scalar> speed_ki_a_per_rad;  // per second of integrated error
  Vector3<Scalar> current_kp_v_per_a;
  Vector3<Scalar> current_ki_v_per_a_s;
  Vector3<Scalar> back_emf_v_per_rad_s;  // feedforward inside the current loop
  Vector3<Scalar> resistance_ohm;        // open-loop current control without current sensing
  Scalar speed_filter_coefficient{};     // first-order low-pass on the differentiated encoder, per tick
  Eigen::Matrix<Scalar, 3, 3> wheel_speeds_from_twist;
  Scalar pitch_radius_m{};
  Scalar wheel_speed_limit_rad_s{};
  Scalar twist_accel_limit{};
  Scalar twist_jerk_limit{};
  Scalar current_limit_a{};
};

// Both, designed from one parameter file at one control period.
template <typename Scalar>
struct ControllerGains {
  DriveGains<Scalar> mimo;
  PiGains<Scalar> pi;
};

// Calls f(name, field) for every field; field is a scalar or an Eigen matrix.
// constexpr: the gain payload's layout signature walks it at compile time.
template <typename Gains, typename F>
constexpr void visit_fields(Gains& g, F&& f) {
  auto& m = g.mimo;
  f("mimo.ts_s", m.ts_s);
  f("mimo.angle_from_dynamics", m.angle_from_dynamics);
  f("mimo.angle_from_voltage", m.angle_from_voltage);
  f("mimo.dynamics", m.dynamics);
  f("mimo.dynamics_from_voltage", m.dynamics_from_voltage);
  f("mimo.observer_gain", m.observer_gain);
  f("mimo.observer_gain_angles", m.observer_gain_angles);
  f("mimo.feedback", m.feedback);
  f("mimo.wheel_speeds_from_twist", m.wheel_speeds_from_twist);
  f("mimo.twist_from_wheel_speeds", m.twist_from_wheel_speeds);
  f("mimo.current_per_wheel_accel", m.current_per_wheel_accel);
  f("mimo.current_per_body_force", m.current_per_body_force);
  f("mimo.current_per_wheel_speed", m.current_per_wheel_speed);
  f("mimo.back_emf_v_per_rad_s", m.back_emf_v_per_rad_s);
  f("mimo.resistance_ohm", m.resistance_ohm);
  f("mimo.body_mass_kg", m.body_mass_kg);
  f("mimo.pitch_radius_m", m.pitch_radius_m);
  f("mimo.wheel_speed_limit_rad_s", m.wheel_speed_limit_rad_s);
  f("mimo.twist_accel_limit", m.twist_accel_limit);
  f("mimo.twist_jerk_limit", m.twist_jerk_limit);
  f("mimo.integrator_limit_rad", m.integrator_limit_rad);
  f("mimo.current_limit_a", m.current_limit_a);
  auto& p = g.pi;
  f("pi.ts_s", p.ts_s);
  f("pi.speed_kp_a_per_rad_s", p.speed_kp_a_per_rad_s);
  f("pi.speed_ki_a_per_rad", p.speed_ki_a_per_rad);
  f("pi.current_kp_v_per_a", p.current_kp_v_per_a);
  f("pi.current_ki_v_per_a_s", p.current_ki_v_per_a_s);
  f("pi.back_emf_v_per_rad_s", p.back_emf_v_per_rad_s);
  f("pi.resistance_ohm", p.resistance_ohm);
  f("pi.speed_filter_coefficient", p.speed_filter_coefficient);
  f("pi.wheel_speeds_from_twist", p.wheel_speeds_from_twist);
  f("pi.pitch_radius_m", p.pitch_radius_m);
  f("pi.wheel_speed_limit_rad_s", p.wheel_speed_limit_rad_s);
  f("pi.twist_accel_limit", p.twist_accel_limit);
  f("pi.twist_jerk_limit", p.twist_jerk_limit);
  f("pi.current_limit_a", p.current_limit_a);
}

namespace detail {

template <typename T>
constexpr std::size_t field_size(const T&) {
  return 1;
}
template <typename S, int R, int C, int O, int MR, int MC>
constexpr std::size_t field_size(const Eigen::Matrix<S, R, C, O, MR, MC>&) {
  return static_cast<std::size_t>(R * C);
}

}  // namespace detail

// Number of scalars in a packed ControllerGains.
inline std::size_t packed_gain_count() {
  ControllerGains<double> g;
  std::size_t n = 0;
  visit_fields(g, [&n](const char*, const auto& field) { n += detail::field_size(field); });
  return n;
}

// Fills gains from a flat row-major array (as written by the gain generator).
template <typename Scalar, typename Source>
ControllerGains<Scalar> unpack_controller_gains(const Source* values) {
  ControllerGains<Scalar> g;
  std::size_t at = 0;
  visit_fields(g, [&](const char*, auto& field) {
    if constexpr (std::is_arithmetic_v<std::remove_reference_t<decltype(field)>>) {
      field = static_cast<Scalar>(values[at++]);
    } else {
      for (Eigen::Index r = 0; r < field.rows(); ++r) {
        for (Eigen::Index c = 0; c < field.cols(); ++c) {
          field(r, c) = static_cast<Scalar>(values[at++]);
        }
      }
    }
  });
  return g;
}

template <typename Target, typename Source>
ControllerGains<Target> cast_gains(const ControllerGains<Source>& source) {
  ControllerGains<Target> target;
  // Walk both in lockstep through a packed copy: one code path for all fields.
  Source packed[512];
  std::size_t at = 0;
  visit_fields(source, [&](const char*, const auto& field) {
    if constexpr (std::is_arithmetic_v<std::remove_cv_t<std::remove_reference_t<decltype(field)>>>) {
      packed[at++] = field;
    } else {
      for (Eigen::Index r = 0; r < field.rows(); ++r) {
        for (Eigen::Index c = 0; c < field.cols(); ++c) {
          packed[at++] = field(r, c);
        }
      }
    }
  });
  target = unpack_controller_gains<Target>(packed);
  return target;
}

}  // namespace kiwi::control
