#include "kiwi/ident/fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>

#include "kiwi/ident/least_squares.hpp"
#include "kiwi/model/kinematics.hpp"
#include "signals.hpp"

namespace kiwi::ident {

namespace {

constexpr double kPi = 3.14159265358979323846;

// A mechanical-phase sample's current is the mean over the tick before it
// (capture.hpp): centred half a tick before the angle sampled at its end.
constexpr double kCurrentShiftTicks = 0.5;

std::string motor_label(std::size_t w) {
  return "motor " + std::to_string(w + 1);
}

std::string format(double value, int precision = 3) {
  std::ostringstream out;
  out.precision(precision);
  out << value;
  return out.str();
}

double period_of(const std::vector<CaptureSample>& samples, const char* phase) {
  const double period = samples.front().period_s;
  for (const auto& s : samples) {
    if (std::fabs(s.period_s - period) > 1e-9 * period) {
      throw Refusal(std::string(phase) + " phase: the tick period changes within the phase");
    }
  }
  return period;
}

// Standard error of f(θ) by the delta method, numerical gradient.
double propagated_error(const LeastSquaresResult& fit,
                        const std::function<double(const Eigen::VectorXd&)>& f) {
  const Eigen::Index p = fit.theta.size();
  Eigen::VectorXd gradient(p);
  for (Eigen::Index k = 0; k < p; ++k) {
    const double h = 1e-6 * std::max(std::fabs(fit.theta(k)), 1e-12);
    Eigen::VectorXd plus = fit.theta;
    Eigen::VectorXd minus = fit.theta;
    plus(k) += h;
    minus(k) -= h;
    gradient(k) = (f(plus) - f(minus)) / (2.0 * h);
  }
  return std::sqrt(std::max(0.0, gradient.dot(fit.covariance * gradient)));
}

void check_excitation(const std::vector<CaptureSample>& samples, const model::Parameters& base,
                      const FitSettings& settings, const char* phase) {
  for (std::size_t w = 0; w < 3; ++w) {
    double sum = 0.0;
    double sum2 = 0.0;
    std::size_t saturated = 0;
    double peak_current = 0.0;
    for (const auto& s : samples) {
      sum += s.voltage_v[w];
      sum2 += s.voltage_v[w] * s.voltage_v[w];
      if (std::fabs(s.voltage_v[w]) >= 0.98 * base.electronics.bus_voltage_v) {
        ++saturated;
      }
      peak_current = std::max(peak_current, std::fabs(s.current_a[w]));
    }
    const double n = static_cast<double>(samples.size());
    const double std_v = std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)));
    if (std_v < settings.min_voltage_std_v) {
      throw Refusal(std::string(phase) + " phase, " + motor_label(w) + ": excitation too small (voltage σ " +
                    format(std_v) + " V, at least " + format(settings.min_voltage_std_v) + " V needed)");
    }
    if (static_cast<double>(saturated) > settings.saturation_fraction * n) {
      throw Refusal(std::string(phase) + " phase, " + motor_label(w) + ": excitation saturated (" +
                    format(100.0 * static_cast<double>(saturated) / n) +
                    " % of the ticks at the bus voltage): lower its amplitude");
    }
    if (peak_current > base.electronics.current_limit_a) {
      throw Refusal(std::string(phase) + " phase, " + motor_label(w) + ": current reached " +
                    format(peak_current) + " A, above the limit " + format(base.electronics.current_limit_a) +
                    " A: lower the excitation");
    }
  }
}

struct WheelSignals {
  std::vector<double> angle_rad;        // at the start of each tick
  std::vector<double> current_a;        // offset removed
  std::vector<double> raw_speed_rad_s;  // lightly smoothed, for signs and validity
};

WheelSignals wheel_signals(const std::vector<CaptureSample>& samples, std::size_t w, double counts_per_rad,
                           double offset_a, double period_s) {
  WheelSignals out;
  std::vector<double> increments(samples.size());
  out.current_a.resize(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    increments[k] = static_cast<double>(samples[k].encoder_increment[w]) / counts_per_rad;
    out.current_a[k] = samples[k].current_a[w] - offset_a;
  }
  out.angle_rad = signals::cumulative(increments);
  const signals::Kernel light = signals::make_kernel(2.0);
  out.raw_speed_rad_s.resize(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    out.raw_speed_rad_s[k] = signals::filter_at(out.angle_rad, light, static_cast<double>(k), 1, period_s);
  }
  return out;
}

