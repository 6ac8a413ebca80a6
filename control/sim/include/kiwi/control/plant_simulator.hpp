// Plant simulator: the continuous drivetrain model of eqs. (21)-(37),
// integrated with classical RK4 on sub-steps shorter than the electrical time
// constant, plus what the linear model leaves out, each switchable:
//   rotating frame   m·ω×v: the body's velocity turns with it (load torque Tᵀ·m(ω×v))
//   pwm              duty quantised to 1/pwm_steps of the bus voltage
//   bus sag          bus voltage drops with the drawn current (source resistance)
//   encoder          angles read as whole quadrature counts (off: exact increments)
//   current noise    Gaussian 1σ from the parameter file, and a constant offset
//   friction         Coulomb (smoothed sign) + viscous, at the wheel
//   spread           per-motor R and k_t factors (k_e follows k_t: same constant in SI)
//   disturbance      an external torque per wheel, set by the caller
//   wheel slip       the body gets its own twist; the floor's push on each wheel is the
//                    one that keeps it rolling, bounded by its traction limit μ·N·r: a
//                    wheel asked for more spins against the floor, braked by the limit,
//                    until it rolls again (only with a body: mass > 0)
// Header-only, fixed-size, no heap: the boards also run it on the target.
// What the H-bridges put across the motors: h_bridge.hpp.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>

#include "kiwi/model/constants.hpp"
#include "kiwi/model/drivetrain.hpp"
#include "kiwi/model/kinematics.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::control {

struct PlantEffects {
  bool rotating_frame = false;
  bool pwm_quantisation = false;
  bool bus_sag = false;
  bool encoder_quantisation = true;
  bool current_noise = false;
  bool current_offset = false;
  bool friction = false;
  bool parameter_spread = false;
  bool disturbance = false;
  // The sensed current is its mean over the control period, as a drive's
  // current sense reports it when it averages its PWM-rate samples over a
  // tick; else the current at the period's end.
  bool current_sense_period_mean = false;

  int pwm_steps = 2100;                     // timer counts per half period (84 MHz, 20 kHz centre-aligned)
  double bus_source_resistance_ohm = 0.15;  // battery + wiring
  std::array<double, 3> current_offset_a{0.03, -0.02, 0.01};
  double coulomb_torque_nm = 0.15;  // at the wheel
  double viscous_torque_nm_s_per_rad = 0.002;
  // The friction's sign is smoothed below this speed (slope at rest: 1.5 / width).
  double friction_smoothing_rad_s = 0.075;
  std::array<double, 3> resistance_factor{1.0, 1.0, 1.0};
  std::array<double, 3> torque_constant_factor{1.0, 1.0, 1.0};
  bool wheel_slip = false;
  // Largest floor-contact torque at each wheel [N·m]; infinity: the wheel never slips.
  std::array<double, 3> traction_limit_nm{HUGE_VAL, HUGE_VAL, HUGE_VAL};
  // A rolling wheel's integration drift from the body decays in this time.
  double rolling_stabilisation_s = 1e-3;
  std::uint32_t noise_seed = 12345;
};

template <typename Scalar>
class PlantSimulator {
 public:
  using Vector = Eigen::Matrix<Scalar, 3, 1>;
  using Matrix = Eigen::Matrix<Scalar, 3, 3>;

