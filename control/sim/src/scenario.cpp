// GCC 12 reports Eigen's unaligned 4-float packet loads on 3-float vectors
// (DriveController<float>) as out of bounds at -O3; a known false positive.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Warray-bounds"
#include "kiwi/control/scenario.hpp"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <sstream>

#include "kiwi/control/current_offset.hpp"
#include "kiwi/control/fixed_point_design.hpp"
#include "kiwi/control/h_bridge.hpp"
#include "kiwi/model/constants.hpp"
#include "kiwi/model/kinematics.hpp"
#pragma GCC diagnostic pop

namespace kiwi::control {

namespace {

PlantEffects measured_hardware() {
  PlantEffects e;
  e.encoder_quantisation = true;
  e.pwm_quantisation = true;
  e.current_noise = true;
  return e;
}

double weighted_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double cosine = a.dot(b) / (a.norm() * b.norm());
  return std::acos(std::fmax(-1.0, std::fmin(1.0, cosine))) * 180.0 / model::kPi;
}

// One loop drives every controller: each sees the signals in its own scalar
// (the fixed-point one through its run-time adapter, in double).
using FixedPointController = FixedPointAdapter<double>;

template <typename C>
typename C::Input make_input(const Eigen::Vector3d& increment, const Eigen::Vector3d& current, bool valid,
                             double bus) {
  using S = typename C::Vector::Scalar;
  return {increment.cast<S>(), current.cast<S>(), valid, static_cast<S>(bus)};
}
template <typename C>
Eigen::Vector3d reference_twist(const C& c) {
  return c.reference().twist().template cast<double>();
}
Eigen::Vector3d reference_twist(const FixedPointController& c) {
  const auto& w = c.core().weighted_twist_reference();
  const int bits = c.format().twist_bits;
  const double l = from_fixed(c.core().gains().weighted_from_rad_s.apply(1 << bits), bits);
  return {from_fixed(w[0], bits), from_fixed(w[1], bits), from_fixed(w[2], bits) / l};
}
template <typename C>
Eigen::Vector3d integrator_of(const C& c) {
  if constexpr (requires { c.integrator_rad(); }) {
    return c.integrator_rad().template cast<double>();
  } else {
    return Eigen::Vector3d::Zero();
  }
}
Eigen::Vector3d integrator_of(const FixedPointController& c) {
  return fixed::from_q<double>(c.core().integrator(), c.format().integrator_bits);
}

template <typename Controller>
Metrics run_loop(Controller& controller, const model::Parameters& p, const Scenario& sc,
                 const RunOptions& opt) {
  const double ts = 1.0 / opt.rate_hz;
  PlantSimulator<double> plant(p, ts, sc.effects);
  CurrentOffsetEstimator<double> current_offset;
  if (sc.calibrate_current_offset && sc.currents_valid) {
    // At rest with the bridges open no current flows: the readings are offset and noise.
    set_bridges(plant, Eigen::Vector3d(Eigen::Vector3d::Zero()), {true, true, true});
    for (std::uint32_t k = 0; k < CurrentOffsetEstimator<double>::kSamplesPerEstimate; ++k) {
      plant.advance();
      for (std::size_t w = 0; w < 3; ++w) {
        current_offset.add_currentless_sample(w, plant.measured_currents_a()(static_cast<Eigen::Index>(w)));
      }
    }
    plant.take_angle_increment_rad();
  }
  controller.reset();
  controller.set_twist_command(sc.twist.cast<typename Controller::Vector::Scalar>());

  const double l = p.geometry.pitch_radius_m;
  const Eigen::Vector3d weight(1.0, 1.0, l);
  const Eigen::Vector3d cmd_w = sc.twist.cwiseProduct(weight);
  const Eigen::Vector2d cmd_v = sc.twist.head<2>();
  const auto ticks = static_cast<long>(std::llround(sc.t_end_s / ts));
  const long rms_ticks = std::min(ticks, static_cast<long>(std::llround(0.5 / ts)));
  const long steady_from = ticks - ticks / 10;
  const auto window = static_cast<long>(std::llround(sc.estimate_window_s / ts));
  Metrics m;
  Eigen::Vector3d sq_error = Eigen::Vector3d::Zero();
  Eigen::Vector3d steady_sum = Eigen::Vector3d::Zero();
  double twist_sq = 0.0;
  double est_start_sq = 0.0;
  double est_end_sq = 0.0;
  long est_start_n = 0;
  long est_end_n = 0;
  Eigen::Vector3d t10 = Eigen::Vector3d::Constant(-1.0);
  double t10_twist = -1.0;
  double max_projection = 0.0;
  double settled_at = -1.0;
  double standstill_peak = 0.0;
  Eigen::Vector3d standstill_low = Eigen::Vector3d::Zero();
  Eigen::Vector3d standstill_high = Eigen::Vector3d::Zero();
  const double counts_per_rad = p.encoder_counts_per_wheel_rev() / (2.0 * model::kPi);

  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  for (long k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * ts;
    if (sc.effects.disturbance) {
      plant.set_disturbance_torque(
          t >= sc.disturbance_on_s && t < sc.disturbance_off_s ? sc.disturbance_nm : Eigen::Vector3d::Zero());
    }
    const Eigen::Vector3d increment = plant.take_angle_increment_rad();
    Eigen::Vector3d current_a = plant.measured_currents_a();
    current_offset.correct(current_a);
    const auto in = make_input<Controller>(increment, current_a, sc.currents_valid, plant.bus_voltage_v());
    const auto out = controller.step(in);
    const Eigen::Vector3d voltage = out.voltage_v.template cast<double>();
    const Eigen::Vector3d speed_estimate = out.estimated_wheel_speed_rad_s.template cast<double>();
    // Speed estimate error against the true speed at the same instant.
    const Eigen::Vector3d estimate_error = speed_estimate - plant.wheel_speed_rad_s();
    const double start_at = sc.estimate_after_settling ? (settled_at < 0.0 ? 1e300 : settled_at + 1.0) : 0.5;
    if (t >= start_at && est_start_n < window) {
      if (est_start_n == 0) {
        m.speed_estimate_start_s = t;
      }
      est_start_sq += estimate_error.squaredNorm() / 3.0;
      ++est_start_n;
    }
    if (k >= ticks - window) {
      est_end_sq += estimate_error.squaredNorm() / 3.0;
      ++est_end_n;
    }
    set_bridges(plant, Eigen::Vector3d(voltage / plant.bus_voltage_v()), {false, false, false});
    plant.advance();

    const Eigen::Vector3d twist = plant.body_twist();
    if (settled_at < 0.0 && (twist - sc.twist).cwiseProduct(weight).norm() <= 0.01 * cmd_w.norm()) {
      settled_at = static_cast<double>(k + 1) * ts;
    }
    const Eigen::Vector3d ref = sc.shaping ? reference_twist(controller) : sc.twist;
    const Eigen::Vector3d error = twist - sc.twist;
    const double t_after = static_cast<double>(k + 1) * ts;
    if (k < rms_ticks) {
      sq_error += error.cwiseAbs2();
    }
    twist_sq += (twist - ref).cwiseProduct(weight).squaredNorm();
    if (k >= steady_from) {
      steady_sum += error;
    }
    for (int c = 0; c < 3; ++c) {
      if (sc.twist(c) == 0.0) {
        m.peak_unwanted = std::max(m.peak_unwanted, std::fabs(twist(c)));
        continue;
      }
      const double fraction = twist(c) / sc.twist(c);
      if (t10(c) < 0.0 && fraction >= 0.1) {
        t10(c) = t_after;
      }
      if (m.rise_time_s(c) < 0.0 && fraction >= 0.9) {
        m.rise_time_s(c) = t_after - t10(c);
      }
    }
    const Eigen::Vector3d twist_w = twist.cwiseProduct(weight);
    if (cmd_w.norm() > 0.0) {
      const double projection = twist_w.dot(cmd_w) / cmd_w.squaredNorm();
      max_projection = std::max(max_projection, projection);
      if (t10_twist < 0.0 && projection >= 0.1) {
        t10_twist = t_after;
      }
      if (m.rise_time_twist_s < 0.0 && projection >= 0.9) {
        m.rise_time_twist_s = t_after - t10_twist;
      }
      if (twist_w.norm() > 0.1 * cmd_w.norm()) {
        m.twist_direction_error_deg =
            std::max(m.twist_direction_error_deg, weighted_angle_deg(twist_w, cmd_w));
      }
    }
    if (cmd_v.norm() > 0.0 && twist.head<2>().norm() > 0.1 * cmd_v.norm()) {
      const Eigen::Vector3d a(twist(0), twist(1), 0.0);
      const Eigen::Vector3d b(cmd_v(0), cmd_v(1), 0.0);
      m.direction_error_deg = std::max(m.direction_error_deg, weighted_angle_deg(a, b));
    }
    m.peak_current_a = std::max(m.peak_current_a, plant.current_a().cwiseAbs().maxCoeff());
    m.energy_j += plant.applied_voltage_v().dot(plant.current_a()) * ts;
    m.max_integrator_rad = std::max(m.max_integrator_rad, integrator_of(controller).cwiseAbs().maxCoeff());
    if (cmd_w.norm() == 0.0 && k >= ticks / 2) {
      // Limit cycle: peak-to-peak wheel excursion over the second half, in encoder counts.
      const Eigen::Vector3d counts = plant.wheel_angle_rad() * counts_per_rad;
      if (k == ticks / 2) {
        standstill_low = counts;
        standstill_high = counts;
      }
      standstill_low = standstill_low.cwiseMin(counts);
      standstill_high = standstill_high.cwiseMax(counts);
      standstill_peak = (standstill_high - standstill_low).maxCoeff();
    }
    if (opt.trace && k % opt.trace_every == 0) {
      opt.trace(TraceRow{t_after, ref, twist, voltage, plant.current_a(), plant.wheel_speed_rad_s(),
                         speed_estimate});
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // CPU time of this (single-threaded) process: the speed on one core, not
  // how long the neighbours on a shared machine kept it waiting.
  const double cpu_seconds = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  m.ticks = ticks;
  m.ticks_per_second = static_cast<double>(ticks) / std::fmax(cpu_seconds, 1e-9);
  m.ticks_per_wall_second = static_cast<double>(ticks) / seconds;
  m.rms_error = (sq_error / static_cast<double>(std::max(1L, rms_ticks))).cwiseSqrt();
  m.steady_state_error = steady_sum / static_cast<double>(std::max(1L, ticks - steady_from));
  m.overshoot_pct = std::max(0.0, (max_projection - 1.0) * 100.0);
  m.rms_twist_error = std::sqrt(twist_sq / static_cast<double>(std::max(1L, ticks)));
  m.speed_estimate_rms_start = std::sqrt(est_start_sq / static_cast<double>(std::max(1L, est_start_n)));
  m.speed_estimate_rms_end = std::sqrt(est_end_sq / static_cast<double>(std::max(1L, est_end_n)));
  m.standstill_count_peak = standstill_peak;
  return m;
}

}  // namespace

std::vector<std::string> named_scenarios() {
  return {"step-combined", "step-saturating", "mismatch",  "rotating-frame",
          "disturbance",   "long-run",        "standstill"};
}

bool make_named_scenario(const std::string& name, const model::Parameters& p, Scenario& sc) {
  sc = Scenario{};
  sc.name = name;
  sc.effects = measured_hardware();
  if (name == "step-combined") {
    sc.twist = Eigen::Vector3d(0.5, 0.0, 2.0);
  } else if (name == "step-saturating") {
    sc.twist = Eigen::Vector3d(1.5, 0.0, 6.0);
    sc.t_end_s = 2.5;
  } else if (name == "mismatch") {
    sc.twist = Eigen::Vector3d(0.5, 0.0, 2.0);
    sc.t_end_s = 3.0;
    sc.effects.parameter_spread = true;
    sc.effects.resistance_factor = {1.1, 1.0, 0.9};
    sc.effects.torque_constant_factor = {1.1, 1.0, 0.9};
  } else if (name == "rotating-frame") {
    sc.twist = Eigen::Vector3d(0.5, 0.0, 2.0);
    sc.t_end_s = 2.0;
    sc.effects.rotating_frame = true;
  } else if (name == "disturbance") {
    sc.twist = Eigen::Vector3d(0.5, 0.0, 2.0);
    sc.t_end_s = 3.0;
    sc.effects.friction = true;
    sc.effects.disturbance = true;
    sc.disturbance_nm = Eigen::Vector3d(1.0, 0.0, 0.0);  // a push on wheel 1
    sc.disturbance_on_s = 1.5;
    sc.disturbance_off_s = 2.0;
  } else if (name == "long-run") {
    // Top speed along ξ: the fastest wheel where back-EMF plus the resistive
    // drop of the friction current (Coulomb + viscous) take 90 % of the bus,
    // the rest left for bus sag and regulation (or the wheel-speed limit). At
    // 80 % of the no-load speed the friction current alone ran the voltage
    // into its limit: the robot never reached the command, the integrators froze.
    sc.t_end_s = 3600.0;
    sc.shaping = true;
    sc.effects.rotating_frame = true;
    sc.effects.friction = true;
    sc.effects.bus_sag = true;
    sc.effects.current_offset = true;
    sc.estimate_after_settling = true;
    sc.estimate_window_s = 2.0;  // the error is mostly a steady bias; a longer window averages the noise
    const Eigen::Matrix3d j_inv = model::wheel_speeds_from_twist_matrix<double>(p.geometry);
    const auto& motor = p.motors[0];
    const double back_emf = motor.speed_constant_v_s_per_rad / p.gear_ratio;
    const double ohm_per_wheel_nm = motor.resistance_ohm * p.gear_ratio / motor.torque_constant_nm_per_a;
    const double top_wheel =
        std::min(p.electronics.wheel_speed_limit_rad_s,
                 (0.9 * p.electronics.bus_voltage_v - ohm_per_wheel_nm * sc.effects.coulomb_torque_nm) /
                     (back_emf + ohm_per_wheel_nm * sc.effects.viscous_torque_nm_s_per_rad));
    sc.twist = Eigen::Vector3d(top_wheel / j_inv.col(0).cwiseAbs().maxCoeff(), 0.0, 0.0);
  } else if (name == "standstill") {
    sc.twist.setZero();
    sc.t_end_s = 2.0;
    sc.effects.friction = true;
    sc.effects.current_offset = true;
  } else {
    return false;
  }
  // Compensate the rotating-frame term exactly when the plant has it (a real
  // robot always does; the linear plant of the other scenarios does not).
  sc.rotating_frame_feedforward = sc.effects.rotating_frame;
  return true;
}

Metrics run_scenario(const model::Parameters& p, const ControllerGains<double>& gains,
                     const Scenario& scenario, const RunOptions& options) {
  auto g = gains;
  if (!scenario.shaping) {
    g.mimo.twist_accel_limit = 1e9;
    g.mimo.twist_jerk_limit = 1e12;
    g.pi.twist_accel_limit = 1e9;
    g.pi.twist_jerk_limit = 1e12;
  }
  auto configure = [&](auto& c) {
    if constexpr (requires { c.set_saturation_mode(scenario.saturation); }) {
      c.set_saturation_mode(scenario.saturation);
      c.set_rotating_frame_feedforward(scenario.rotating_frame_feedforward);
    }
  };
  if (options.controller == ControllerKind::pi) {
    if (options.scalar == ScalarKind::single_precision) {
      PerWheelPiController<float> c(cast_gains<float>(g).pi);
      return run_loop(c, p, scenario, options);
    }
    PerWheelPiController<double> c(g.pi);
    return run_loop(c, p, scenario, options);
  }
  switch (options.scalar) {
    case ScalarKind::single_precision: {
      DriveController<float> c(cast_gains<float>(g).mimo);
      configure(c);
      return run_loop(c, p, scenario, options);
    }
    case ScalarKind::fixed_point: {
      FixedPointController c(make_fixed_gains(g.mimo, p));
      configure(c.core());
      return run_loop(c, p, scenario, options);
    }
    case ScalarKind::double_precision:
      break;
  }
  DriveController<double> c(g.mimo);
  configure(c);
  return run_loop(c, p, scenario, options);
}

std::string metrics_json(const Metrics& m, const std::string& scenario, const std::string& controller) {
  std::ostringstream s;
  s.precision(6);
  auto vec = [&s](const Eigen::Vector3d& v) { s << "[" << v(0) << ", " << v(1) << ", " << v(2) << "]"; };
  s << "{\n  \"scenario\": \"" << scenario << "\",\n  \"controller\": \"" << controller << "\",\n";
  s << "  \"rise_time_s\": ";
  vec(m.rise_time_s);
  s << ",\n  \"rise_time_twist_s\": " << m.rise_time_twist_s;
  s << ",\n  \"overshoot_pct\": " << m.overshoot_pct << ",\n  \"rms_error\": ";
  vec(m.rms_error);
  s << ",\n  \"steady_state_error\": ";
  vec(m.steady_state_error);
  s << ",\n  \"peak_unwanted\": " << m.peak_unwanted
    << ",\n  \"direction_error_deg\": " << m.direction_error_deg
    << ",\n  \"twist_direction_error_deg\": " << m.twist_direction_error_deg
    << ",\n  \"peak_current_a\": " << m.peak_current_a << ",\n  \"energy_j\": " << m.energy_j
    << ",\n  \"rms_twist_error\": " << m.rms_twist_error
    << ",\n  \"speed_estimate_rms_start_rad_s\": " << m.speed_estimate_rms_start
    << ",\n  \"speed_estimate_start_s\": " << m.speed_estimate_start_s
    << ",\n  \"speed_estimate_rms_end_rad_s\": " << m.speed_estimate_rms_end
    << ",\n  \"max_integrator_rad\": " << m.max_integrator_rad
    << ",\n  \"standstill_count_peak\": " << m.standstill_count_peak << ",\n  \"ticks\": " << m.ticks
    << ",\n  \"ticks_per_second\": " << m.ticks_per_second
    << ",\n  \"ticks_per_wall_second\": " << m.ticks_per_wall_second << "\n}\n";
  return s.str();
}

}  // namespace kiwi::control
