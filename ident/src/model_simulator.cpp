#include "kiwi/ident/model_simulator.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "kiwi/ident/capture.hpp"
#include "kiwi/model/drivetrain.hpp"
#include "kiwi/model/kinematics.hpp"

namespace kiwi::ident {

namespace {
// Width of the smoothed sign of the Coulomb term: the wheel at rest is held,
// not chattering, and RK4 stays stable.
constexpr double kFrictionSmoothingRadS = 0.05;
}  // namespace

Prediction predict(const IdentifiedModel& model, const std::vector<std::array<double, 3>>& voltage_v,
                   double period_s, bool bodyless) {
  model::Parameters p = model.parameters;
  if (bodyless) {
    p.body.mass_kg = 0.0;
  }
  const Eigen::Matrix3d inertia_inv = model::drive_inertia_matrix(p).inverse();
  const Eigen::Matrix3d t_robot = model::robot_twist_from_wheels_matrix<double>(p.geometry);
  const double n1 = p.gear_ratio;
  Eigen::Vector3d r, l_inv, k_t, back_emf, damping, coulomb;
  double shortest_tau = 1e9;
  for (int w = 0; w < 3; ++w) {
    const auto& m = p.motors[static_cast<std::size_t>(w)];
    r(w) = m.resistance_ohm;
    l_inv(w) = 1.0 / m.inductance_h;
    k_t(w) = m.torque_constant_nm_per_a;
    back_emf(w) = m.speed_constant_v_s_per_rad / n1;
    damping(w) = m.resultant_damping_nm_s_per_rad;
    coulomb(w) = model.coulomb_wheel_nm[static_cast<std::size_t>(w)];
    shortest_tau = std::fmin(shortest_tau, m.inductance_h / m.resistance_ohm);
  }
  const int substeps = std::max(1, static_cast<int>(std::ceil(period_s / (shortest_tau / 6.0))));
  const double h = period_s / substeps;
  const double mass = p.body.mass_kg;
  Eigen::Vector3d u;
  const auto derivative = [&](const Eigen::Vector3d& w, const Eigen::Vector3d& i, Eigen::Vector3d& dw,
                              Eigen::Vector3d& di) {
    di = (u - r.cwiseProduct(i) - back_emf.cwiseProduct(w)).cwiseProduct(l_inv);
    const Eigen::Vector3d twist = t_robot * w;
    const Eigen::Vector2d force(-mass * twist(2) * twist(1), mass * twist(2) * twist(0));
    Eigen::Vector3d load = t_robot.transpose().leftCols<2>() * force;
    for (int k = 0; k < 3; ++k) {
      load(k) += coulomb(k) * w(k) / (std::fabs(w(k)) + kFrictionSmoothingRadS);
    }
    dw = inertia_inv * (k_t.cwiseProduct(i) - damping.cwiseProduct(w) - n1 * load);
  };
  Prediction out;
  out.current_a.reserve(voltage_v.size());
  out.mean_speed_rad_s.reserve(voltage_v.size());
  Eigen::Vector3d speed = Eigen::Vector3d::Zero();
  Eigen::Vector3d current = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_speed = Eigen::Vector3d::Zero();
  Eigen::Vector3d recorded_current = Eigen::Vector3d::Zero();
  const bool decimated = is_decimated(period_s);
  for (const auto& applied : voltage_v) {
    const Eigen::Vector3d sample = decimated ? recorded_current : current;
    out.current_a.push_back({sample(0), sample(1), sample(2)});
    recorded_current.setZero();
    out.mean_speed_rad_s.push_back({mean_speed(0), mean_speed(1), mean_speed(2)});
    u = Eigen::Vector3d(applied[0], applied[1], applied[2]);
    Eigen::Vector3d angle = Eigen::Vector3d::Zero();
    for (int s = 0; s < substeps; ++s) {
      Eigen::Vector3d k1w, k1i, k2w, k2i, k3w, k3i, k4w, k4i;
      derivative(speed, current, k1w, k1i);
      derivative(speed + 0.5 * h * k1w, current + 0.5 * h * k1i, k2w, k2i);
      derivative(speed + 0.5 * h * k2w, current + 0.5 * h * k2i, k3w, k3i);
      derivative(speed + h * k3w, current + h * k3i, k4w, k4i);
      angle += h / 6.0 * (6.0 * speed + h * (k1w + k2w + k3w));
      speed += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
      current += h / 6.0 * (k1i + 2.0 * k2i + 2.0 * k3i + k4i);
      recorded_current += current / substeps;
    }
    mean_speed = angle / period_s;
  }
  return out;
}

}  // namespace kiwi::ident