  PlantSimulator(const model::Parameters& p, double control_period_s, const PlantEffects& effects = {})
      : effects_(effects), ts_(static_cast<Scalar>(control_period_s)) {
    const Eigen::Matrix3d inertia = model::drive_inertia_matrix(p);
    inertia_inv_ = inertia.inverse().cast<Scalar>();
    t_robot_ = model::robot_twist_from_wheels_matrix<double>(p.geometry).cast<Scalar>();
    double shortest_tau = 1e9;
    for (int w = 0; w < 3; ++w) {
      const auto& motor = p.motors[static_cast<std::size_t>(w)];
      const double r_factor =
          effects.parameter_spread ? effects.resistance_factor[static_cast<std::size_t>(w)] : 1.0;
      const double k_factor =
          effects.parameter_spread ? effects.torque_constant_factor[static_cast<std::size_t>(w)] : 1.0;
      resistance_(w) = static_cast<Scalar>(motor.resistance_ohm * r_factor);
      inductance_inv_(w) = static_cast<Scalar>(1.0 / motor.inductance_h);
      torque_constant_(w) = static_cast<Scalar>(motor.torque_constant_nm_per_a * k_factor);
      back_emf_(w) = static_cast<Scalar>(motor.speed_constant_v_s_per_rad * k_factor / p.gear_ratio);
      damping_(w) = static_cast<Scalar>(motor.resultant_damping_nm_s_per_rad);
      shortest_tau = std::fmin(shortest_tau, motor.inductance_h / (motor.resistance_ohm * r_factor));
    }
    gear_ratio_ = static_cast<Scalar>(p.gear_ratio);
    mass_ = static_cast<Scalar>(p.body.mass_kg);
    counts_per_wheel_rad_ = static_cast<Scalar>(p.encoder_counts_per_wheel_rev() / (2.0 * model::kPi));
    nominal_bus_v_ = static_cast<Scalar>(p.electronics.bus_voltage_v);
    current_noise_a_ = static_cast<Scalar>(p.electronics.current_noise_a);
    slip_ = effects.wheel_slip && p.body.mass_kg > 0.0;
    if (slip_) {
      const Eigen::Matrix3d wheels_from_twist = model::wheel_speeds_from_twist_matrix<double>(p.geometry);
      const Eigen::Vector3d body_inertia(p.body.mass_kg, p.body.mass_kg, p.body.yaw_inertia_kg_m2());
      // Slip acceleration per unit contact torque: the wheel's own (n1/Θ_Σ) and the body's (J D⁻¹ Jᵀ).
      Eigen::Matrix3d compliance =
          wheels_from_twist * body_inertia.cwiseInverse().asDiagonal() * wheels_from_twist.transpose();
      for (int w = 0; w < 3; ++w) {
        const auto i = static_cast<std::size_t>(w);
        wheel_inertia_inv_(w) = static_cast<Scalar>(1.0 / p.motors[i].resultant_inertia_kg_m2);
        traction_limit_nm_(w) = static_cast<Scalar>(effects.traction_limit_nm[i]);
        compliance(w, w) += p.gear_ratio / p.motors[i].resultant_inertia_kg_m2;
      }
      slip_compliance_ = compliance.cast<Scalar>();
      wheels_from_twist_ = wheels_from_twist.cast<Scalar>();
      body_inertia_inv_ = body_inertia.cwiseInverse().cast<Scalar>();
    }
    // RK4 is accurate to ~1e-5 per step at h ≤ τ/6.
    substeps_ = static_cast<int>(std::ceil(control_period_s / (shortest_tau / 6.0)));
    substeps_ = substeps_ < 1 ? 1 : substeps_;
    h_ = ts_ / static_cast<Scalar>(substeps_);
    reset();
  }

  void reset() {
    speed_.setZero();
    current_.setZero();
    twist_.setZero();
    disturbance_nm_.setZero();
    applied_v_.setZero();
    for (int w = 0; w < 3; ++w) {
      whole_counts_[static_cast<std::size_t>(w)] = 0;
      fraction_counts_(w) = Scalar(0.5);  // start mid-count: no spurious count on the first tiny move
    }
    exact_increment_rad_.setZero();
    angle_rad_.setZero();
    last_reported_counts_ = whole_counts_;
    bus_v_ = nominal_bus_v_;
    rng_ = effects_.noise_seed == 0 ? 1u : effects_.noise_seed;
    sample_currents(current_);
  }

  // Voltage demand per motor; realised through the PWM of the current bus voltage.
  void set_voltages(const Vector& voltage_v) {
    Vector duty = voltage_v / bus_v_;
    set_duties(duty);
  }

