#include "kiwi/control/design.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "kiwi/control/drive_controller.hpp"
#include "kiwi/model/constants.hpp"
#include "kiwi/model/discrete_drivetrain.hpp"
#include "kiwi/model/drivetrain.hpp"
#include "kiwi/model/kinematics.hpp"

namespace kiwi::control {

namespace {

constexpr double kMaxRelativeResidual = 1e-8;

using Matrix9 = Eigen::Matrix<double, 9, 9>;

model::DiscreteModel<double> zoh_model(const model::Parameters& p, double ts_s) {
  return model::discretize_drivetrain(p, ts_s, model::DiscretizationMethod::zoh);
}

Eigen::Vector3d per_motor(const model::Parameters& p, double model::DriveBlock::*field) {
  Eigen::Vector3d v;
  for (std::size_t i = 0; i < model::kWheelCount; ++i) {
    v(static_cast<Eigen::Index>(i)) = p.motors[i].*field;
  }
  return v;
}

// Momentum weighting: errors are weighted as the body momentum they carry
// (M·ω), normalised, so rotation and translation converge equally fast.
Eigen::Matrix3d momentum_weight(const model::Parameters& p) {
  const Eigen::Matrix3d m = model::mass_matrix(p);
  const Eigen::Matrix3d mn = m / m.norm();
  return mn.transpose() * mn;
}

void require(const RiccatiReport& report, const char* what) {
  if (!report.converged || !(report.relative_residual < kMaxRelativeResidual)) {
    std::ostringstream text;
    text << what << ": Riccati solution rejected (converged " << report.converged << ", relative residual "
         << report.relative_residual << ")";
    throw std::runtime_error(text.str());
  }
}

// Spectral radius from ‖A^(2^j)‖^(1/2^j), normalising after each squaring
// (cheaper to compile than a general eigensolver, and enough to report a pole).
double spectral_radius(const Matrix9& m) {
  Matrix9 power = m;
  double log_scale = 0.0;
  double scale_exponent = 1.0;
  for (int j = 0; j < 40; ++j) {
    const double norm = power.norm();
    if (norm == 0.0) {
      return 0.0;
    }
    power /= norm;
    log_scale += std::log(norm) / scale_exponent;
    power = power * power;
    scale_exponent *= 2.0;
  }
  return std::exp(log_scale + std::log(power.norm()) / scale_exponent);
}

// 10 %→90 % rise time of ξ̇ after a small ξ step, the controller running on the
// nominal ZOH model with exact measurements (design-time comparison only).
template <typename Controller>
double xi_rise_time_s(Controller& controller, const model::DiscreteModel<double>& plant,
                      const model::Parameters& p, double max_time_s) {
  constexpr double kStep = 0.05;  // m/s: small, so neither controller limits anything
  controller.reset();
  controller.set_twist_command(Eigen::Vector3d(kStep, 0.0, 0.0));
  const Eigen::Matrix3d t_robot = model::robot_twist_from_wheels_matrix<double>(p.geometry);
  Eigen::Matrix<double, 9, 1> x = Eigen::Matrix<double, 9, 1>::Zero();
  ControlInput<double> in;
  in.currents_valid = true;
  in.bus_voltage_v = p.electronics.bus_voltage_v;
  in.wheel_angle_increment_rad.setZero();
  in.motor_current_a.setZero();
  double t10 = -1.0;
  const auto ticks = static_cast<long>(max_time_s / plant.ts_s);
  for (long k = 0; k < ticks; ++k) {
    const auto out = controller.step(in);
    const Eigen::Matrix<double, 9, 1> next = plant.ad * x + plant.bd * out.voltage_v;
    in.wheel_angle_increment_rad = next.head<3>() - x.head<3>();
    in.motor_current_a = next.tail<3>();
    x = next;
    const double xi_speed = (t_robot * x.segment<3>(3))(0);
    const double t = static_cast<double>(k + 1) * plant.ts_s;
    if (t10 < 0.0 && xi_speed >= 0.1 * kStep) {
      t10 = t;
    }
    if (xi_speed >= 0.9 * kStep) {
      return t - t10;
    }
  }
  return max_time_s;
}

// Acceleration limit (weighted twist norm) that needs `fraction` of the
// current limit in the worst direction.
double accel_limit(const model::Parameters& p, double fraction) {
  return fraction * p.electronics.current_limit_a / model::worst_current_per_twist_accel(p);
}

}  // namespace

LqrProblem make_lqr_problem(const model::Parameters& p, double ts_s, double integral_weight,
                            const DesignOptions& options) {
  const auto plant = zoh_model(p, ts_s);
  LqrProblem problem;
  problem.a.setZero();
  problem.b.setZero();
  problem.a.topLeftCorner<6, 6>() = plant.ad.block<6, 6>(3, 3);
  problem.a.block<3, 3>(6, 0) = -ts_s * Eigen::Matrix3d::Identity();
  problem.a.block<3, 3>(6, 6).setIdentity();
  problem.b.topRows<6>() = plant.bd.block<6, 3>(3, 0);
  const double bandwidth_rad_s = 2.0 * model::kPi * options.speed_bandwidth_hz;
  const Eigen::Matrix3d weight = momentum_weight(p);
  const double current_limit = p.electronics.current_limit_a;
  const double bus = p.electronics.bus_voltage_v;
  problem.q.setZero();
  problem.q.block<3, 3>(0, 0) = integral_weight / (bandwidth_rad_s * bandwidth_rad_s) * weight;
  problem.q.block<3, 3>(3, 3) =
      options.current_weight / (current_limit * current_limit) * Eigen::Matrix3d::Identity();
  problem.q.block<3, 3>(6, 6) = integral_weight * weight;
  problem.r = Eigen::Matrix3d::Identity() / (bus * bus);
  return problem;
}

namespace {

template <int P>
KalmanProblem<P> kalman_problem(const model::Parameters& p, double ts_s, const DesignOptions& options) {
  const auto plant = zoh_model(p, ts_s);
  KalmanProblem<P> problem;
  problem.a = plant.ad;
  problem.c.setZero();
  problem.c.template leftCols<3>().setIdentity();
  if constexpr (P == 6) {
    problem.c.template block<3, 3>(3, 6).setIdentity();
  }
  // Disturbance torque at the wheel, held over a tick: enters as n1·τ through (Θ_Σ + n1 M)⁻¹.
  const Eigen::Matrix3d to_accel = p.gear_ratio * model::drive_inertia_matrix(p).inverse();
  Eigen::Matrix<double, 9, 3> torque_input = Eigen::Matrix<double, 9, 3>::Zero();
  torque_input.topRows<3>() = 0.5 * ts_s * ts_s * to_accel;
  torque_input.middleRows<3>(3) = ts_s * to_accel;
  problem.q = options.voltage_noise_v * options.voltage_noise_v * plant.bd * plant.bd.transpose() +
              options.torque_noise_nm * options.torque_noise_nm * torque_input * torque_input.transpose();
  const double rad_per_count = 2.0 * model::kPi / p.encoder_counts_per_wheel_rev();
  problem.r.setZero();
  problem.r.template topLeftCorner<3, 3>() =
      rad_per_count * rad_per_count / 12.0 * Eigen::Matrix3d::Identity();
  if constexpr (P == 6) {
    const double sigma = p.electronics.current_noise_a;
    problem.r.template bottomRightCorner<3, 3>() = sigma * sigma * Eigen::Matrix3d::Identity();
  }
  return problem;
}

}  // namespace

KalmanProblem<6> make_kalman_problem(const model::Parameters& p, double ts_s, const DesignOptions& options) {
  return kalman_problem<6>(p, ts_s, options);
}

KalmanProblem<3> make_kalman_problem_angles_only(const model::Parameters& p, double ts_s,
                                                 const DesignOptions& options) {
  return kalman_problem<3>(p, ts_s, options);
}

ControllerGains<double> design_controller_gains(const model::Parameters& p, double ts_s,
                                                const DesignOptions& options, DesignReport* report) {
  DesignReport local;
  DesignReport& rep = report != nullptr ? *report : local;
  const auto plant = zoh_model(p, ts_s);
  const Eigen::Vector3d kt = per_motor(p, &model::DriveBlock::torque_constant_nm_per_a);
  const Eigen::Vector3d ke = per_motor(p, &model::DriveBlock::speed_constant_v_s_per_rad);
  const Eigen::Vector3d resistance = per_motor(p, &model::DriveBlock::resistance_ohm);
  const Eigen::Vector3d inductance = per_motor(p, &model::DriveBlock::inductance_h);
  const Eigen::Vector3d damping = per_motor(p, &model::DriveBlock::resultant_damping_nm_s_per_rad);
  const Eigen::Matrix3d inertia = model::drive_inertia_matrix(p);
  const Eigen::Matrix3d t_robot = model::robot_twist_from_wheels_matrix<double>(p.geometry);
  const double accel = accel_limit(p, options.accel_current_fraction);

  ControllerGains<double> g;
  // --- PI baseline.
  auto& pi = g.pi;
  pi.ts_s = ts_s;
  const double current_bw = 2.0 * model::kPi * std::min(options.current_bandwidth_hz, 1.0 / (25.0 * ts_s));
  const double speed_bw = 2.0 * model::kPi * options.speed_bandwidth_hz;
  for (int w = 0; w < 3; ++w) {
    pi.current_kp_v_per_a(w) = inductance(w) * current_bw;  // zero cancels the electrical pole
    pi.current_ki_v_per_a_s(w) = resistance(w) * current_bw;
    pi.speed_kp_a_per_rad_s(w) = inertia(w, w) * speed_bw / kt(w);  // wheel's own inertia only
    pi.speed_ki_a_per_rad(w) = pi.speed_kp_a_per_rad_s(w) * speed_bw / 4.0;
  }
  pi.back_emf_v_per_rad_s = ke / p.gear_ratio;
  pi.resistance_ohm = resistance;
  // Encoder differentiation filter at 10× the speed bandwidth.
  pi.speed_filter_coefficient = 1.0 - std::exp(-10.0 * speed_bw * ts_s);
  pi.wheel_speeds_from_twist = model::wheel_speeds_from_twist_matrix<double>(p.geometry);
  pi.pitch_radius_m = p.geometry.pitch_radius_m;
  pi.wheel_speed_limit_rad_s = p.electronics.wheel_speed_limit_rad_s;
  pi.twist_accel_limit = accel;
  pi.twist_jerk_limit = accel / options.jerk_time_s;
  pi.current_limit_a = p.electronics.current_limit_a;

  // --- MIMO: model, observers, feedforward.
  auto& m = g.mimo;
  m.ts_s = ts_s;
  m.angle_from_dynamics = plant.ad.block<3, 6>(0, 3);
  m.angle_from_voltage = plant.bd.topRows<3>();
  m.dynamics = plant.ad.block<6, 6>(3, 3);
  m.dynamics_from_voltage = plant.bd.bottomRows<6>();
  m.observer_gain = kalman_gain<6>(make_kalman_problem(p, ts_s, options), &rep.kalman);
  require(rep.kalman, "Kalman observer (angles and currents)");
  m.observer_gain_angles =
      kalman_gain<3>(make_kalman_problem_angles_only(p, ts_s, options), &rep.kalman_angles);
  require(rep.kalman_angles, "Kalman observer (angles only)");
  m.wheel_speeds_from_twist = model::wheel_speeds_from_twist_matrix<double>(p.geometry);
  m.twist_from_wheel_speeds = t_robot;
  m.current_per_wheel_accel = kt.cwiseInverse().asDiagonal() * inertia;
  m.current_per_body_force =
      (p.gear_ratio * kt.cwiseInverse()).asDiagonal() * t_robot.transpose().leftCols<2>();
  m.current_per_wheel_speed = damping.cwiseQuotient(kt);
  m.back_emf_v_per_rad_s = ke / p.gear_ratio;
  m.resistance_ohm = resistance;
  m.body_mass_kg = p.body.mass_kg;
  m.pitch_radius_m = p.geometry.pitch_radius_m;
  m.wheel_speed_limit_rad_s = p.electronics.wheel_speed_limit_rad_s;
  m.twist_accel_limit = accel;
  m.twist_jerk_limit = accel / options.jerk_time_s;
  m.current_limit_a = p.electronics.current_limit_a;
  // Integrator clamp: the wheel-angle lag that full current would correct.
  m.integrator_limit_rad = 1.0;

  // --- rise time of the PI without reference shaping, then the LQR weight
  // that gives the same rise time (bisection in log scale).
  auto unshaped = g;
  for (auto* limits : {&unshaped.mimo.twist_accel_limit, &unshaped.pi.twist_accel_limit}) {
    *limits = 1e9;
  }
  unshaped.mimo.twist_jerk_limit = 1e12;
  unshaped.pi.twist_jerk_limit = 1e12;
  {
    PerWheelPiController<double> baseline(unshaped.pi);
    rep.rise_time_pi_s = xi_rise_time_s(baseline, plant, p, 2.0);
  }
  double low = -6.0;  // log10 of the integral weight
  double high = 14.0;
  for (int iteration = 0; iteration < 28; ++iteration) {
    const double mid = 0.5 * (low + high);
    const LqrProblem problem = make_lqr_problem(p, ts_s, std::pow(10.0, mid), options);
    const auto solution = solve_dare<9, 3>(problem.a, problem.b, problem.q, problem.r);
    unshaped.mimo.feedback = solution.gain;
    DriveController<double> candidate(unshaped.mimo);
    const double rise = xi_rise_time_s(candidate, plant, p, 2.0);
    if (rise > rep.rise_time_pi_s) {
      low = mid;
    } else {
      high = mid;
    }
  }
  rep.lqr_integral_weight = std::pow(10.0, high);
  const LqrProblem problem = make_lqr_problem(p, ts_s, rep.lqr_integral_weight, options);
  const auto solution = solve_dare<9, 3>(problem.a, problem.b, problem.q, problem.r);
  rep.lqr = solution.report;
  require(rep.lqr, "LQR");
  m.feedback = solution.gain;
  unshaped.mimo.feedback = m.feedback;
  {
    DriveController<double> final_design(unshaped.mimo);
    rep.rise_time_mimo_s = xi_rise_time_s(final_design, plant, p, 2.0);
  }
  rep.largest_closed_loop_pole = spectral_radius(problem.a - problem.b * m.feedback);
  Matrix9 observer_error = plant.ad - m.observer_gain * make_kalman_problem(p, ts_s, options).c * plant.ad;
  rep.largest_observer_pole = spectral_radius(observer_error);
  return g;
}

std::string octave_cross_check_script(const model::Parameters& p, double ts_s, const DesignOptions& options,
                                      double relative_tolerance) {
  DesignReport report;
  const auto gains = design_controller_gains(p, ts_s, options, &report);
  const LqrProblem lqr = make_lqr_problem(p, ts_s, report.lqr_integral_weight, options);
  const auto kalman = make_kalman_problem(p, ts_s, options);
  std::ostringstream s;
  s.precision(17);
  auto put = [&s](const char* name, const auto& matrix) {
    s << name << " = [";
    for (Eigen::Index r = 0; r < matrix.rows(); ++r) {
      for (Eigen::Index c = 0; c < matrix.cols(); ++c) {
        s << matrix(r, c) << (c + 1 < matrix.cols() ? " " : "");
      }
      s << (r + 1 < matrix.rows() ? "; " : "");
    }
    s << "];\n";
  };
  s << "pkg load control\n";
  put("A", lqr.a);
  put("B", lqr.b);
  put("Q", lqr.q);
  put("R", lqr.r);
  put("K_ours", gains.mimo.feedback);
  put("Ak", kalman.a);
  put("Ck", kalman.c);
  put("Qk", kalman.q);
  put("Rk", kalman.r);
  put("L_ours", gains.mimo.observer_gain);
  s << "tol = " << relative_tolerance << ";\n";
  s << "K = dlqr(A, B, Q, R);\n"
       "[L, P] = dlqe(Ak, eye(9), Ck, Qk, Rk);\n"
       "ek = norm(K - K_ours) / norm(K);\n"
       "el = norm(L - L_ours) / norm(L);\n"
       "printf('dlqr relative difference %.3g, dlqe relative difference %.3g (tolerance %.3g)\\n', ek, el, "
       "tol);\n"
       "if !(ek < tol && el < tol)\n  disp(K); disp(K_ours); disp(L); disp(L_ours); exit(1);\nend\n"
       "exit(0);\n";
  return s.str();
}

}  // namespace kiwi::control
