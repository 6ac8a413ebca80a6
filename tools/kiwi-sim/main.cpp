// kiwi-sim: closed-loop benchmark of the drive controllers on the plant simulator.
//
//   kiwi-sim --params FILE --controller mimo|pi --scenario NAME [--json] [--csv FILE] [--plot FILE.png]
//   kiwi-sim --params FILE --controller mimo --twist VXI,VETA,OMEGA --t-end T
// Options: --rate HZ (20000), --scalar double|float|fixed, --saturation direction|clip,
// --rotating-ff on|off, --shaping on|off, --offset-calibration on|off (learn the
// current-sense offset at rest before the command, as the firmware does; on),
// --no-current-sensing, --gains FILE,
// --effects +name,-name,... (rotating-frame pwm bus-sag encoder current-noise
// current-offset friction spread disturbance), --list.
// --plot runs the scenario with both controllers and plots them side by side.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "kiwi/control/design.hpp"
#include "kiwi/control/gain_file.hpp"
#include "kiwi/control/scenario.hpp"
#include "kiwi/model/parameter_file.hpp"

namespace {

using kiwi::control::ControllerKind;
using kiwi::control::ScalarKind;

[[noreturn]] void usage(const std::string& why) {
  std::cerr
      << "kiwi-sim: " << why << "\n"
      << "usage: kiwi-sim --params FILE --controller mimo|pi (--scenario NAME | --twist VXI,VETA,OMEGA "
         "--t-end T)\n"
         "                [--json] [--csv FILE] [--plot FILE.png] [--rate HZ] [--scalar double|float|fixed]\n"
         "                [--saturation direction|clip] [--rotating-ff on|off] [--shaping on|off]\n"
         "                [--offset-calibration on|off]\n"
         "                [--no-current-sensing] [--gains FILE] [--effects +name,-name,...] [--list]\n";
  std::exit(2);
}

bool set_effect(kiwi::control::PlantEffects& e, const std::string& name, bool on) {
  if (name == "rotating-frame") {
    e.rotating_frame = on;
  } else if (name == "pwm") {
    e.pwm_quantisation = on;
  } else if (name == "bus-sag") {
    e.bus_sag = on;
  } else if (name == "encoder") {
    e.encoder_quantisation = on;
  } else if (name == "current-noise") {
    e.current_noise = on;
  } else if (name == "current-offset") {
    e.current_offset = on;
  } else if (name == "friction") {
    e.friction = on;
  } else if (name == "spread") {
    e.parameter_spread = on;
  } else if (name == "disturbance") {
    e.disturbance = on;
  } else {
    return false;
  }
  return true;
}

bool on_off(const std::string& value, const char* option) {
  if (value == "on") {
    return true;
  }
  if (value == "off") {
    return false;
  }
  usage(std::string(option) + " takes on or off");
}

std::string effects_text(const kiwi::control::PlantEffects& e) {
  std::string s;
  auto add = [&s](bool on, const char* name) {
    if (on) {
      // Appended piecewise: "," + std::string is GCC 12's -O3 -Wrestrict false positive (bug 105329).
      if (!s.empty()) {
        s += ',';
      }
      s += name;
    }
  };
  add(e.rotating_frame, "rotating-frame");
  add(e.pwm_quantisation, "pwm");
  add(e.bus_sag, "bus-sag");
  add(e.encoder_quantisation, "encoder");
  add(e.current_noise, "current-noise");
  add(e.current_offset, "current-offset");
  add(e.friction, "friction");
  add(e.parameter_spread, "spread");
  add(e.disturbance, "disturbance");
  return s.empty() ? "none" : s;
}

struct CsvWriter {
  std::ofstream out;
  explicit CsvWriter(const std::string& path) : out(path) {
    if (!out) {
      std::cerr << "kiwi-sim: cannot write " << path << "\n";
      std::exit(1);
    }
    out << "t_s,ref_xi,ref_eta,ref_omega,xi,eta,omega,u1,u2,u3,i1,i2,i3,w1,w2,w3,w1_est,w2_est,w3_est\n";
  }
  void row(const kiwi::control::TraceRow& r) {
    out << r.t;
    for (const auto* v : {&r.twist_ref, &r.twist, &r.voltage, &r.current, &r.speed, &r.speed_estimate}) {
      out << ',' << (*v)(0) << ',' << (*v)(1) << ',' << (*v)(2);
    }
    out << '\n';
  }
};

int run_main(int argc, char** argv) {
  std::string params_path, scenario_name, csv_path, plot_path, gains_path, effects_spec, twist_spec;
  std::string controller_name = "mimo", scalar_name = "double", saturation_name = "direction";
  std::string rotating_ff, shaping, offset_calibration;
  double rate_hz = 20000.0;
  double t_end = -1.0;
  bool json = false;
  bool no_current = false;
  bool list = false;
  CLI::App app{"kiwi-sim: closed-loop benchmark of the drive controllers on the plant simulator", "kiwi-sim"};
  app.add_option("--params", params_path, "the plant's parameter file (model/params/*.csv)")
      ->option_text("FILE");
  app.add_option("--controller", controller_name, "mimo or pi")->option_text("mimo|pi");
  app.add_option("--scenario", scenario_name, "named scenario (see --list)")->option_text("NAME");
  app.add_option("--twist", twist_spec, "a constant twist command")->option_text("VXI,VETA,OMEGA");
  app.add_option("--t-end", t_end, "duration of a --twist run")->option_text("T");
  app.add_flag("--json", json, "metrics as JSON");
  app.add_option("--csv", csv_path, "trace as CSV")->option_text("FILE");
  app.add_option("--plot", plot_path, "both controllers side by side")->option_text("FILE.png");
  app.add_option("--rate", rate_hz, "control rate (100..200000, default 20000)")->option_text("HZ");
  app.add_option("--scalar", scalar_name, "double, float or fixed")->option_text("double|float|fixed");
  app.add_option("--saturation", saturation_name, "direction or clip")->option_text("direction|clip");
  app.add_option("--rotating-ff", rotating_ff, "rotating-frame feed-forward")->option_text("on|off");
  app.add_option("--shaping", shaping, "reference shaping")->option_text("on|off");
  app.add_option("--offset-calibration", offset_calibration, "learn the current-sense offset at rest first")
      ->option_text("on|off");
  app.add_flag("--no-current-sensing", no_current, "the board has no shunts");
  app.add_option("--gains", gains_path,
                 "gain file (kiwi-gains --gain-file): controller and observer designed from its own model, "
                 "run on the --params plant; default: designed from --params")
      ->option_text("FILE");
  app.add_option("--effects", effects_spec, "plant effects on or off")->option_text("+name,-name,...");
  app.add_flag("--list", list, "print the scenario names");
  kiwi::tools::parse_or_exit(app, argc, argv, usage);
  if (list) {
    for (const auto& name : kiwi::control::named_scenarios()) {
      std::cout << name << "\n";
    }
    return 0;
  }
  if (params_path.empty()) {
    usage("--params FILE is required");
  }
  if (!(rate_hz >= 100.0 && rate_hz <= 200000.0)) {
    usage("--rate must be between 100 and 200000 Hz");
  }
  try {
    const kiwi::model::Parameters p = kiwi::model::load_parameters(params_path);
    kiwi::control::Scenario sc;
    if (!scenario_name.empty()) {
      if (!kiwi::control::make_named_scenario(scenario_name, p, sc)) {
        usage("unknown scenario " + scenario_name + " (see --list)");
      }
    } else if (!twist_spec.empty()) {
      sc = kiwi::control::Scenario{};
      sc.name = "twist";
      kiwi::control::make_named_scenario("step-combined", p, sc);  // measured hardware effects
      sc.name = "twist";
      char c1 = 0, c2 = 0;
      std::istringstream in(twist_spec);
      if (!(in >> sc.twist(0) >> c1 >> sc.twist(1) >> c2 >> sc.twist(2)) || c1 != ',' || c2 != ',') {
        usage("--twist takes VXI,VETA,OMEGA");
      }
    } else {
      usage("give --scenario NAME or --twist VXI,VETA,OMEGA");
    }
    if (t_end > 0.0) {
      sc.t_end_s = t_end;
    }
    if (!shaping.empty()) {
      sc.shaping = on_off(shaping, "--shaping");
    }
    if (saturation_name == "clip") {
      sc.saturation = kiwi::control::SaturationMode::clip_each_wheel;
    } else if (saturation_name != "direction") {
      usage("--saturation takes direction or clip");
    }
    sc.currents_valid = !no_current;
    if (!offset_calibration.empty()) {
      sc.calibrate_current_offset = on_off(offset_calibration, "--offset-calibration");
    }
    std::istringstream effects(effects_spec);
    std::string item;
    while (std::getline(effects, item, ',')) {
      if (item.size() < 2 || (item[0] != '+' && item[0] != '-') ||
          !set_effect(sc.effects, item.substr(1), item[0] == '+')) {
        usage("--effects takes +name or -name items, e.g. +friction,-pwm; unknown: " + item);
      }
    }

    // The rotating-frame feedforward follows the plant unless asked for explicitly.
    sc.rotating_frame_feedforward =
        rotating_ff.empty() ? sc.effects.rotating_frame : on_off(rotating_ff, "--rotating-ff");

    kiwi::control::RunOptions opt;
    opt.rate_hz = rate_hz;
    if (controller_name == "pi") {
      opt.controller = ControllerKind::pi;
    } else if (controller_name != "mimo") {
      usage("--controller takes mimo or pi");
    }
    if (scalar_name == "float") {
      opt.scalar = ScalarKind::single_precision;
    } else if (scalar_name == "fixed") {
      opt.scalar = ScalarKind::fixed_point;
    } else if (scalar_name != "double") {
      usage("--scalar takes double, float or fixed");
    }

    kiwi::control::ControllerGains<double> gains;
    if (!gains_path.empty()) {
      gains = kiwi::control::load_gain_file(gains_path);
      if (std::abs(gains.mimo.ts_s * rate_hz - 1.0) > 1e-9) {
        usage(gains_path + " was designed for " + std::to_string(1.0 / gains.mimo.ts_s) +
              " Hz; pass --rate accordingly");
      }
    } else {
      gains = kiwi::control::design_controller_gains(p, 1.0 / rate_hz);
    }

    auto run = [&](ControllerKind kind, const std::string& csv) {
      kiwi::control::RunOptions o = opt;
      o.controller = kind;
      std::unique_ptr<CsvWriter> writer;
      if (!csv.empty()) {
        writer = std::make_unique<CsvWriter>(csv);
        o.trace_every = std::max(1, static_cast<int>(rate_hz / 2000.0));
        o.trace = [&writer](const kiwi::control::TraceRow& r) { writer->row(r); };
      }
      return kiwi::control::run_scenario(p, gains, sc, o);
    };

    const auto metrics = run(opt.controller, csv_path);
    if (json) {
      std::cout << kiwi::control::metrics_json(metrics, sc.name, controller_name + "/" + scalar_name);
    } else {
      std::printf("%s, %s/%s, %s at %.0f Hz, effects %s%s%s\n", sc.name.c_str(), controller_name.c_str(),
                  scalar_name.c_str(), params_path.c_str(), rate_hz, effects_text(sc.effects).c_str(),
                  sc.shaping ? ", shaped reference" : ", step reference",
                  sc.saturation == kiwi::control::SaturationMode::clip_each_wheel ? ", clipping" : "");
      std::printf("  rise time (twist)          %.4f s\n", metrics.rise_time_twist_s);
      std::printf("  overshoot                  %.2f %%\n", metrics.overshoot_pct);
      std::printf("  twist direction error      %.2f deg\n", metrics.twist_direction_error_deg);
      std::printf("  translation direction err  %.2f deg\n", metrics.direction_error_deg);
      std::printf("  peak unwanted              %.4f\n", metrics.peak_unwanted);
      std::printf("  rms error (0.5 s)          %.4f %.4f %.4f\n", metrics.rms_error(0), metrics.rms_error(1),
                  metrics.rms_error(2));
      std::printf("  steady-state error         %.5f %.5f %.5f\n", metrics.steady_state_error(0),
                  metrics.steady_state_error(1), metrics.steady_state_error(2));
      std::printf("  peak current               %.2f A\n", metrics.peak_current_a);
      std::printf("  energy                     %.2f J\n", metrics.energy_j);
      std::printf("  speed estimate rms         %.5f rad/s (from t=%.2f s), %.5f rad/s (end)\n",
                  metrics.speed_estimate_rms_start, metrics.speed_estimate_start_s,
                  metrics.speed_estimate_rms_end);
      std::printf("  largest integrator         %.4f rad\n", metrics.max_integrator_rad);
      std::printf("  standstill peak-to-peak    %.2f counts\n", metrics.standstill_count_peak);
      std::printf("  ticks per second           %.3g per CPU second (%.3g per wall-clock second)\n",
                  metrics.ticks_per_second, metrics.ticks_per_wall_second);
    }

    if (!plot_path.empty()) {
      const std::string mimo_csv = plot_path + ".mimo.csv";
      const std::string pi_csv = plot_path + ".pi.csv";
      run(ControllerKind::mimo, mimo_csv);
      run(ControllerKind::pi, pi_csv);
      const std::string command = std::string("/usr/bin/python3 ") + KIWI_SIM_PLOT_SCRIPT + " '" + mimo_csv +
                                  "' '" + pi_csv + "' '" + plot_path + "' '" + sc.name + "'";
      if (std::system(command.c_str()) != 0) {
        std::cerr << "kiwi-sim: plotting failed: " << command << "\n";
        return 1;
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "kiwi-sim: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

// Anything the parsers or the libraries throw past run_main ends the program
// with its message, not with std::terminate.
int main(int argc, char** argv) {
  return kiwi::tools::run_reporting_errors("kiwi-sim", run_main, argc, argv, 1);
}