  void set_duties(const Vector& duty) {
    for (int w = 0; w < 3; ++w) {
      Scalar d = duty(w) > Scalar(1) ? Scalar(1) : (duty(w) < Scalar(-1) ? Scalar(-1) : duty(w));
      if (effects_.pwm_quantisation) {
        const Scalar steps = static_cast<Scalar>(effects_.pwm_steps);
        d = std::round(d * steps) / steps;
      }
      duty_(w) = d;
    }
  }

  void set_disturbance_torque(const Vector& wheel_torque_nm) { disturbance_nm_ = wheel_torque_nm; }

  // One control period.
  void advance() {
    exact_increment_rad_.setZero();
    Vector current_integral = Vector::Zero();  // ∫i dt over the period, trapezoidal
    for (int s = 0; s < substeps_; ++s) {
      const Vector current_before = current_;
      applied_v_ = duty_ * bus_v_;
      // Classical RK4 on [ω, i] (and the body's twist ν when wheels slip);
      // the angle uses the same stage speeds.
      Vector k1w, k1i, k2w, k2i, k3w, k3i, k4w, k4i;
      Vector k1v = Vector::Zero(), k2v = Vector::Zero(), k3v = Vector::Zero(), k4v = Vector::Zero();
      const Scalar half = h_ / Scalar(2);
      derivative(speed_, current_, twist_, k1w, k1i, k1v);
      derivative(speed_ + half * k1w, current_ + half * k1i, twist_ + half * k1v, k2w, k2i, k2v);
      derivative(speed_ + half * k2w, current_ + half * k2i, twist_ + half * k2v, k3w, k3i, k3v);
      derivative(speed_ + h_ * k3w, current_ + h_ * k3i, twist_ + h_ * k3v, k4w, k4i, k4v);
      const Scalar sixth = h_ / Scalar(6);
      const Vector angle_step =
          sixth * (Scalar(6) * speed_ + h_ * (k1w + k2w + k3w));  // ∫ω over the step, RK4 stages
      speed_ += sixth * (k1w + Scalar(2) * k2w + Scalar(2) * k3w + k4w);
      current_ += sixth * (k1i + Scalar(2) * k2i + Scalar(2) * k3i + k4i);
      twist_ += sixth * (k1v + Scalar(2) * k2v + Scalar(2) * k3v + k4v);
      exact_increment_rad_ += angle_step;
      current_integral += (h_ / Scalar(2)) * (current_before + current_);
      if (effects_.bus_sag) {
        const Scalar drawn_a = duty_.dot(current_);
        bus_v_ = nominal_bus_v_ - static_cast<Scalar>(effects_.bus_source_resistance_ohm) * drawn_a;
      }
    }
    angle_rad_ += exact_increment_rad_;
    for (int w = 0; w < 3; ++w) {
      // Counts kept as an integer plus a fraction: exact at any distance travelled.
      fraction_counts_(w) += exact_increment_rad_(w) * counts_per_wheel_rad_;
      const Scalar whole = std::floor(fraction_counts_(w));
      fraction_counts_(w) -= whole;
      whole_counts_[static_cast<std::size_t>(w)] += static_cast<std::int64_t>(whole);
    }
    sample_currents(effects_.current_sense_period_mean ? Vector(current_integral / ts_) : current_);
  }

  // Quadrature counter as the timer shows it: wraps at 16 bits.
  [[nodiscard]] std::array<std::uint16_t, 3> encoder_counts() const {
    return {static_cast<std::uint16_t>(whole_counts_[0] & 0xFFFF),
            static_cast<std::uint16_t>(whole_counts_[1] & 0xFFFF),
            static_cast<std::uint16_t>(whole_counts_[2] & 0xFFFF)};
  }

  // Angle increment since the previous call, as the controller should see it:
  // whole counts when the encoder is quantised, the exact angle otherwise.
  Vector take_angle_increment_rad() {
    Vector out;
    if (effects_.encoder_quantisation) {
      for (int w = 0; w < 3; ++w) {
        const auto i = static_cast<std::size_t>(w);
        out(w) = static_cast<Scalar>(whole_counts_[i] - last_reported_counts_[i]) / counts_per_wheel_rad_;
      }
    } else {
      out = exact_increment_rad_;
    }
    last_reported_counts_ = whole_counts_;
    return out;
  }