// valid[k]: the wheel turns faster than min_speed in one direction over the
// whole kernel support around k, so sign(ω) is constant under the filter.
std::vector<int> friction_sign(const std::vector<double>& speed, std::ptrdiff_t half_width,
                               double min_speed) {
  const auto n = static_cast<std::ptrdiff_t>(speed.size());
  std::vector<int> positive(static_cast<std::size_t>(n) + 1, 0);
  std::vector<int> negative(static_cast<std::size_t>(n) + 1, 0);
  for (std::ptrdiff_t k = 0; k < n; ++k) {
    positive[static_cast<std::size_t>(k + 1)] =
        positive[static_cast<std::size_t>(k)] + (speed[static_cast<std::size_t>(k)] > min_speed ? 1 : 0);
    negative[static_cast<std::size_t>(k + 1)] =
        negative[static_cast<std::size_t>(k)] + (speed[static_cast<std::size_t>(k)] < -min_speed ? 1 : 0);
  }
  std::vector<int> sign(static_cast<std::size_t>(n), 0);
  for (std::ptrdiff_t k = half_width; k + half_width < n; ++k) {
    const auto lo = static_cast<std::size_t>(k - half_width);
    const auto hi = static_cast<std::size_t>(k + half_width + 1);
    const int width = static_cast<int>(hi - lo);
    if (positive[hi] - positive[lo] == width) {
      sign[static_cast<std::size_t>(k)] = 1;
    } else if (negative[hi] - negative[lo] == width) {
      sign[static_cast<std::size_t>(k)] = -1;
    }
  }
  return sign;
}

// A capture decimated below the PWM rate cannot resolve the electrical time
// constant (about 0.1 ms): a tick later the current has settled. Where the
// voltage was held for the tick before too, the sample's current is the
// settled one, u = R i + (k_e/n1) ω + L di/dt, with L di/dt (driven by the
// slow speed change, about 1 % of u in a transient) taken from the base
// file's L, and the current-sense offset from the quiet lead-in. R and k_e
// come out; L stays the base file's (the report says so).
// A phase can join several runs, each recorded from rest after its quiet
// lead-in (the drive's captures: a phase longer than its buffer, or several
// motions). Where a run ended still moving and the next starts at rest the
// signals jump, so the filters are wrong within their support of the seam:
// seam[k] marks those samples. A seam is a driven sample followed by at least
// kQuietTicks samples at 0 V on every motor and then driven ones again (a
// phase's trailing rest is none).
std::vector<bool> near_seams(const std::vector<CaptureSample>& samples, std::ptrdiff_t half_width) {
  const auto n = static_cast<std::ptrdiff_t>(samples.size());
  const auto quiet = [&samples](std::ptrdiff_t k) {
    const CaptureSample& sample = samples[static_cast<std::size_t>(k)];
    return sample.voltage_v[0] == 0.0 && sample.voltage_v[1] == 0.0 && sample.voltage_v[2] == 0.0;
  };
  std::vector<bool> seam(samples.size(), false);
  for (std::ptrdiff_t b = 1; b < n; ++b) {
    if (quiet(b - 1) || !quiet(b)) {
      continue;
    }
    std::ptrdiff_t end = b;
    while (end < n && quiet(end)) {
      ++end;
    }
    if (end - b >= static_cast<std::ptrdiff_t>(kQuietTicks) && end < n) {
      for (std::ptrdiff_t k = std::max<std::ptrdiff_t>(0, b - half_width - 1);
           k <= std::min(n - 1, b + half_width + 1); ++k) {
        seam[static_cast<std::size_t>(k)] = true;
      }
    }
  }
  return seam;
}

// An electrical phase whose current hardly varies on motor w: the lead is open.
void refuse_without_current_response(const std::vector<double>& current_a, std::size_t w,
                                     const FitSettings& settings) {
  const auto n = static_cast<double>(current_a.size());
  double mean_i = 0.0;
  for (double i : current_a) {
    mean_i += i;
  }
  mean_i /= n;
  double var_i = 0.0;
  for (double i : current_a) {
    var_i += (i - mean_i) * (i - mean_i);
  }
  if (std::sqrt(var_i / n) < settings.min_current_std_a) {
    throw Refusal("electrical phase, " + motor_label(w) +
                  ": no current response to the voltage steps: a motor lead is open or the motor unplugged");
  }
}

