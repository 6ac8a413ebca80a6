// kiwi-gains: designs the controller gain sets from a parameter file (host, double).
//
//   kiwi-gains --params FILE --rate HZ [--identifier NAME] [--header OUT.hpp]
//              [--gain-file OUT.txt] [--octave-check OUT.m] [--report]
// --header      C++ header the firmware compiles in (float + fixed point), see gain_file.hpp
// --gain-file   text gain set for run-time loading (kiwi-sim --gains, host tools)
// --octave-check  Octave script solving the same LQR/Kalman problems with dlqr/dlqe
// --report      Riccati iterations, residuals, condition numbers, rise times, poles
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "kiwi/control/design.hpp"
#include "kiwi/control/drive_controller.hpp"
#include "kiwi/control/fixed_point_design.hpp"
#include "kiwi/control/gain_file.hpp"
#include "kiwi/model/parameter_file.hpp"

namespace {

[[noreturn]] void usage(const std::string& why) {
  std::cerr << "kiwi-gains: " << why << "\n"
            << "usage: kiwi-gains --params FILE --rate HZ [--identifier NAME] [--header OUT.hpp]\n"
               "                  [--gain-file OUT.txt] [--octave-check OUT.m] [--report]\n";
  std::exit(2);
}

void write(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) {
    throw std::runtime_error(path + ": cannot write");
  }
}

}  // namespace

namespace {
int run_main(int argc, char** argv) {
  std::string params_path, identifier = "generated", header_path, gain_path, octave_path;
  double rate_hz = 0.0;
  bool report = false;
  CLI::App app{"kiwi-gains: designs the drive's gain sets on the host", "kiwi-gains"};
  app.add_option("--params", params_path, "parameter file (model/params/*.csv)")->option_text("FILE");
  app.add_option("--rate", rate_hz, "control rate (100..200000)")->option_text("HZ");
  app.add_option("--identifier", identifier, "C++ identifier of the generated gain set")->option_text("NAME");
  app.add_option("--header", header_path, "C++ header the firmware compiles in")->option_text("OUT.hpp");
  app.add_option("--gain-file", gain_path, "text gain set for run-time loading")->option_text("OUT.txt");
  app.add_option("--octave-check", octave_path, "Octave script solving the same problems")
      ->option_text("OUT.m");
  app.add_flag("--report", report, "Riccati iterations, residuals, rise times, poles");
  kiwi::tools::parse_or_exit(app, argc, argv, usage);
  if (params_path.empty() || !(rate_hz >= 100.0 && rate_hz <= 200000.0)) {
    usage("--params FILE and --rate HZ (100..200000) are required");
  }
  try {
    const auto p = kiwi::model::load_parameters(params_path);
    const double ts = 1.0 / rate_hz;
    kiwi::control::DesignOptions options;
    kiwi::control::DesignReport rep;
    const auto gains = kiwi::control::design_controller_gains(p, ts, options, &rep);
    const auto fixed_gains = kiwi::control::make_fixed_gains(gains.mimo, p);
    const std::string source = params_path.substr(params_path.find_last_of('/') + 1) + " at " +
                               std::to_string(static_cast<long>(rate_hz)) + " Hz";
    if (!header_path.empty()) {
      write(header_path, kiwi::control::generate_gain_header(identifier, source, gains, fixed_gains));
    }
    if (!gain_path.empty()) {
      write(gain_path, kiwi::control::format_gain_file(gains, source));
    }
    if (!octave_path.empty()) {
      write(octave_path, kiwi::control::octave_cross_check_script(p, ts, options, 1e-6));
    }
    if (report) {
      using kiwi::control::TickCost;
      auto riccati = [](const char* name, const kiwi::control::RiccatiReport& r) {
        std::printf("%-28s %2d iterations, relative residual %.2e, cond(X) %.2e\n", name, r.iterations,
                    r.relative_residual, r.condition_number);
      };
      std::printf("%s\n", source.c_str());
      riccati("LQR (integral action)", rep.lqr);
      riccati("Kalman (angles + currents)", rep.kalman);
      riccati("Kalman (angles only)", rep.kalman_angles);
      std::printf("LQR integral weight          %.4g (searched to match the PI rise time)\n",
                  rep.lqr_integral_weight);
      std::printf("xi-step rise time            PI %.4f s, MIMO %.4f s (nominal model, no shaping)\n",
                  rep.rise_time_pi_s, rep.rise_time_mimo_s);
      std::printf("largest closed-loop pole     %.6f, observer pole %.6f\n", rep.largest_closed_loop_pole,
                  rep.largest_observer_pole);
      std::printf("shaping limits               accel %.3f m/s^2, jerk %.3f m/s^3 (weighted twist)\n",
                  gains.mimo.twist_accel_limit, gains.mimo.twist_jerk_limit);
      std::printf("fixed point                  worst gain quantisation %.2e of the row maximum\n",
                  kiwi::control::worst_quantisation_error(gains.mimo, fixed_gains));
      const bool symmetric = kiwi::control::DriveController<double>(gains.mimo).wheel_symmetric();
      std::printf(
          "multiply-adds per tick       observer+feedback %d (%s form runs; wheel-symmetric %d, dense blocks "
          "%d, plain dense %d), reference+ff %d\n",
          symmetric ? TickCost::symmetric_observer_and_feedback : TickCost::observer_and_feedback,
          symmetric ? "wheel-symmetric" : "dense-block", TickCost::symmetric_observer_and_feedback,
          TickCost::observer_and_feedback, TickCost::dense_observer_and_feedback,
          TickCost::reference_and_feedforward);
    }
  } catch (const std::exception& e) {
    std::cerr << "kiwi-gains: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
}  // namespace

// Anything the parsers or the libraries throw past run_main ends the program
// with its message, not with std::terminate.
int main(int argc, char** argv) {
  return kiwi::tools::run_reporting_errors("kiwi-gains", run_main, argc, argv, 2);
}