  [[nodiscard]] const Vector& measured_currents_a() const { return measured_current_; }
  [[nodiscard]] Scalar bus_voltage_v() const { return bus_v_; }
  [[nodiscard]] const Vector& applied_voltage_v() const { return applied_v_; }
  [[nodiscard]] const Vector& wheel_speed_rad_s() const { return speed_; }
  [[nodiscard]] const Vector& current_a() const { return current_; }
  [[nodiscard]] const Vector& wheel_angle_rad() const {
    return angle_rad_;
  }  // for plots; not exact after hours
  // The body's own twist when wheels can slip, else the one the wheels roll it at.
  [[nodiscard]] Vector body_twist() const { return slip_ ? twist_ : Vector(t_robot_ * speed_); }
  [[nodiscard]] const Vector& back_emf_v_per_rad_s() const { return back_emf_; }  // per wheel rad/s
  [[nodiscard]] int substeps() const { return substeps_; }
  [[nodiscard]] const PlantEffects& effects() const { return effects_; }

 private:
  void derivative(const Vector& w, const Vector& i, const Vector& nu, Vector& dw, Vector& di,
                  Vector& dnu) const {
    di = (applied_v_ - resistance_.cwiseProduct(i) - back_emf_.cwiseProduct(w)).cwiseProduct(inductance_inv_);
    Vector load_nm = Vector::Zero();  // torques at the wheel, reflected by n1 to the motor side
    if (slip_) {
      Vector friction_nm = Vector::Zero();
      add_wheel_friction(w, friction_nm);
      Vector rotating_n = Vector::Zero();  // the rotating frame's apparent force on the body
      if (effects_.rotating_frame) {
        rotating_n(0) = mass_ * nu(2) * nu(1);
        rotating_n(1) = -mass_ * nu(2) * nu(0);
      }
      // Slip s = q̇ − J ν accelerates at free − compliance·τ; the contact torque τ
      // makes it decay (ṡ = −s/t) within each traction limit, at the limit beyond.
      const Vector free =
          wheel_inertia_inv_.cwiseProduct(torque_constant_.cwiseProduct(i) - damping_.cwiseProduct(w) -
                                          gear_ratio_ * friction_nm) -
          wheels_from_twist_ * body_inertia_inv_.cwiseProduct(rotating_n);
      const Vector wanted =
          free + (w - wheels_from_twist_ * nu) / static_cast<Scalar>(effects_.rolling_stabilisation_s);
      std::array<bool, 3> at_limit{};
      Vector contact_nm = Vector::Zero();
      for (int pass = 0; pass < 3; ++pass) {
        Matrix system = slip_compliance_;
        Vector right = wanted;
        for (int k = 0; k < 3; ++k) {
          if (at_limit[static_cast<std::size_t>(k)]) {
            system.row(k) = Matrix::Identity().row(k);
            right(k) = contact_nm(k);
          }
        }
        contact_nm = system.inverse() * right;
        bool changed = false;
        for (int k = 0; k < 3; ++k) {
          if (!at_limit[static_cast<std::size_t>(k)] && std::fabs(contact_nm(k)) > traction_limit_nm_(k)) {
            at_limit[static_cast<std::size_t>(k)] = true;
            contact_nm(k) = std::copysign(traction_limit_nm_(k), contact_nm(k));
            changed = true;
          }
        }
        if (!changed) {
          break;
        }
      }
      dnu = body_inertia_inv_.cwiseProduct(wheels_from_twist_.transpose() * contact_nm + rotating_n);
      dw = wheel_inertia_inv_.cwiseProduct(torque_constant_.cwiseProduct(i) - damping_.cwiseProduct(w) -
                                           gear_ratio_ * (friction_nm + contact_nm));
      return;
    }
    dnu.setZero();
    if (effects_.rotating_frame) {
      const Vector twist = t_robot_ * w;
      const Eigen::Matrix<Scalar, 2, 1> force(-mass_ * twist(2) * twist(1), mass_ * twist(2) * twist(0));
      load_nm += t_robot_.transpose().template leftCols<2>() * force;
    }
    add_wheel_friction(w, load_nm);
    dw = inertia_inv_ * (torque_constant_.cwiseProduct(i) - damping_.cwiseProduct(w) - gear_ratio_ * load_nm);
  }