void fit_electrical_quasi_static(const std::vector<CaptureSample>& samples, const model::Parameters& base,
                                 const FitSettings& settings, double period, Identification& out) {
  const std::array<double, 3> offsets = quiet_offsets(samples, "electrical");
  const double counts_per_rad = base.encoder_counts_per_wheel_rev() / (2.0 * kPi);
  // Every regressor is a tick's own mean (no filter): a row needs only the
  // three ticks before it, and a seam only its own samples left out.
  const auto n = static_cast<std::ptrdiff_t>(samples.size());
  const std::ptrdiff_t first = 3;
  const std::ptrdiff_t last = n;
  const std::vector<bool> seam = near_seams(samples, 0);
  for (std::size_t w = 0; w < 3; ++w) {
    const WheelSignals sig = wheel_signals(samples, w, counts_per_rad, offsets[w], period);
    refuse_without_current_response(sig.current_a, w, settings);
    std::vector<std::ptrdiff_t> rows;
    // Held over the ticks of samples k and k - 1: neither current mean holds
    // the transient of a voltage step, so both are quasi-static.
    for (std::ptrdiff_t k = first; k < last; ++k) {
      const double held = samples[static_cast<std::size_t>(k - 1)].voltage_v[w];
      const auto same = [&](std::ptrdiff_t j) {
        return std::fabs(samples[static_cast<std::size_t>(j)].voltage_v[w] - held) <=
               0.02 * std::fabs(held) + 0.05;
      };
      if (same(k - 2) && same(k - 3) && !seam[static_cast<std::size_t>(k)]) {
        rows.push_back(k);
      }
    }
    if (rows.size() < 200) {
      throw Refusal("electrical phase: too few samples with the voltage held (" +
                    std::to_string(rows.size()) + "); hold each level longer");
    }
    const double inductance = base.motors[w].inductance_h;
    Eigen::MatrixXd x(static_cast<Eigen::Index>(rows.size()), 2);
    Eigen::VectorXd y(static_cast<Eigen::Index>(rows.size()));
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const auto k = static_cast<std::size_t>(rows[r]);
      const auto i = static_cast<Eigen::Index>(r);
      // The current is the mean over the tick before sample k (capture.hpp),
      // and so is the speed from that tick's encoder increment: the tick's
      // mean back-EMF. A smoothed speed is not: its bias, σ²·ω''/2, is about
      // 2 % of a 5 ms wheel's speed in a transient at σ = 1 tick.
      x(i, 0) = sig.current_a[k];
      x(i, 1) = (sig.angle_rad[k] - sig.angle_rad[k - 1]) / period;
      y(i) = samples[k - 1].voltage_v[w] - inductance * (sig.current_a[k] - sig.current_a[k - 1]) / period;
    }
    const LeastSquaresResult fit = least_squares(x, y);
    const std::string name = "electrical " + motor_label(w);
    require_identifiable(fit, name, settings);
    if (!(fit.theta(0) > 0.0) || !(fit.theta(1) > 0.0)) {
      throw Refusal(name + ": non-physical estimate (R " + format(fit.theta(0)) + " Ohm, k_e/n1 " +
                    format(fit.theta(1)) +
                    " V*s/rad): the current does not follow the voltage and the speed");
    }
    auto& motor = out.motors[w];
    motor.resistance_ohm = {fit.theta(0), fit.standard_error(0)};
    motor.inductance_h = {inductance, 0.0};
    motor.speed_constant_v_s_per_rad = {fit.theta(1) * base.gear_ratio,
                                        fit.standard_error(1) * base.gear_ratio};
    motor.current_offset_a = offsets[w];
    out.regressions.push_back({name, rows.size(), fit.condition_number, fit.residual_rms});
  }
}

