// The baseline: three independent cascaded PI loops, one per wheel, as a
// per-wheel motor drive would run them. Each wheel only knows its own encoder
// and current; the coupling through the body is what it cannot see.
//
//   speed:   ω̂ = low-pass(Δφ/ts);  i_ref = PI_speed(ω_r − ω̂), limited to ±I_max
//   current: u = PI_current(i_ref − i) + k_e/n1·ω̂, clipped to ±V_bus per wheel
// Anti-windup by conditional integration: an integrator only integrates while
// its own output is not limited (or while the error drives it back).
// Without current sensing the current loop is skipped: u = back-EMF + R·i_ref.
#pragma once

#include <Eigen/Core>

#include "kiwi/control/drive_gains.hpp"
#include "kiwi/control/reference_shaper.hpp"

namespace kiwi::control {

template <typename Scalar>
struct ControlInput;
template <typename Scalar>
struct ControlOutput;

template <typename Scalar>
class PerWheelPiController {
 public:
  using Vector = Eigen::Matrix<Scalar, 3, 1>;
  using Input = ControlInput<Scalar>;
  using Output = ControlOutput<Scalar>;
  using Gains = PiGains<Scalar>;

  explicit PerWheelPiController(const Gains& gains)
      : gains_(gains),
        shaper_(gains.wheel_speeds_from_twist, gains.pitch_radius_m, gains.wheel_speed_limit_rad_s,
                gains.twist_accel_limit, gains.twist_jerk_limit, gains.ts_s) {
    reset();
  }
  explicit PerWheelPiController(const ControllerGains<Scalar>& gains) : PerWheelPiController(gains.pi) {}

  void reset() {
    shaper_.reset();
    speed_estimate_.setZero();
    speed_integral_.setZero();
    current_integral_.setZero();
  }

  void set_twist_command(const Vector& twist) { shaper_.set_command(twist); }

  Output step(const Input& in) {
    shaper_.step();
    const Vector speed_ref = shaper_.wheel_speeds();
    const Vector raw_speed = in.wheel_angle_increment_rad / gains_.ts_s;
    speed_estimate_ += gains_.speed_filter_coefficient * (raw_speed - speed_estimate_);

    Output out;
    for (int w = 0; w < 3; ++w) {
      const Scalar limit_a = gains_.current_limit_a;
      const Scalar speed_error = speed_ref(w) - speed_estimate_(w);
      Scalar current_ref = gains_.speed_kp_a_per_rad_s(w) * speed_error + speed_integral_(w);
      const bool current_limited = current_ref > limit_a || current_ref < -limit_a;
      if (!current_limited || (current_ref > Scalar(0)) != (speed_error > Scalar(0))) {
        speed_integral_(w) += gains_.speed_ki_a_per_rad(w) * speed_error * gains_.ts_s;
      }
      current_ref = current_ref > limit_a ? limit_a : (current_ref < -limit_a ? -limit_a : current_ref);

      const Scalar emf_v = gains_.back_emf_v_per_rad_s(w) * speed_estimate_(w);
      Scalar demand_v;
      if (in.currents_valid) {
        const Scalar current_error = current_ref - in.motor_current_a(w);
        demand_v = emf_v + gains_.current_kp_v_per_a(w) * current_error + current_integral_(w);
        const bool voltage_limited = demand_v > in.bus_voltage_v || demand_v < -in.bus_voltage_v;
        if (!voltage_limited || (demand_v > Scalar(0)) != (current_error > Scalar(0))) {
          current_integral_(w) += gains_.current_ki_v_per_a_s(w) * current_error * gains_.ts_s;
        }
      } else {
        demand_v = emf_v + gains_.resistance_ohm(w) * current_ref;
      }
      const Scalar bus = in.bus_voltage_v;
      out.voltage_v(w) = demand_v > bus ? bus : (demand_v < -bus ? -bus : demand_v);
      out.voltage_saturated = out.voltage_saturated || demand_v > bus || demand_v < -bus;
    }
    out.estimated_wheel_speed_rad_s = speed_estimate_;
    out.estimated_current_a = in.motor_current_a;
    out.angle_innovation_rad.setZero();
    return out;
  }

  [[nodiscard]] const ReferenceShaper<Scalar>& reference() const { return shaper_; }

 private:
  Gains gains_;
  ReferenceShaper<Scalar> shaper_;
  Vector speed_estimate_;
  Vector speed_integral_;
  Vector current_integral_;
};

}  // namespace kiwi::control