  void add_wheel_friction(const Vector& w, Vector& load_nm) const {
    if (effects_.friction) {
      const Scalar width = static_cast<Scalar>(effects_.friction_smoothing_rad_s);
      for (int k = 0; k < 3; ++k) {
        load_nm(k) += static_cast<Scalar>(effects_.coulomb_torque_nm) * smoothed_sign(w(k) / width) +
                      static_cast<Scalar>(effects_.viscous_torque_nm_s_per_rad) * w(k);
      }
    }
    if (effects_.disturbance) {
      load_nm -= disturbance_nm_;  // an external torque drives the wheel
    }
  }

  // sign(x), smoothed by a cubic within |x| < 1 only: beyond it the friction
  // is exactly Coulomb's, as the identification's model has it (a rational
  // x/(|x|+1) would still be 1 % short at a hundred widths).
  static Scalar smoothed_sign(Scalar x) {
    if (x >= Scalar(1)) {
      return Scalar(1);
    }
    if (x <= Scalar(-1)) {
      return Scalar(-1);
    }
    return Scalar(0.5) * x * (Scalar(3) - x * x);
  }

  void sample_currents(const Vector& sensed_a) {
    measured_current_ = sensed_a;
    for (int w = 0; w < 3; ++w) {
      if (effects_.current_noise) {
        measured_current_(w) += current_noise_a_ * gaussian();
      }
      if (effects_.current_offset) {
        measured_current_(w) += static_cast<Scalar>(effects_.current_offset_a[static_cast<std::size_t>(w)]);
      }
    }
  }

  // xorshift32; Gaussian from the sum of four uniforms (variance 1/3 → scaled
  // to 1): cheap, no tables, tails cut at ±3.5σ like a real ADC's clipping.
  Scalar uniform() {
    rng_ ^= rng_ << 13;
    rng_ ^= rng_ >> 17;
    rng_ ^= rng_ << 5;
    return static_cast<Scalar>(rng_) * static_cast<Scalar>(1.0 / 4294967296.0);
  }
  Scalar gaussian() {
    const Scalar sum = uniform() + uniform() + uniform() + uniform() - Scalar(2);
    return sum * static_cast<Scalar>(1.7320508075688772);
  }

  PlantEffects effects_;
  Scalar ts_;
  Scalar h_{};
  int substeps_ = 1;
  Matrix inertia_inv_;
  Matrix t_robot_;
  Vector resistance_, inductance_inv_, torque_constant_, back_emf_, damping_;
  Scalar gear_ratio_{}, mass_{}, counts_per_wheel_rad_{}, nominal_bus_v_{}, current_noise_a_{};
  Vector speed_, current_, duty_ = Vector::Zero(), applied_v_, disturbance_nm_;
  bool slip_ = false;
  Matrix wheels_from_twist_ = Matrix::Zero(), slip_compliance_ = Matrix::Zero();
  Vector body_inertia_inv_ = Vector::Zero(), wheel_inertia_inv_ = Vector::Zero(),
         traction_limit_nm_ = Vector::Zero(), twist_ = Vector::Zero();
  Vector exact_increment_rad_, angle_rad_, fraction_counts_, measured_current_;
  std::array<std::int64_t, 3> whole_counts_{};
  std::array<std::int64_t, 3> last_reported_counts_{};
  Scalar bus_v_{};
  std::uint32_t rng_ = 1;
};

}  // namespace kiwi::control