void fit_electrical(const std::vector<CaptureSample>& samples, const model::Parameters& base,
                    const FitSettings& settings, Identification& out) {
  const double period = period_of(samples, "electrical");
  out.electrical_period_s = period;
  check_excitation(samples, base, settings, "electrical");
  if (is_decimated(period)) {
    fit_electrical_quasi_static(samples, base, settings, period, out);
    return;
  }
  const double counts_per_rad = base.encoder_counts_per_wheel_rev() / (2.0 * kPi);
  const signals::Kernel kernel = signals::make_kernel(settings.electrical_speed_sigma_s / period);
  const auto n = static_cast<std::ptrdiff_t>(samples.size());
  const std::ptrdiff_t first = kernel.half_width;
  const std::ptrdiff_t last = n - 2 - kernel.half_width;
  if (last - first < 200) {
    throw Refusal("electrical phase: too short (" + std::to_string(n) + " ticks)");
  }
  const std::vector<bool> seam = near_seams(samples, kernel.half_width + 1);
  std::vector<std::ptrdiff_t> rows;
  for (std::ptrdiff_t k = first; k < last; ++k) {
    if (!seam[static_cast<std::size_t>(k)]) {
      rows.push_back(k);
    }
  }
  // Two regressions per motor. k_e from the speed smoothed over
  // electrical_speed_sigma_s, which averages the counts' quantisation away;
  // then R and L with that k_e's back-EMF taken off the voltage, from a speed
  // smoothed over only electrical_lag_sigma_s: a wide smoothing lags a lifted
  // wheel's fast speed and biased R and L (R +0.28 %, L −1.04 %), and with
  // the back-EMF's coefficient known the speed's noise is a small part of
  // the regressor u − k_e ω.
  const signals::Kernel lag_kernel = signals::make_kernel(settings.electrical_lag_sigma_s / period);
  const auto a_checked = [](const LeastSquaresResult& fit, const std::string& name) {
    const double a = fit.theta(0);
    if (!(a > 0.0 && a < 1.0) || !(fit.theta(1) > 0.0)) {
      throw Refusal(name + ": the current does not follow a first-order lag (a = " + format(a) +
                    "): sample the current at the PWM rate, in step with the voltage");
    }
    return a;
  };
  for (std::size_t w = 0; w < 3; ++w) {
    const WheelSignals sig = wheel_signals(samples, w, counts_per_rad, 0.0, period);
    refuse_without_current_response(sig.current_a, w, settings);
    // Mean speed over tick k: the smoothed angle's slope at its midpoint.
    const auto speed = [&sig, period](const signals::Kernel& smoothing, std::ptrdiff_t k) {
      return signals::filter_at(sig.angle_rad, smoothing, static_cast<double>(k) + 0.5, 1, period);
    };
    const auto rows_n = static_cast<Eigen::Index>(rows.size());
    Eigen::MatrixXd x(rows_n, 4);
    Eigen::VectorXd y(rows_n);
    for (std::size_t row = 0; row < rows.size(); ++row) {
      const std::ptrdiff_t k = rows[row];
      const auto r = static_cast<Eigen::Index>(row);
      const auto kk = static_cast<std::size_t>(k);
      x(r, 0) = sig.current_a[kk];
      x(r, 1) = samples[kk].voltage_v[w];
      x(r, 2) = speed(kernel, k);
      x(r, 3) = 1.0;
      y(r) = sig.current_a[kk + 1];
    }
    const LeastSquaresResult fit = least_squares(x, y);
    const std::string name = "electrical " + motor_label(w);
    require_identifiable(fit, name, settings);
    a_checked(fit, name);
    const auto back_emf = [](const Eigen::VectorXd& t) { return -t(2) / t(1); };
    const double back_emf_v_per_wheel_rad_s = back_emf(fit.theta);

    Eigen::MatrixXd lag_x(rows_n, 3);
    for (std::size_t row = 0; row < rows.size(); ++row) {
      const std::ptrdiff_t k = rows[row];
      const auto r = static_cast<Eigen::Index>(row);
      lag_x(r, 0) = x(r, 0);
      lag_x(r, 1) = x(r, 1) - back_emf_v_per_wheel_rad_s * speed(lag_kernel, k);
      lag_x(r, 2) = 1.0;
    }
    const LeastSquaresResult lag_fit = least_squares(lag_x, y);
    const std::string lag_name = name + ", R and L";
    require_identifiable(lag_fit, lag_name, settings);
    const double a = a_checked(lag_fit, lag_name);
    const auto resistance = [](const Eigen::VectorXd& t) { return (1.0 - t(0)) / t(1); };
    const auto inductance = [period, resistance](const Eigen::VectorXd& t) {
      return -resistance(t) * period / std::log(t(0));
    };
    auto& motor = out.motors[w];
    // Their standard errors leave out k_e's uncertainty.
    motor.resistance_ohm = {resistance(lag_fit.theta), propagated_error(lag_fit, resistance)};
    motor.inductance_h = {inductance(lag_fit.theta), propagated_error(lag_fit, inductance)};
    motor.speed_constant_v_s_per_rad = {back_emf_v_per_wheel_rad_s * base.gear_ratio,
                                        propagated_error(fit, back_emf) * base.gear_ratio};
    motor.current_offset_a = lag_fit.theta(2) / (1.0 - a);
    out.regressions.push_back({name, rows.size(), fit.condition_number, fit.residual_rms});
    out.regressions.push_back({lag_name, rows.size(), lag_fit.condition_number, lag_fit.residual_rms});
  }
}

void fit_blocks(const std::vector<CaptureSample>& samples, const model::Parameters& base,
                const FitSettings& settings, Identification& out) {
  const double period = period_of(samples, "blocks");
  check_excitation(samples, base, settings, "blocks");
  const std::array<double, 3> offsets = quiet_offsets(samples, "blocks");
  const double counts_per_rad = base.encoder_counts_per_wheel_rev() / (2.0 * kPi);
  const signals::Kernel kernel = signals::make_kernel(settings.blocks_sigma_s / period);
  const double n1 = base.gear_ratio;
  const std::vector<bool> seam = near_seams(samples, kernel.half_width);
  for (std::size_t w = 0; w < 3; ++w) {
    const WheelSignals sig = wheel_signals(samples, w, counts_per_rad, offsets[w], period);
    const std::vector<int> sign =
        friction_sign(sig.raw_speed_rad_s, kernel.half_width, settings.min_speed_rad_s);
    std::vector<std::size_t> rows;
    for (std::size_t k = 0; k < sign.size(); ++k) {
      if (sign[k] != 0 && !seam[k]) {
        rows.push_back(k);
      }
    }
    const double turning = static_cast<double>(rows.size()) / static_cast<double>(samples.size());
    if (turning < settings.min_turning_fraction) {
      throw Refusal("blocks phase, wheel " + std::to_string(w + 1) + ": turned faster than " +
                    format(settings.min_speed_rad_s) + " rad/s in only " + format(100.0 * turning) +
                    " % of the ticks although driven: the wheel stalled or its encoder is dead");
    }
    const double k_t = out.motors[w].speed_constant_v_s_per_rad.value;
    Eigen::MatrixXd x(static_cast<Eigen::Index>(rows.size()), 3);
    Eigen::VectorXd y(static_cast<Eigen::Index>(rows.size()));
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const auto at = static_cast<double>(rows[r]);
      const auto i = static_cast<Eigen::Index>(r);
      x(i, 0) = signals::filter_at(sig.angle_rad, kernel, at, 2, period);
      x(i, 1) = signals::filter_at(sig.angle_rad, kernel, at, 1, period);
      x(i, 2) = n1 * sign[rows[r]];
      y(i) = k_t * signals::filter_at(sig.current_a, kernel, at + kCurrentShiftTicks, 0, period);
    }
    const LeastSquaresResult fit = least_squares(x, y);
    const std::string name = "blocks wheel " + std::to_string(w + 1);
    require_identifiable(fit, name, settings);
    // k_t's own uncertainty scales every estimate of this row alike.
    const double kt_rel = out.motors[w].speed_constant_v_s_per_rad.standard_error / k_t;
    const auto with_kt = [&](Eigen::Index k) {
      return Estimate{fit.theta(k), std::hypot(fit.standard_error(k), kt_rel * fit.theta(k))};
    };
    auto& motor = out.motors[w];
    motor.resultant_inertia_kg_m2 = with_kt(0);
    motor.resultant_damping_nm_s_per_rad = with_kt(1);
    motor.coulomb_wheel_nm = with_kt(2);
    if (!(fit.theta(0) > 0.0) || !(fit.theta(1) > 0.0)) {
      throw Refusal(name + ": non-physical estimate (Θ_Σ " + format(fit.theta(0)) + ", B_Σ " +
                    format(fit.theta(1)) + "): the wheel's motion does not follow its torque");
    }
    out.regressions.push_back({name, rows.size(), fit.condition_number, fit.residual_rms});
  }
}

