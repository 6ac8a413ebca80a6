// The application with a real controller driving the simulated drivetrain
// (kiwi::control::PlantSimulator) through the fake HAL, shared by the
// closed-loop and the fault-injection tests. The robot is the Ethon with
// realistic drive blocks (model/params/ethon-realistic.csv): with the paper's
// printed Θ_Σ and B_Σ it barely moves at 24 V.
//
// Faults are injected at the boundaries the firmware sees (SimulatedRobot::
// Injection): encoder counters, current sense, the supply, the motor leads.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "app_test_support.hpp"
#include "kiwi/control/design.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/h_bridge.hpp"
#include "kiwi/control/per_wheel_pi.hpp"
#include "kiwi/control/plant_simulator.hpp"
#include "kiwi/model/kinematics.hpp"
#include "kiwi/model/parameter_file.hpp"

namespace kiwi::test {

constexpr double kTickS = 0.001;

inline const model::Parameters& robot() {
  static const auto parameters = model::load_parameters(KIWI_PARAMS_DIR "/ethon-realistic.csv");
  return parameters;
}

// Designed once per test program: the design is the slow part.
inline const control::ControllerGains<float>& float_gains() {
  static const auto gains = control::cast_gains<float>(control::design_controller_gains(robot(), kTickS));
  return gains;
}

// The application's configuration for this robot, with the motor constants
// its plausibility checks use.
inline firmware::AppConfig robot_config() {
  return firmware::app_config_from(robot(), {1000, 1, 0});
}

struct Pose2d {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
};

// The fake board's sensors follow the plant; its PWM drives the plant.
template <typename Controller>
class SimulatedRobot {
 public:
  // What is broken, at the boundary where the firmware meets the hardware.
  struct Injection {
    std::array<bool, 3> encoder_frozen{};                 // counter stops (cable off): counts hold
    std::array<std::int32_t, 3> encoder_offset_counts{};  // added to the counter (glitches: steps of it)
    std::array<bool, 3> motor_open{};                     // no current path: a lead is off
    std::array<bool, 3> motor_reversed{};      // leads swapped: bridge voltage and sensed current reversed
    std::array<bool, 3> encoder_reversed{};    // A and B swapped: the counter runs backwards
    std::array<double, 3> current_offset_a{};  // added to the measured current
    double supply_v = 0.0;                     // > 0: the supply sags to this voltage
    // A brake on the wheel (needs PlantEffects::disturbance): torque -c*w at the
    // wheel, never driving it; a large c locks the wheel.
    std::array<double, 3> wheel_brake_nm_s_per_rad{};
  };

  explicit SimulatedRobot(const control::PlantEffects& effects = {}) : SimulatedRobot(robot(), effects) {}
  // A robot other than the drive's parameter file says (the drive keeps robot_config()).
  SimulatedRobot(const model::Parameters& plant_parameters, const control::PlantEffects& effects)
      : plant(plant_parameters, kTickS, effects), h(robot_config()) {
    sync_sensors();
  }

  // One control period: the drive ticks on the sensors, the plant moves under the duties.
  void step(int ticks = 1) {
    for (int i = 0; i < ticks; ++i) {
      sync_sensors();  // so an injection shows in this very tick
      h.app().on_tick();
      h.app().poll_can();
      h.app().run_background();
      ++ticks_;
      record_heartbeats();
      actuate();
      const Eigen::Map<const Eigen::Vector3d> brake(inject.wheel_brake_nm_s_per_rad.data());
      plant.set_disturbance_torque(-brake.cwiseProduct(plant.wheel_speed_rad_s()));
      const Eigen::Vector3d twist_before = plant.body_twist();
      plant.advance();
      integrate_true_pose(twist_before);
    }
  }

  // Steps while sending the twist every 20 ms (when the commander is connected).
  void drive(float xi_dot, float eta_dot, float omega, double seconds) {
    const int ticks = static_cast<int>(std::lround(seconds / kTickS));
    for (int i = 0; i < ticks; ++i) {
      if (i % 20 == 0 && commander_connected) {
        h.twist(xi_dot, eta_dot, omega);
      }
      step();
    }
  }

  // Steps (commanding like drive()) until `bit` is latched; the number of
  // ticks that took, or max_ticks + 1 when it never came.
  int ticks_until_fault(std::uint16_t bit, int max_ticks, float xi_dot = 0.0F, float eta_dot = 0.0F,
                        float omega = 0.0F) {
    for (int i = 1; i <= max_ticks; ++i) {
      if (i % 20 == 0 && commander_connected) {
        h.twist(xi_dot, eta_dot, omega);
      }
      step();
      if ((h.app().faults() & bit) != 0) {
        return i;
      }
    }
    return max_ticks + 1;
  }

  // Tick number of the first heartbeat that carried `bit`, or -1.
  [[nodiscard]] long first_heartbeat_with(std::uint16_t bit) const {
    for (const auto& beat : heartbeats_) {
      if ((beat.message.fault_bits & bit) != 0) {
        return beat.tick;
      }
    }
    return -1;
  }
  [[nodiscard]] bool last_heartbeat(protocol::Heartbeat& message) const {
    if (heartbeats_.empty()) {
      return false;
    }
    message = heartbeats_.back().message;
    return true;
  }

