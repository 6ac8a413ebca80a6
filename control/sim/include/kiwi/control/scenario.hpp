// Closed-loop scenarios on the plant simulator and the metrics kiwi-sim reports
// (host only). The same runner serves the closed-loop unit tests.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/drive_gains.hpp"
#include "kiwi/control/plant_simulator.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::control {

enum class ControllerKind { mimo, pi };
enum class ScalarKind { double_precision, single_precision, fixed_point };

struct Scenario {
  std::string name;
  Eigen::Vector3d twist = Eigen::Vector3d::Zero();  // commanded from t = 0
  double t_end_s = 1.5;
  PlantEffects effects;
  bool shaping = false;  // reference shaping (acceleration/jerk limits); named steps are raw steps
  bool rotating_frame_feedforward = true;
  SaturationMode saturation = SaturationMode::keep_direction;
  bool currents_valid = true;
  // Learn the current-sense offset before the command, as the firmware does
  // while switched on with the bridges open (control/current_offset.hpp).
  bool calibrate_current_offset = true;
  Eigen::Vector3d disturbance_nm = Eigen::Vector3d::Zero();
  double disturbance_on_s = 0.0;
  double disturbance_off_s = 0.0;
  // Windows (seconds) over which the speed-estimate RMS error is reported: the
  // first from t = 0.5 s, or (estimate_after_settling) from 1 s after the twist
  // has settled within 1 % of the command, so that both windows see the same
  // speed and load; the second at the end of the run.
  double estimate_window_s = 0.5;
  bool estimate_after_settling = false;
};

// False for an unknown name. Named scenarios: step-combined, step-saturating,
// mismatch, rotating-frame, disturbance, long-run, standstill.
bool make_named_scenario(const std::string& name, const model::Parameters& p, Scenario& out);
std::vector<std::string> named_scenarios();

struct Metrics {
  Eigen::Vector3d rise_time_s =
      Eigen::Vector3d::Constant(-1.0);  // per component, −1 when not commanded/reached
  double rise_time_twist_s = -1.0;      // of the projection on the commanded twist
  double overshoot_pct = 0.0;
  Eigen::Vector3d rms_error = Eigen::Vector3d::Zero();           // first 0.5 s
  Eigen::Vector3d steady_state_error = Eigen::Vector3d::Zero();  // mean over the last 10 %
  double peak_unwanted = 0.0;
  double direction_error_deg = 0.0;
  double twist_direction_error_deg = 0.0;
  double peak_current_a = 0.0;
  double energy_j = 0.0;
  double ticks_per_second = 0.0;       // closed loop with metrics, per CPU second (one core)
  double ticks_per_wall_second = 0.0;  // the same per wall-clock second
  long ticks = 0;
  double rms_twist_error = 0.0;           // over the whole run, weighted norm (ω·l)
  double speed_estimate_rms_start = 0.0;  // rad/s, first window (see Scenario::estimate_after_settling)
  double speed_estimate_start_s = -1.0;   // where that window began, −1 when never
  double speed_estimate_rms_end = 0.0;    // rad/s, last window
  double max_integrator_rad = 0.0;
  double standstill_count_peak = 0.0;  // standstill: peak-to-peak wheel excursion over the 2nd half, counts
};

struct TraceRow {
  double t;
  Eigen::Vector3d twist_ref, twist, voltage, current, speed, speed_estimate;
};

struct RunOptions {
  ControllerKind controller = ControllerKind::mimo;
  ScalarKind scalar = ScalarKind::double_precision;
  double rate_hz = 20000.0;
  int trace_every = 20;  // ticks between trace rows
  std::function<void(const TraceRow&)> trace;
};

Metrics run_scenario(const model::Parameters& p, const ControllerGains<double>& gains,
                     const Scenario& scenario, const RunOptions& options);

std::string metrics_json(const Metrics& m, const std::string& scenario, const std::string& controller);

}  // namespace kiwi::control