// Minimum rows of the floor regression, for its two estimates and a residual.
constexpr std::size_t kMinFloorRows = 100;
// Minimum windows of the slip check (each gives 3 equations for 2 estimates).
constexpr std::size_t kMinSlipWindows = 10;

// A column of the floor regressor can be far above its noise (small standard
// error, small condition number) and still carry little of the torque, as
// the yaw acceleration of a floor motion without turns does. Its estimate
// then takes up the other terms' systematic errors (k_t, Θ_Σ, B_Σ, friction
// from the lifted phases, about 1 %) magnified by 1 / share.
void check_torque_shares(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const LeastSquaresResult& fit,
                         const FitSettings& settings) {
  const std::array<const char*, 2> names{"the body mass m_r", "the yaw inertia J_z"};
  for (Eigen::Index k = 0; k < 2; ++k) {
    const double share = (x.col(k) * fit.theta(k)).norm() / y.norm();
    if (!(share >= settings.min_torque_share)) {
      throw Refusal(
          "floor body: not identifiable from this capture: " +
          std::string(names[static_cast<std::size_t>(k)]) + " accounts for " + format(100.0 * share) +
          " % of the floor torque (at least " + format(100.0 * settings.min_torque_share) +
          " % needed: a 1 % error in the lifted-wheel terms may move it by 1 / share, " +
          format(1.0 / share) + " %); the regressor's condition number is " + format(fit.condition_number) +
          ", its standard error " + format(100.0 * fit.standard_error(k) / std::fabs(fit.theta(k))) + " %: " +
          (k == 1 ? "turn the robot in the floor motion (allow a larger heading excursion)"
                  : "translate the robot in the floor motion (allow a larger excursion)"));
    }
  }
}

// One floor tick of all three wheels, for the slip check: torque y = X θ.
struct FloorTick {
  Eigen::Matrix<double, 3, 2> x;
  Eigen::Vector3d y;
  bool near_seam = false;  // a window holding it starts afresh after it
};

// A wheel j that spins against the floor adds its slip speed s_j to its
// encoder only, so the residual of the floor regression is X θ − y =
// n1 M(θ) ṡ_j e_j, M = Tᵀ diag(m, m, J_z) T. Per tick the encoders' noise
// hides it; integrated over windows the regression becomes n1 M(θ) Δω −
// ∫ y dt, noisy only by the encoders' speed noise, and a slip that builds
// up shows as a change of s_j. Fitting each window with an unknown Δs_j
// (projecting M(θ) e_j out) leaves 2 equations a window instead of 3: the
// residual per equation stays for a rigid robot and drops for the wheel that
// slipped. Returns that drop per wheel.
std::array<double, 3> slip_residual_drops(const std::vector<FloorTick>& ticks,
                                          const Eigen::Vector2d& theta_rigid,
                                          const Eigen::Matrix3d& mass_part, const Eigen::Matrix3d& yaw_part,
                                          double period, const FitSettings& settings) {
  const auto window = static_cast<std::size_t>(std::lround(settings.slip_window_s / period));
  std::vector<Eigen::Matrix<double, 3, 2>> xw;
  std::vector<Eigen::Vector3d> yw;
  Eigen::Matrix<double, 3, 2> xs = Eigen::Matrix<double, 3, 2>::Zero();
  Eigen::Vector3d ys = Eigen::Vector3d::Zero();
  std::size_t length = 0;
  for (const auto& tick : ticks) {
    if (tick.near_seam) {
      xs.setZero();
      ys.setZero();
      length = 0;
      continue;
    }
    xs += tick.x * period;
    ys += tick.y * period;
    if (++length == window) {
      xw.push_back(xs);
      yw.push_back(ys);
      xs.setZero();
      ys.setZero();
      length = 0;
    }
  }
  std::array<double, 3> drops{};
  if (xw.size() < kMinSlipWindows) {  // too short a floor phase to tell: its other checks decide
    return drops;
  }
  // residual per equation with wheel `slipping` allowed to slip (-1: none)
  const auto residual_per_equation = [&](int slipping) {
    Eigen::Vector2d theta = theta_rigid;
    double energy = 0.0;
    for (int iteration = 0; iteration < 4; ++iteration) {
      Eigen::Matrix3d projection = Eigen::Matrix3d::Identity();
      if (slipping >= 0) {
        const Eigen::Vector3d column =
            (theta(0) * mass_part + theta(1) * yaw_part).col(slipping).normalized();
        projection -= column * column.transpose();
      }
      Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
      Eigen::Vector2d right = Eigen::Vector2d::Zero();
      for (std::size_t i = 0; i < xw.size(); ++i) {
        const Eigen::Matrix<double, 3, 2> px = projection * xw[i];
        normal += px.transpose() * px;
        right += px.transpose() * (projection * yw[i]);
      }
      theta = normal.ldlt().solve(right);
      energy = 0.0;
      for (std::size_t i = 0; i < xw.size(); ++i) {
        energy += (projection * (yw[i] - xw[i] * theta)).squaredNorm();
      }
    }
    const double equations = (slipping >= 0 ? 2.0 : 3.0) * static_cast<double>(xw.size()) - 2.0;
    return energy / equations;
  };
  const double rigid = residual_per_equation(-1);
  for (int w = 0; w < 3; ++w) {
    drops[static_cast<std::size_t>(w)] = rigid / residual_per_equation(w);
  }
  return drops;
}

