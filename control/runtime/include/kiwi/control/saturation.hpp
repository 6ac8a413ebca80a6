// Voltage saturation that keeps the direction of the voltage vector.
//
// Clipping each wheel on its own changes the ratio between the wheel voltages,
// and with it the direction the robot drives. Scaling the whole 3-vector by the
// worst wheel's excess keeps the commanded direction.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace kiwi::control {

// keep_direction is what the controllers run (scale the drive voltage about the
// back-EMF, limit_keeping_torque_direction below); scale_voltage scales the raw
// voltage vector; clip_each_wheel exists to show what both avoid.
enum class SaturationMode { keep_direction, scale_voltage, clip_each_wheel };

template <typename Scalar>
struct SaturationResult {
  Eigen::Matrix<Scalar, 3, 1> voltage_v;
  Scalar scale;    // 1 when nothing was limited
  bool saturated;  // true when the vector was scaled down
};

template <typename Scalar>
SaturationResult<Scalar> saturate_keeping_direction(const Eigen::Matrix<Scalar, 3, 1>& voltage_v,
                                                    Scalar limit_v) {
  const Scalar largest = voltage_v.cwiseAbs().maxCoeff();
  if (!(largest > limit_v)) {  // also true for NaN input: handled by the caller's finite check
    return {voltage_v, Scalar(1), false};
  }
  const Scalar scale = limit_v / largest;
  return {voltage_v * scale, scale, true};
}

template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> clip_each_wheel(const Eigen::Matrix<Scalar, 3, 1>& voltage_v, Scalar limit_v) {
  return voltage_v.cwiseMax(-limit_v).cwiseMin(limit_v);
}

namespace detail {

// Largest s' ≤ s with (a + s'·d) not beyond ±limit on d's side.
template <typename Scalar>
Scalar shrink_to_limit(Scalar s, Scalar a, Scalar d, Scalar limit) {
  const Scalar side = d > Scalar(0) ? limit : -limit;
  if (d != Scalar(0) && (a + s * d - side) * d > Scalar(0)) {
    return (side - a) / d;
  }
  return s;
}

}  // namespace detail

// The direction that matters is the acceleration's: the currents, and with them
// the accelerations, follow the drive voltage d = u − h above the voltage h that
// holds the present motion, h = e + c: the back-EMF e and c = R·i_h for the
// current i_h that holds the motion against a known load (the rotating-frame
// term m·ω×v). At speed, scaling u itself would also scale e and brake some
// wheels, and scaling c would let the body drift sideways; instead find the
// largest s ≤ 1 with |h_j + s·d_j| ≤ V_bus and |c_j + s·d_j| ≤ R_j·I_max for
// every wheel (the second is a current limit: (c + s·d)/R is the current it
// settles to) and apply u = h + s·d. A hold current beyond the limit is scaled
// down first; only when the hold voltage alone exceeds the bus (s = 0) is the
// voltage vector itself scaled down.
// Inlined into the tick: its arguments and result then stay in registers.
template <typename Scalar>
[[gnu::always_inline]] inline SaturationResult<Scalar> limit_keeping_torque_direction(
    const Eigen::Matrix<Scalar, 3, 1>& demand_v, const Eigen::Matrix<Scalar, 3, 1>& back_emf_v,
    const Eigen::Matrix<Scalar, 3, 1>& hold_drive_v, const Eigen::Matrix<Scalar, 3, 1>& drive_limit_v,
    Scalar bus_v) {
  // Nothing to limit (most ticks): every wheel's demand within the bus, its
  // drive part within the current limit and the hold current too, which is
  // s = 1 and no scaling below.
  bool within = true;
  for (int k = 0; k < 3; ++k) {
    within = within && std::fabs(demand_v(k)) <= bus_v &&
             std::fabs(demand_v(k) - back_emf_v(k)) <= drive_limit_v(k) &&
             std::fabs(hold_drive_v(k)) <= drive_limit_v(k);
  }
  if (within) {
    return {demand_v, Scalar(1), false};
  }
  Scalar hold_scale(1);
  for (int k = 0; k < 3; ++k) {
    const Scalar magnitude = std::fabs(hold_drive_v(k));
    if (magnitude * hold_scale > drive_limit_v(k)) {
      hold_scale = drive_limit_v(k) / magnitude;
    }
  }
  const Eigen::Matrix<Scalar, 3, 1> hold_drive = hold_drive_v * hold_scale;
  const Eigen::Matrix<Scalar, 3, 1> hold = back_emf_v + hold_drive;
  const Eigen::Matrix<Scalar, 3, 1> drive = demand_v - hold;
  Scalar s(1);
  for (int k = 0; k < 3; ++k) {
    s = detail::shrink_to_limit(s, hold_drive(k), drive(k), drive_limit_v(k));
    s = detail::shrink_to_limit(s, hold(k), drive(k), bus_v);
  }
  s = s < Scalar(0) ? Scalar(0) : s;
  auto result = saturate_keeping_direction<Scalar>(hold + drive * s, bus_v);
  result.saturated = result.saturated || s < Scalar(1) || hold_scale < Scalar(1);
  result.scale = result.scale * s;
  return result;
}

// Without a hold current (no rotating-frame feedforward).
template <typename Scalar>
SaturationResult<Scalar> limit_keeping_torque_direction(const Eigen::Matrix<Scalar, 3, 1>& demand_v,
                                                        const Eigen::Matrix<Scalar, 3, 1>& back_emf_v,
                                                        const Eigen::Matrix<Scalar, 3, 1>& drive_limit_v,
                                                        Scalar bus_v) {
  return limit_keeping_torque_direction<Scalar>(demand_v, back_emf_v, Eigen::Matrix<Scalar, 3, 1>::Zero(),
                                                drive_limit_v, bus_v);
}

}  // namespace kiwi::control
