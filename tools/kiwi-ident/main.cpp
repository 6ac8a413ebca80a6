// kiwi-ident: from a capture of the identification procedure to a validated
// parameter file (docs/identification.md).
//
//   kiwi-ident simulate --params TRUE.csv [--nominal NOMINAL.csv] [--perturb SEED --truth-out FILE]
//                       [--coulomb NM] [--seed N] [--ideal] --out CAPTURE.csv
//   kiwi-ident commission CAPTURE.csv --base NOMINAL.csv
//   kiwi-ident fit CAPTURE.csv --base NOMINAL.csv --out PARAMS.csv [--electrical-only]
//   kiwi-ident validate CAPTURE.csv --params PARAMS.csv [--phase validation] [--plot-dir DIR]
//   kiwi-ident identifiable --electrical-period-us US
//
// Exit status: 0 done, 1 I/O or file error, 2 usage, 3 fit refused or
// validation below its threshold, 4 wiring faults found (nothing identified).
#include <CLI/CLI.hpp>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "kiwi/ident/capture.hpp"
#include "kiwi/ident/commissioning.hpp"
#include "kiwi/ident/fit.hpp"
#include "kiwi/ident/report.hpp"
#include "kiwi/ident/validation.hpp"
#include "kiwi/model/parameter_file.hpp"
#include "misbehaviour.hpp"
#include "procedure.hpp"