void fit_floor(const std::vector<CaptureSample>& samples, const model::Parameters& base,
               const FitSettings& settings, Identification& out) {
  const double period = period_of(samples, "floor");
  check_excitation(samples, base, settings, "floor");
  const std::array<double, 3> offsets = quiet_offsets(samples, "floor");
  const double counts_per_rad = base.encoder_counts_per_wheel_rev() / (2.0 * kPi);
  const signals::Kernel kernel = signals::make_kernel(settings.floor_sigma_s / period);
  const double n1 = base.gear_ratio;
  const Eigen::Matrix3d t_robot = model::robot_twist_from_wheels_matrix<double>(base.geometry);
  Eigen::Matrix3d planar = Eigen::Matrix3d::Zero();
  planar(0, 0) = 1.0;
  planar(1, 1) = 1.0;
  Eigen::Matrix3d yaw = Eigen::Matrix3d::Zero();
  yaw(2, 2) = 1.0;
  const Eigen::Matrix3d mass_part = t_robot.transpose() * planar * t_robot;
  const Eigen::Matrix3d yaw_part = t_robot.transpose() * yaw * t_robot;

  std::array<WheelSignals, 3> sig;
  std::array<std::vector<int>, 3> sign;
  for (std::size_t w = 0; w < 3; ++w) {
    sig[w] = wheel_signals(samples, w, counts_per_rad, offsets[w], period);
    sign[w] = friction_sign(sig[w].raw_speed_rad_s, kernel.half_width, settings.min_speed_rad_s);
  }
  // Rotating-frame force per unit mass, from the lightly smoothed speeds; filtered below like the rest.
  std::vector<double> rot_x(samples.size());
  std::vector<double> rot_y(samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const Eigen::Vector3d speed(sig[0].raw_speed_rad_s[k], sig[1].raw_speed_rad_s[k],
                                sig[2].raw_speed_rad_s[k]);
    const Eigen::Vector3d twist = t_robot * speed;
    rot_x[k] = -twist(2) * twist(1);
    rot_y[k] = twist(2) * twist(0);
  }
  std::vector<std::array<double, 2>> x_rows;
  std::vector<double> y_rows;
  std::vector<FloorTick> ticks(samples.size());
  const std::vector<bool> seam = near_seams(samples, kernel.half_width);
  std::array<std::size_t, 3> turning{};
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto at = static_cast<double>(k);
    Eigen::Vector3d acceleration;
    Eigen::Vector3d speed;
    for (std::size_t w = 0; w < 3; ++w) {
      acceleration(static_cast<Eigen::Index>(w)) =
          signals::filter_at(sig[w].angle_rad, kernel, at, 2, period);
      speed(static_cast<Eigen::Index>(w)) = signals::filter_at(sig[w].angle_rad, kernel, at, 1, period);
    }
    const Eigen::Vector2d rot(signals::filter_at(rot_x, kernel, at, 0, period),
                              signals::filter_at(rot_y, kernel, at, 0, period));
    const Eigen::Vector3d per_mass =
        n1 * (mass_part * acceleration + t_robot.transpose().leftCols<2>() * rot);
    const Eigen::Vector3d per_yaw = n1 * (yaw_part * acceleration);
    ticks[k].x << per_mass, per_yaw;
    ticks[k].near_seam = seam[k];
    for (std::size_t w = 0; w < 3; ++w) {
      const auto i = static_cast<Eigen::Index>(w);
      const auto& motor = out.motors[w];
      // Where the friction's sign is unsure the slip check takes a ramp: its
      // error there is short against the check's windows.
      const double coulomb_sign = sign[w][k] != 0
                                      ? static_cast<double>(sign[w][k])
                                      : std::clamp(speed(i) / settings.min_speed_rad_s, -1.0, 1.0);
      ticks[k].y(i) = motor.speed_constant_v_s_per_rad.value *
                          signals::filter_at(sig[w].current_a, kernel, at + kCurrentShiftTicks, 0, period) -
                      motor.resultant_inertia_kg_m2.value * acceleration(i) -
                      motor.resultant_damping_nm_s_per_rad.value * speed(i) -
                      n1 * motor.coulomb_wheel_nm.value * coulomb_sign;
      if (sign[w][k] != 0) {
        ++turning[w];
        if (!seam[k]) {
          x_rows.push_back({per_mass(i), per_yaw(i)});
          y_rows.push_back(ticks[k].y(i));
        }
      }
    }
  }
  std::string stalled;
  for (std::size_t w = 0; w < 3 && stalled.empty(); ++w) {
    const double fraction = static_cast<double>(turning[w]) / static_cast<double>(samples.size());
    if (fraction < settings.min_turning_fraction) {
      stalled = "floor phase, wheel " + std::to_string(w + 1) + ": turned faster than " +
                format(settings.min_speed_rad_s) + " rad/s in only " + format(100.0 * fraction) +
                " % of the ticks although the motion needs it: the wheel stalled or its encoder is dead";
    }
  }
  if (x_rows.size() < kMinFloorRows) {
    throw Refusal(stalled.empty() ? "floor phase: the wheels hardly turned" : stalled);
  }
  Eigen::MatrixXd x(static_cast<Eigen::Index>(x_rows.size()), 2);
  Eigen::VectorXd y(static_cast<Eigen::Index>(y_rows.size()));
  for (std::size_t r = 0; r < x_rows.size(); ++r) {
    x(static_cast<Eigen::Index>(r), 0) = x_rows[r][0];
    x(static_cast<Eigen::Index>(r), 1) = x_rows[r][1];
    y(static_cast<Eigen::Index>(r)) = y_rows[r];
  }
  const LeastSquaresResult fit = least_squares(x, y);
  // Before the turning fractions: a motion without turns leaves a wheel idle
  // but is wrong for want of yaw, which is what the user must change.
  require_identifiable(fit, "floor body", settings);
  check_torque_shares(x, y, fit, settings);
  if (!stalled.empty()) {
    throw Refusal(stalled);
  }
  if (fit.theta(0) > 0.0 && fit.theta(1) > 0.0) {
    const std::array<double, 3> drop =
        slip_residual_drops(ticks, fit.theta, mass_part, yaw_part, period, settings);
    const auto w = static_cast<std::size_t>(std::max_element(drop.begin(), drop.end()) - drop.begin());
    if (drop[w] > settings.slip_residual_drop) {
      throw Refusal("floor phase, wheel " + std::to_string(w + 1) + ": the body's torque balance over " +
                    format(settings.slip_window_s) + " s windows closes " + format(drop[w]) +
                    " times better if this wheel spins against the floor (at most " +
                    format(std::max(drop[(w + 1) % 3], drop[(w + 2) % 3])) + " for another wheel, limit " +
                    format(settings.slip_residual_drop) +
                    "): the wheel slipped; clean the floor or the wheel's rollers, or lower the excitation");
    }
  }
  if (!(fit.theta(0) > 0.0) || !(fit.theta(1) > 0.0)) {
    throw Refusal("floor body: non-physical estimate (mass " + format(fit.theta(0)) + " kg, yaw inertia " +
                  format(fit.theta(1)) + " kg*m^2)");
  }
  out.body.mass_kg = {fit.theta(0), fit.standard_error(0)};
  out.body.yaw_inertia_kg_m2 = {fit.theta(1), fit.standard_error(1)};
  out.regressions.push_back({"floor body", x_rows.size(), fit.condition_number, fit.residual_rms});
}

}  // namespace