  // Drops what the fake CAN and this recorder kept (long runs).
  void forget_sent_frames() {
    h.fake.can.sent().clear();
    scanned_frames_ = 0;
    heartbeats_.clear();
  }

  [[nodiscard]] Eigen::Vector3d twist() const { return plant.body_twist(); }
  [[nodiscard]] const Pose2d& true_pose() const { return true_pose_; }
  [[nodiscard]] long ticks() const { return ticks_; }

  control::PlantSimulator<double> plant;
  AppHarness<Controller> h;
  Injection inject;
  bool commander_connected = true;

 private:
  struct StampedHeartbeat {
    long tick = 0;
    protocol::Heartbeat message{};
  };

  void record_heartbeats() {
    const auto& sent = h.fake.can.sent();
    if (scanned_frames_ > sent.size()) {
      scanned_frames_ = 0;  // a test cleared the record
    }
    for (; scanned_frames_ < sent.size(); ++scanned_frames_) {
      protocol::Heartbeat message;
      if (sent[scanned_frames_].id == protocol::Heartbeat::kBaseId + h.app().node_id() &&
          protocol::decode(sent[scanned_frames_], message) == protocol::DecodeStatus::ok) {
        heartbeats_.push_back({ticks_, message});
      }
    }
  }

  // The bridges for the next period, with what the injection breaks.
  void actuate() {
    const auto& duty = h.fake.pwm.duty();
    const hal::BridgeMode mode = h.fake.pwm.mode();
    // A sagging supply scales what every duty yields (the plant applies duty x its bus voltage).
    const double supply_scale = inject.supply_v > 0.0 ? inject.supply_v / plant.bus_voltage_v() : 1.0;
    Eigen::Vector3d duty_eff = Eigen::Vector3d::Zero();
    std::array<bool, 3> open{};
    for (std::size_t w = 0; w < 3; ++w) {
      if (mode == hal::BridgeMode::drive) {
        duty_eff(static_cast<Eigen::Index>(w)) =
            static_cast<double>(duty[w]) * supply_scale * (inject.motor_reversed[w] ? -1.0 : 1.0);
      }
      open[w] = mode == hal::BridgeMode::coast || inject.motor_open[w];  // an open lead: no current path
    }
    control::set_bridges(plant, duty_eff, open);
  }

  void integrate_true_pose(const Eigen::Vector3d& twist_before) {
    // Trapezoidal twist, rotated at the mid-period heading (as kiwi-plant does).
    const Eigen::Vector3d twist = 0.5 * (twist_before + plant.body_twist());
    const double mid_heading = true_pose_.heading_rad + 0.5 * twist(2) * kTickS;
    const double c = std::cos(mid_heading);
    const double s = std::sin(mid_heading);
    true_pose_.x_m += (c * twist(0) - s * twist(1)) * kTickS;
    true_pose_.y_m += (s * twist(0) + c * twist(1)) * kTickS;
    true_pose_.heading_rad += twist(2) * kTickS;
  }

  void sync_sensors() {
    const std::array<std::uint16_t, 3> counts = plant.encoder_counts();
    auto& reported = h.fake.encoders.counts_ref();
    for (std::size_t w = 0; w < 3; ++w) {
      if (inject.encoder_frozen[w]) {
        // A counter that missed counts resumes from where it stopped once reconnected.
        inject.encoder_offset_counts[w] = static_cast<std::int16_t>(reported[w] - counts[w]);
      } else {
        reported[w] = static_cast<std::uint16_t>(counts[w] +
                                                 static_cast<std::uint32_t>(inject.encoder_offset_counts[w]));
        if (inject.encoder_reversed[w]) {
          reported[w] = static_cast<std::uint16_t>(0U - reported[w]);
        }
      }
    }
    const Eigen::Vector3d current = plant.measured_currents_a();
    for (std::size_t w = 0; w < 3; ++w) {
      h.fake.analog.sample().motor_current_a[w] =
          static_cast<float>((inject.motor_reversed[w] ? -1.0 : 1.0) * current(static_cast<Eigen::Index>(w)) +
                             inject.current_offset_a[w]);
    }
    h.fake.analog.sample().bus_voltage_v =
        static_cast<float>(inject.supply_v > 0.0 ? inject.supply_v : plant.bus_voltage_v());
  }

  Pose2d true_pose_;
  long ticks_ = 0;
  std::size_t scanned_frames_ = 0;
  std::vector<StampedHeartbeat> heartbeats_;
};

// Built from the robot's file; from other gains too, as the drive builds a
// controller for an uploaded set.
struct MimoController : control::DriveController<float> {
  MimoController() : control::DriveController<float>(float_gains()) {}
  explicit MimoController(const control::ControllerGains<float>& gains)
      : control::DriveController<float>(gains) {}
};
struct PiController : control::PerWheelPiController<float> {
  PiController() : control::PerWheelPiController<float>(float_gains()) {}
  explicit PiController(const control::ControllerGains<float>& gains)
      : control::PerWheelPiController<float>(gains) {}
};

}  // namespace kiwi::test
