// Host-side design of the gain sets (double precision): discrete LQR with
// integral action, steady-state Kalman observers, the per-wheel PI baseline
// tuned to the same rise time, and the reference-shaping limits.
#pragma once

#include <Eigen/Core>
#include <string>

#include "kiwi/control/drive_gains.hpp"
#include "kiwi/control/riccati.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::control {

struct DesignOptions {
  // Closed-loop speed bandwidth of the PI baseline's speed loop (crossover);
  // the LQR weight is then searched until its ξ-step rise time equals the PI's.
  double speed_bandwidth_hz = 4.0;
  double current_bandwidth_hz = 800.0;  // PI current loop, limited to f_s/25
  double current_weight = 1e-3;         // LQR weight on current deviation, relative to (1/I_max)²
  // Kalman process noise: voltage error (PWM resolution, dead time) and torque
  // disturbance at the wheel (friction, floor), as white-noise intensities.
  double voltage_noise_v = 0.2;
  double torque_noise_nm = 0.5;
  double accel_current_fraction = 0.6;  // shaping: acceleration that needs this share of I_max
  double jerk_time_s = 0.05;            // shaping: time to reach full acceleration
};

// The matrices handed to the Riccati solver, kept so tests (and Octave) can
// solve the same problems independently.
struct LqrProblem {
  Eigen::Matrix<double, 9, 9> a;  // augmented [ω i z]
  Eigen::Matrix<double, 9, 3> b;
  Eigen::Matrix<double, 9, 9> q;
  Eigen::Matrix<double, 3, 3> r;
};

template <int P>
struct KalmanProblem {
  Eigen::Matrix<double, 9, 9> a;  // ZOH model [φ ω i]
  Eigen::Matrix<double, P, 9> c;
  Eigen::Matrix<double, 9, 9> q;  // process noise covariance per tick
  Eigen::Matrix<double, P, P> r;  // measurement noise covariance
};

struct DesignReport {
  RiccatiReport lqr;
  RiccatiReport kalman;
  RiccatiReport kalman_angles;
  double lqr_integral_weight = 0.0;
  double rise_time_pi_s = 0.0;    // ξ step on the nominal linear model, no shaping
  double rise_time_mimo_s = 0.0;  // same for the LQR
  double largest_closed_loop_pole = 0.0;
  double largest_observer_pole = 0.0;
};

LqrProblem make_lqr_problem(const model::Parameters& p, double ts_s, double integral_weight,
                            const DesignOptions& options);
KalmanProblem<6> make_kalman_problem(const model::Parameters& p, double ts_s, const DesignOptions& options);
KalmanProblem<3> make_kalman_problem_angles_only(const model::Parameters& p, double ts_s,
                                                 const DesignOptions& options);

// Current-estimator gain L = P⁻Cᵀ(C P⁻ Cᵀ + R)⁻¹ from the a-priori DARE solution.
template <int P>
Eigen::Matrix<double, 9, P> kalman_gain(const KalmanProblem<P>& problem, RiccatiReport* report) {
  return kalman_current_estimator_gain(problem.a, problem.c, problem.q, problem.r, report);
}

// Throws std::runtime_error when a Riccati solution does not converge or its
// residual is too large (host only).
ControllerGains<double> design_controller_gains(const model::Parameters& p, double ts_s,
                                                const DesignOptions& options = {},
                                                DesignReport* report = nullptr);

// Octave script that solves the same LQR and Kalman problems with the control
// package's dlqr/dlqe and exits non-zero when they disagree with ours.
std::string octave_cross_check_script(const model::Parameters& p, double ts_s, const DesignOptions& options,
                                      double relative_tolerance);

}  // namespace kiwi::control