void require_identifiable(const LeastSquaresResult& fit, const std::string& name,
                          const FitSettings& settings) {
  if (!(fit.condition_number <= settings.max_condition_number)) {
    throw Refusal(name + ": not identifiable from this capture: the regressor's condition number is " +
                  format(fit.condition_number) + " (limit " + format(settings.max_condition_number) +
                  "); excite more (other speeds and accelerations)");
  }
  // A regressor column that is only noise is not collinear with the others
  // (the normalised condition number stays small) but leaves its estimate
  // undetermined: its standard error says so.
  for (Eigen::Index k = 0; k < fit.theta.size(); ++k) {
    const double relative = fit.standard_error(k) / std::fabs(fit.theta(k));
    if (!(relative <= settings.max_relative_standard_error)) {
      throw Refusal(name + ": not identifiable from this capture: estimate " + std::to_string(k + 1) +
                    " of " + std::to_string(fit.theta.size()) + " has a standard error of " +
                    format(100.0 * relative) + " % (condition number " + format(fit.condition_number) +
                    "); excite more (other speeds, accelerations and turns)");
    }
  }
}

std::array<double, 3> quiet_offsets(const std::vector<CaptureSample>& samples, const char* phase) {
  std::array<double, 3> sum{};
  std::size_t quiet = 0;
  for (const auto& s : samples) {
    if (s.voltage_v[0] != 0.0 || s.voltage_v[1] != 0.0 || s.voltage_v[2] != 0.0) {
      break;
    }
    for (std::size_t w = 0; w < 3; ++w) {
      sum[w] += s.current_a[w];
    }
    ++quiet;
  }
  if (quiet < kQuietTicks) {
    throw Refusal(std::string(phase) + " phase: starts with " + std::to_string(quiet) +
                  " ticks at 0 V, at least " + std::to_string(kQuietTicks) +
                  " needed to measure the current-sense offsets");
  }
  for (auto& s : sum) {
    s /= static_cast<double>(quiet);
  }
  return sum;
}