namespace {

using namespace kiwi;

constexpr int kRefused = 3;
constexpr int kWiringFault = 4;

void print_validation(const ident::ValidationResult& result) {
  std::printf("validation on the %s phase (NRMSE fit as MATLAB compare reports it):\n",
              ident::phase_name(result.phase));
  for (const auto& o : result.outputs) {
    std::printf("  %-14s %7.2f %%\n", o.name.c_str(), o.fit_percent);
  }
}

std::string predicted_title(double fit_percent) {
  std::array<char, 40> title{};
  std::snprintf(title.data(), title.size(), "predicted (fit %.1f %%)", fit_percent);
  return title.data();
}

// Measured against predicted, one panel per output, through gnuplot.
void plot(const ident::ValidationResult& result, const std::string& directory) {
  std::filesystem::create_directories(directory);
  const std::string data = directory + "/validation.dat";
  {
    std::ofstream out(data);
    out << "# t_s";
    for (const auto& o : result.outputs) {
      out << ' ' << o.name << "_measured " << o.name << "_predicted";
    }
    out << '\n';
    for (std::size_t k = 0; k < result.outputs.front().measured.size(); ++k) {
      out << result.period_s * static_cast<double>(k + 1);
      for (const auto& o : result.outputs) {
        out << ' ' << o.measured[k] << ' ' << o.predicted[k];
      }
      out << '\n';
    }
  }
  for (const char* unit : {"rad/s", "A"}) {
    const bool speeds = std::string(unit) == "rad/s";
    const std::string png = directory + (speeds ? "/wheel_speeds.png" : "/currents.png");
    const std::string script = directory + (speeds ? "/wheel_speeds.gp" : "/currents.gp");
    std::ofstream gp(script);
    // noenhanced: the outputs' names are shown as written (no "_" subscripts).
    gp << "set terminal pngcairo noenhanced size 1200,900 font ',10'\nset output '" << png << "'\n"
       << "set multiplot layout 3,1 title 'kiwi-ident validate: measured vs predicted ("
       << ident::phase_name(result.phase) << " phase)'\nset grid\nset key top right\nset xlabel 't [s]'\n";
    int column = 2;
    for (const auto& o : result.outputs) {
      if (o.unit == unit) {
        gp << "set ylabel '" << o.name << " [" << o.unit << "]'\n"
           << "plot '" << data << "' using 1:" << column
           << " with lines lw 1 lc rgb '#888888' title 'measured', "
           << "'' using 1:" << column + 1 << " with lines lw 1.5 lc rgb '#d62728' title '"
           << predicted_title(o.fit_percent) << "'\n";
      }
      column += 2;
    }
    gp << "unset multiplot\n";
    gp.close();
    const std::string command = "gnuplot '" + script + "'";
    if (std::system(command.c_str()) != 0) {
      throw std::runtime_error("gnuplot failed on " + script + " (install gnuplot-nox)");
    }
    std::printf("plot: %s\n", png.c_str());
  }
}

void print_whole(const ident::Identification& identification) {
  std::printf("%-8s %12s %12s %12s %12s %12s %12s\n", "motor", "R [Ohm]", "L [H]", "k_e [Vs/rad]",
              "Theta_Sigma", "B_Sigma", "Coulomb [Nm]");
  for (std::size_t w = 0; w < 3; ++w) {
    const auto& m = identification.motors[w];
    std::printf("%-8zu %12.5g %12.5g %12.5g %12.5g %12.5g %12.5g\n", w + 1, m.resistance_ohm.value,
                m.inductance_h.value, m.speed_constant_v_s_per_rad.value, m.resultant_inertia_kg_m2.value,
                m.resultant_damping_nm_s_per_rad.value, m.coulomb_wheel_nm.value);
  }
  std::printf("body: mass %.4g kg (+-%.2g), yaw inertia %.4g kg*m^2 (+-%.2g)\n",
              identification.body.mass_kg.value, identification.body.mass_kg.standard_error,
              identification.body.yaw_inertia_kg_m2.value,
              identification.body.yaw_inertia_kg_m2.standard_error);
}

void print_electrical(const ident::Identification& identification) {
  std::printf("%-8s %12s %12s %12s\n", "motor", "R [Ohm]", "L [H]", "k_e [Vs/rad]");
  for (std::size_t w = 0; w < 3; ++w) {
    const auto& m = identification.motors[w];
    std::printf("%-8zu %12.5g %12.5g %12.5g\n", w + 1, m.resistance_ohm.value, m.inductance_h.value,
                m.speed_constant_v_s_per_rad.value);
  }
  std::printf(
      "not identified (electrical phase only): Theta_Sigma, B_Sigma, m_r, R_r are the base file's, "
      "the Coulomb friction is unknown; the whole procedure gives them\n");
}

// One line per encoder: the figure with its 95 % interval, or why there is none.
void print_counts(const ident::CommissioningReport& report, const ident::CommissioningSettings& settings) {
  std::printf(
      "  counts per wheel revolution (95 %% interval of the regression on the back-EMF, which goes through "
      "the data sheet's k_e: its error, up to ±%.0f %%, scales the figure too):\n",
      100.0 * settings.speed_constant_tolerance);
  for (std::size_t j = 0; j < 3; ++j) {
    const ident::CountsPerRevolution& counts = report.counts_per_wheel_rev[j];
    if (counts.estimated) {
      std::printf("    encoder %zu: %.0f ± %.0f\n", j + 1, counts.value, counts.uncertainty);
    } else if (counts.value > 0.0) {
      std::printf(
          "    encoder %zu: not estimated (%.0f ± %.0f, more than %.0f %%): its wheel turned too little in "
          "the pulses; raise them (kiwidrive identify --commissioning-v) to check its counts\n",
          j + 1, counts.value, counts.uncertainty, 100.0 * settings.counts_max_uncertainty);
    } else {
      std::printf("    encoder %zu: not estimated (its pulses hold too few samples for the regression)\n",
                  j + 1);
    }
  }
}

// The wiring check of the capture's commissioning phase, printed; 0 when the wiring is as expected.
int report_wiring(const ident::Capture& capture, const model::Parameters& base) {
  const ident::CommissioningSettings settings;
  const ident::CommissioningReport report = ident::analyse_commissioning(capture, base, settings);
  if (report.wiring_ok()) {
    std::printf("commissioning: wiring as expected\n");
    print_counts(report, settings);
    return 0;
  }
  std::printf("commissioning: %zu wiring fault(s), fix before identifying:\n", report.findings.size());
  for (const auto& f : report.findings) {
    std::printf("  - %s\n", f.message.c_str());
  }
  return kWiringFault;
}

int run_main(int argc, char** argv) {
  CLI::App app{"kiwi-ident: identify a Kiwi drivetrain from a capture and validate the result"};
  app.require_subcommand(1);

  std::string capture_path;
  std::string base_path;
  std::string out_path;
  std::string params_path;

  auto* simulate =
      app.add_subcommand("simulate", "Run the procedure on the simulated plant, write its capture");
  std::string nominal_path;
  std::string truth_out;
  unsigned perturb_seed = 0;
  unsigned seed = 1;
  double coulomb_nm = -1.0;
  bool ideal = false;
  simulate->add_option("--params", params_path, "The plant's true parameters")
      ->required()
      ->check(CLI::ExistingFile);
  simulate
      ->add_option("--nominal", nominal_path,
                   "Parameters the excitations are designed from (default: --params)")
      ->check(CLI::ExistingFile);
  simulate->add_option("--perturb", perturb_seed,
                       "Perturb --params per wheel by 20-40 % with this seed (not 0)");
  simulate->add_option("--truth-out", truth_out, "Write the perturbed (hidden) parameters here");
  simulate->add_option("--coulomb", coulomb_nm, "Plant's Coulomb friction at the wheel [N*m]");
  simulate->add_option("--seed", seed, "Noise seed");
  simulate->add_flag("--ideal", ideal, "Linear model only: no noise, quantisation, PWM steps or friction");
  simulate->add_option("--out", out_path, "Capture file to write")->required();
  // kiwi-plant's misbehaviour options (tools/kiwi-plant/misbehaviour.hpp), same names and values.
  hil::Misbehaviour misbehaviour;
  for (const char* name : {"--reverse-motor", "--reverse-encoder", "--swap-motors", "--dead-encoder",
                           "--open-lead", "--wheel-param", "--wheel-grip"}) {
    simulate
        ->add_option_function<std::vector<std::string>>(
            name,
            [name, &misbehaviour](const std::vector<std::string>& values) {
              for (const auto& value : values) {
                try {
                  hil::parse_misbehaviour_option(name, value, misbehaviour);
                } catch (const std::invalid_argument& error) {
                  throw CLI::ValidationError(name, error.what());
                }
              }
            },
            "Wiring fault, wheel override or wheel grip, as kiwi-plant takes it")
        ->take_all();
  }

  auto* commission = app.add_subcommand("commission", "Check the wiring from the commissioning phase");
  commission->add_option("capture", capture_path, "Capture file")->required()->check(CLI::ExistingFile);
  commission->add_option("--base", base_path, "Nominal parameters (geometry, motor data sheet)")
      ->required()
      ->check(CLI::ExistingFile);

  auto* fit = app.add_subcommand("fit", "Identify the parameters, write them in model/params format");
  fit->add_option("capture", capture_path, "Capture file")->required()->check(CLI::ExistingFile);
  fit->add_option("--base", base_path,
                  "Parameters the fit does not identify (geometry, gear, encoder, electronics)")
      ->required()
      ->check(CLI::ExistingFile);
  fit->add_option("--out", out_path, "Identified parameter file to write")->required();
  bool electrical_only = false;
  auto* only_flag = fit->add_flag(
      "--electrical-only", electrical_only,
      "Fit the electrical phase alone (R, k_e, L at the PWM rate); the rest is the base file's");
  std::string electrical_path;
  fit->add_option("--electrical-from", electrical_path,
                  "Take R, L, k_e from this file of fit --electrical-only (recorded at the PWM rate) and fit "
                  "the blocks and floor phases with them")
      ->check(CLI::ExistingFile)
      ->excludes(only_flag);

  auto* validate = app.add_subcommand("validate", "Replay a held-out phase through identified parameters");
  std::string phase_text = "validation";
  std::string plot_dir;
  double threshold = ident::FitSettings{}.min_fit_percent;
  validate->add_option("capture", capture_path, "Capture file")->required()->check(CLI::ExistingFile);
  validate->add_option("--params", params_path, "Parameter file written by kiwi-ident fit")
      ->required()
      ->check(CLI::ExistingFile);
  validate->add_option("--phase", phase_text, "Phase to replay")
      ->check(CLI::IsMember({"validation", "floor", "blocks"}));
  validate->add_option("--plot-dir", plot_dir, "Write measured-vs-predicted PNGs here");
  validate->add_option("--threshold", threshold, "Lowest acceptable fit per output [%]");

  // kiwidrive identify asks this before its first run, so that only is_decimated decides it.
  auto* identifiable =
      app.add_subcommand("identifiable", "Say what an electrical phase recorded at this period identifies");
  double electrical_period_us = 0.0;
  identifiable->add_option("--electrical-period-us", electrical_period_us, "Its sample period [us]")
      ->required()
      ->check(CLI::PositiveNumber);

  CLI11_PARSE(app, argc, argv);

  try {
    if (simulate->parsed()) {
      ident::SimulatedRobot robot;
      robot.truth = model::load_parameters(params_path);
      const model::Parameters nominal =
          nominal_path.empty() ? robot.truth : model::load_parameters(nominal_path);
      if (perturb_seed != 0) {
        robot.truth = ident::perturbed_parameters(robot.truth, perturb_seed);
      }
      robot.truth = hil::apply_overrides(robot.truth, misbehaviour.overrides);
      robot.faults = misbehaviour.faults;
      if (!truth_out.empty()) {
        std::ofstream(truth_out) << "# Hidden plant parameters written by kiwi-ident simulate\n"
                                 << model::format_parameters(robot.truth);
      }
      robot.effects = hil::with_grip(hil::chosen_effects(ideal, seed, coulomb_nm), misbehaviour, robot.truth);
      ident::ProcedureSettings settings;
      settings.seed = seed;
      const auto outcome = ident::simulate_procedure(robot, ident::procedure_excitations(nominal, settings));
      ident::Capture capture = outcome.capture;
      capture.comments.push_back("Simulated by kiwi-ident simulate (plant: tools/kiwi-plant drivetrain, " +
                                 std::string(ideal ? "ideal" : "realistic effects") + ", seed " +
                                 std::to_string(seed) + ")");
      ident::save_capture(out_path, capture);
      std::printf(
          "simulate: %zu samples, %.1f s of motion, peak current %.2f A, floor excursion %.3f m / %.3f rad\n",
          capture.samples.size(), outcome.motion_time_s, outcome.peak_current_a,
          outcome.floor_extent.max_distance_m, outcome.floor_extent.max_heading_rad);
      return 0;
    }
    if (identifiable->parsed()) {
      if (ident::is_decimated(electrical_period_us * 1e-6)) {
        std::printf(
            "an electrical phase recorded every %g us identifies R and k_e; L stays the base file's: "
            "it needs the PWM rate (kiwidrive identify --tick-us 50 on a drive that ticks at it)\n",
            electrical_period_us);
      } else {
        std::printf("an electrical phase recorded every %g us identifies R, L and k_e\n",
                    electrical_period_us);
      }
      return 0;
    }
    const ident::Capture capture = ident::load_capture(capture_path);
    if (commission->parsed()) {
      const model::Parameters base = model::load_parameters(base_path);
      return report_wiring(capture, base);
    }
    if (fit->parsed()) {
      const model::Parameters base = model::load_parameters(base_path);
      if (capture.has_phase(ident::Phase::commissioning)) {
        if (const int status = report_wiring(capture, base); status != 0) {
          std::printf("fit: not run, nothing written\n");
          return status;
        }
      }
      const ident::FitSettings settings;
      const ident::Identification identification =
          electrical_only ? ident::identify_electrical(capture, base, settings)
          : electrical_path.empty()
              ? ident::identify(capture, base, settings)
              : ident::identify_mechanics(capture, base,
                                          ident::load_electrical_constants(electrical_path, base), settings);
      if (electrical_only) {
        print_electrical(identification);
      } else {
        print_whole(identification);
      }
      for (const auto& r : identification.regressions) {
        std::printf("regression %-20s %7zu rows, condition number %8.1f\n", r.name.c_str(), r.rows,
                    r.condition_number);
      }
      if (!identification.electrical_source.empty()) {
        std::printf("R, L, k_e: those of %s\n", identification.electrical_source.c_str());
      } else if (ident::is_decimated(identification.electrical_period_s)) {
        std::printf(
            "not identified: L (the base file's): the electrical phase was recorded every %g us, and L "
            "needs the PWM rate (kiwidrive identify --tick-us 50 on a drive that ticks at it)\n",
            identification.electrical_period_s * 1e6);
      }
      if (electrical_only && capture.has_phase(ident::Phase::validation)) {
        std::printf(
            "validation: not run (the held-out motion needs the mechanical values, not fitted here)\n");
      } else if (capture.has_phase(ident::Phase::validation)) {
        const auto result = ident::validate(capture, ident::Phase::validation, identification.model);
        print_validation(result);
        if (result.worst_fit_percent() < settings.min_fit_percent) {
          std::array<char, 96> reason{};
          std::snprintf(reason.data(), reason.size(),
                        "held-out fit %.2f %% is below %.2f %%: the model does not explain the data",
                        result.worst_fit_percent(), settings.min_fit_percent);
          throw ident::Refusal(reason.data());
        }
      }
      std::ofstream out(out_path);
      if (!out) {
        std::fprintf(stderr, "kiwi-ident: cannot write %s\n", out_path.c_str());
        return 1;
      }
      out << ident::format_identified_parameters(identification, capture_path);
      std::printf("fit: wrote %s\n", out_path.c_str());
      return 0;
    }
    if (validate->parsed()) {
      const ident::IdentifiedModel model = ident::load_identified_model(params_path);
      const ident::Phase phase = phase_text == "floor"    ? ident::Phase::floor
                                 : phase_text == "blocks" ? ident::Phase::blocks
                                                          : ident::Phase::validation;
      const auto result = ident::validate(capture, phase, model);
      print_validation(result);
      if (!plot_dir.empty()) {
        plot(result, plot_dir);
      }
      if (result.worst_fit_percent() < threshold) {
        std::printf("validate: worst fit %.2f %% is below %.2f %%\n", result.worst_fit_percent(), threshold);
        return kRefused;
      }
      return 0;
    }
  } catch (const ident::Refusal& refusal) {
    std::printf("refused: %s; nothing written\n", refusal.what());
    return kRefused;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "kiwi-ident: %s\n", error.what());
    return 1;
  }
  return 2;
}

}  // namespace

// Anything the parsers or the libraries throw past run_main ends the program
// with its message, not with std::terminate.
int main(int argc, char** argv) {
  return kiwi::tools::run_reporting_errors("kiwi-ident", run_main, argc, argv, 1);
}