namespace {

// The model the estimates make; whatever was not fitted (electrical_only) is the base file's.
void make_model(const model::Parameters& base, Identification& out) {
  model::Parameters p = base;
  for (std::size_t w = 0; w < 3; ++w) {
    const auto& m = out.motors[w];
    p.motors[w].resistance_ohm = m.resistance_ohm.value;
    p.motors[w].inductance_h = m.inductance_h.value;
    p.motors[w].speed_constant_v_s_per_rad = m.speed_constant_v_s_per_rad.value;
    p.motors[w].torque_constant_nm_per_a = m.speed_constant_v_s_per_rad.value;
    if (!out.electrical_only) {
      p.motors[w].resultant_inertia_kg_m2 = m.resultant_inertia_kg_m2.value;
      p.motors[w].resultant_damping_nm_s_per_rad = m.resultant_damping_nm_s_per_rad.value;
      out.model.coulomb_wheel_nm[w] = m.coulomb_wheel_nm.value;
    }
  }
  if (!out.electrical_only) {
    p.body.mass_kg = out.body.mass_kg.value;
    // The model's body is a cylinder (eq. 22): its radius carries the yaw inertia.
    p.body.radius_m = std::sqrt(2.0 * out.body.yaw_inertia_kg_m2.value / out.body.mass_kg.value);
  }
  out.model.parameters = p;
}

}  // namespace

Identification identify(const Capture& capture, const model::Parameters& base, const FitSettings& settings) {
  for (Phase phase : {Phase::electrical, Phase::blocks, Phase::floor}) {
    if (!capture.has_phase(phase)) {
      throw Refusal(std::string("the capture has no ") + phase_name(phase) +
                    " phase: record the whole procedure (electrical, blocks, floor), or fit its "
                    "electrical phase alone (kiwi-ident fit --electrical-only)");
    }
  }
  Identification out;
  fit_electrical(capture.phase(Phase::electrical), base, settings, out);
  fit_blocks(capture.phase(Phase::blocks), base, settings, out);
  fit_floor(capture.phase(Phase::floor), base, settings, out);
  make_model(base, out);
  return out;
}

Identification identify_mechanics(const Capture& capture, const model::Parameters& base,
                                  const ElectricalConstants& electrical, const FitSettings& settings) {
  for (Phase phase : {Phase::blocks, Phase::floor}) {
    if (!capture.has_phase(phase)) {
      throw Refusal(std::string("the capture has no ") + phase_name(phase) +
                    " phase: with the electrical constants from a file, record the blocks and floor "
                    "phases (kiwidrive identify --electrical-from)");
    }
  }
  Identification out;
  out.electrical_source = electrical.source;
  for (std::size_t w = 0; w < 3; ++w) {
    out.motors[w].resistance_ohm = electrical.motors[w].resistance_ohm;
    out.motors[w].inductance_h = electrical.motors[w].inductance_h;
    out.motors[w].speed_constant_v_s_per_rad = electrical.motors[w].speed_constant_v_s_per_rad;
  }
  fit_blocks(capture.phase(Phase::blocks), base, settings, out);
  fit_floor(capture.phase(Phase::floor), base, settings, out);
  make_model(base, out);
  return out;
}

Identification identify_electrical(const Capture& capture, const model::Parameters& base,
                                   const FitSettings& settings) {
  if (!capture.has_phase(Phase::electrical)) {
    throw Refusal("the capture has no electrical phase: record it with the wheels lifted");
  }
  Identification out;
  out.electrical_only = true;
  fit_electrical(capture.phase(Phase::electrical), base, settings, out);
  for (std::size_t w = 0; w < 3; ++w) {
    out.motors[w].resultant_inertia_kg_m2 = {base.motors[w].resultant_inertia_kg_m2, 0.0};
    out.motors[w].resultant_damping_nm_s_per_rad = {base.motors[w].resultant_damping_nm_s_per_rad, 0.0};
  }
  out.body.mass_kg = {base.body.mass_kg, 0.0};
  out.body.yaw_inertia_kg_m2 = {base.body.yaw_inertia_kg_m2(), 0.0};
  make_model(base, out);
  return out;
}

}  // namespace kiwi::ident
