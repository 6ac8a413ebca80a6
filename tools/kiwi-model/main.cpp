// kiwi-model: the Kiwi-drive drivetrain model of Raj & Czmerk (2017) on the
// command line. Human-readable output by default, --json for scripts; errors
// go to stderr with exit status 1 (2 for a usage error).
//
// Indices on the command line are 1-based like the paper's: inputs u1..u3,
// outputs y1..y12 = [phi_n1..3, dphi_n1..3, i1..3, xi_dot, eta_dot, omega].
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "command_line.hpp"
#include "eigen_json.hpp"
#include "kiwi/model/analysis.hpp"
#include "kiwi/model/discrete_drivetrain.hpp"
#include "kiwi/model/drivetrain.hpp"
#include "kiwi/model/kinematics.hpp"
#include "kiwi/model/paper_checks.hpp"
#include "kiwi/model/parameter_file.hpp"
#include "tool.hpp"

namespace kiwi::tool {

using namespace kiwi::model;
using kiwi::tools::take_last_values;

UsageError::UsageError(const std::string& what) : std::runtime_error(what) {}

Options::Options(int argc, char** argv, int first, const std::set<std::string>& valued,
                 const std::set<std::string>& flags) {
  // argv[first - 1] (the subcommand) stands in for the program name CLI11 skips.
  CLI::App app{"", std::string("kiwi-model ") + argv[first - 1]};
  std::map<std::string, std::string> values;
  std::map<std::string, CLI::Option*> given;
  for (const std::string& key : valued) {
    given[key] = app.add_option("--" + key, values[key]);
  }
  if (valued.count("params") == 0) {
    given["params"] = app.add_option("--params", values["params"], "parameter file")->option_text("FILE");
  }
  for (const std::string& key : flags) {
    given[key] = app.add_flag("--" + key);
  }
  take_last_values(app);
  try {
    app.parse(argc - first + 1, argv + first - 1);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    std::exit(0);
  } catch (const CLI::ParseError& error) {
    throw UsageError(error.what());
  }
  for (const auto& [key, option] : given) {
    if (option->count() == 0) {
      continue;
    }
    if (flags.count(key) != 0) {
      flags_.insert(key);
    } else {
      values_[key] = values[key];
    }
  }
}

bool Options::has(const std::string& key) const {
  return values_.count(key) != 0 || flags_.count(key) != 0;
}

std::string Options::text(const std::string& key, const std::string& fallback) const {
  const auto found = values_.find(key);
  return found == values_.end() ? fallback : found->second;
}

std::string Options::required(const std::string& key) const {
  if (values_.count(key) == 0) {
    throw UsageError("missing option --" + key);
  }
  return values_.at(key);
}

double Options::number(const std::string& key, double fallback) const {
  if (values_.count(key) == 0) {
    return fallback;
  }
  return parse_number(values_.at(key), "--" + key);
}

double parse_number(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(value)) {
    throw UsageError(what + ": '" + text + "' is not a number");
  }
  return value;
}

std::vector<double> parse_list(const std::string& text, std::size_t count, const std::string& what) {
  std::vector<double> values;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    values.push_back(parse_number(item, what));
  }
  if (values.size() != count) {
    throw UsageError(what + ": expected " + std::to_string(count) + " comma-separated numbers");
  }
  return values;
}

int parse_index(const Options& options, const std::string& key, int count) {
  const double value = parse_number(options.required(key), "--" + key);
  const int index = static_cast<int>(value);
  if (static_cast<double>(index) != value || index < 1 || index > count) {
    throw UsageError("--" + key + " must be an integer from 1 to " + std::to_string(count));
  }
  return index - 1;
}

Parameters load(const Options& options) {
  return load_parameters(options.text("params", KIWI_MODEL_DEFAULT_PARAMS));
}

std::string plot_terminal(const std::string& path) {
  const auto dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  if (ext == "png") {
    return "set terminal pngcairo size 1000,640 font 'DejaVu Sans,11'";
  }
  if (ext == "svg") {
    return "set terminal svg size 1000,640 dynamic font 'DejaVu Sans,11'";
  }
  throw UsageError("plot file must end in .png or .svg: " + path);
}

void run_gnuplot(const std::string& script_path, const std::string& script) {
  {
    std::ofstream out(script_path);
    out << script;
    if (!out) {
      throw std::runtime_error("cannot write " + script_path);
    }
  }
  const std::string command = "gnuplot '" + script_path + "'";
  if (std::system(command.c_str()) != 0) {
    throw std::runtime_error("gnuplot failed on " + script_path);
  }
}

// Titles are drawn with `noenhanced`, so only quotes need care.
std::string gnuplot_escape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    out += c == '\'' ? '"' : c;
  }
  return out;
}

void write_text(const std::string& path, const std::string& content) {
  std::ofstream out(path);
  out << content;
  if (!out) {
    throw std::runtime_error("cannot write " + path);
  }
}

namespace {

void print_matrix(std::ostream& out, const std::string& name, const Eigen::MatrixXd& m) {
  out << name << " (" << m.rows() << "x" << m.cols() << "):\n";
  const Eigen::IOFormat format(6, 0, "  ", "\n", "  [", "]");
  out << m.format(format) << "\n\n";
}

int cmd_matrices(int argc, char** argv) {
  const Options options(argc, argv, 2, {}, {"json"});
  const Parameters p = load(options);
  const auto plant = continuous_state_space<double>(p);
  const Eigen::Matrix3d t_robot = robot_twist_from_wheels_matrix<double>(p.geometry);
  const Eigen::Matrix3d mass = mass_matrix(p);
  if (options.has("json")) {
    std::cout << Json{{"T_robot", json_matrix(t_robot)}, {"M", json_matrix(mass)},
                      {"A", json_matrix(plant.a)},       {"B", json_matrix(plant.b)},
                      {"C", json_matrix(plant.c)},       {"D", json_matrix(plant.d)}}
                     .dump()
              << "\n";
    return 0;
  }
  print_matrix(std::cout, "T_robot [m/s and rad/s per rad/s] (eq. 16)", t_robot);
  print_matrix(std::cout, "M [kg m^2] (eq. 24)", mass);
  print_matrix(std::cout, "A (eq. 34)", plant.a);
  print_matrix(std::cout, "B (eq. 35)", plant.b);
  print_matrix(std::cout, "C (eq. 36)", plant.c);
  print_matrix(std::cout, "D (eq. 37)", plant.d);
  return 0;
}

int cmd_c2d(int argc, char** argv) {
  const Options options(argc, argv, 2, {"ts", "method", "prewarp"}, {"json"});
  const Parameters p = load(options);
  const double ts = parse_number(options.required("ts"), "--ts");
  if (!(ts > 0.0)) {
    throw UsageError("--ts must be positive");
  }
  DiscretizationMethod method = DiscretizationMethod::zoh;
  const std::string method_name = options.text("method", "zoh");
  if (!parse_discretization_method(method_name, method)) {
    throw UsageError("--method must be zoh, foh, tustin, euler or impulse, not '" + method_name + "'");
  }
  const double prewarp = options.number("prewarp", 0.0);
  if (prewarp != 0.0 && method != DiscretizationMethod::tustin) {
    throw UsageError("--prewarp applies to --method tustin only");
  }
  const auto d = discretize_drivetrain(p, ts, method, prewarp);
  if (options.has("json")) {
    std::cout << Json{{"Ad", json_matrix(d.ad)},
                      {"Bd", json_matrix(d.bd)},
                      {"Cd", json_matrix(d.cd)},
                      {"Dd", json_matrix(d.dd)},
                      {"ts", json_number(ts)},
                      {"method", method_name},
                      {"prewarp_rad_s", json_number(prewarp)}}
                     .dump()
              << "\n";
    return 0;
  }
  std::cout << "discrete model, " << method_name << ", Ts = " << ts << " s";
  if (prewarp > 0.0) {
    std::cout << ", pre-warped at " << prewarp << " rad/s";
  }
  std::cout << "\n\n";
  print_matrix(std::cout, "Ad", d.ad);
  print_matrix(std::cout, "Bd", d.bd);
  print_matrix(std::cout, "Cd", d.cd);
  print_matrix(std::cout, "Dd", d.dd);
  return 0;
}

std::string stability_json(Stability s) {
  switch (s) {
    case Stability::asymptotically_stable:
      return "asymptotically_stable";
    case Stability::marginally_stable:
      return "marginally_stable";
    case Stability::unstable:
      return "unstable";
  }
  return "unknown";
}

int cmd_analyze(int argc, char** argv) {
  const Options options(argc, argv, 2, {}, {"json"});
  const Parameters p = load(options);
  const auto plant = to_dynamic(continuous_state_space<double>(p));
  const auto encoders = with_outputs(plant, encoder_outputs());
  const auto encoders_currents = with_outputs(plant, encoder_and_current_outputs());
  const auto ctrb = controllability_staircase(plant.a, plant.b);
  const int obsv_full =
      controllability_staircase(plant.a.transpose(), plant.c.transpose()).controllable_dimension;
  const int obsv_enc =
      controllability_staircase(plant.a.transpose(), encoders.c.transpose()).controllable_dimension;
  const int obsv_enc_cur =
      controllability_staircase(plant.a.transpose(), encoders_currents.c.transpose()).controllable_dimension;
  const int n = static_cast<int>(plant.a.rows());
  const double pbh_ctrb = pbh_controllability_margin(plant.a, plant.b);
  const double pbh_obsv_enc = pbh_controllability_margin(plant.a.transpose(), encoders.c.transpose());
  const auto pole_list = poles(plant.a);
  const auto stab = stability(plant.a);
  const auto taus = time_constants_s(plant.a);
  const Eigen::MatrixXd gain = dc_gain(plant);
  const auto speed_subsystem = with_outputs(plant, {kSpeedIndex, kSpeedIndex + 1, kSpeedIndex + 2});
  const auto zeros = invariant_zeros(speed_subsystem);

  if (options.has("json")) {
    std::cout << Json{{"controllable", ctrb.controllable_dimension == n},
                      {"observable", Json{{"full", obsv_full == n},
                                          {"encoders", obsv_enc == n},
                                          {"encoders_currents", obsv_enc_cur == n}}},
                      {"controllable_dimension", ctrb.controllable_dimension},
                      {"observable_dimension",
                       Json{
                           {"full", obsv_full}, {"encoders", obsv_enc}, {"encoders_currents", obsv_enc_cur}}},
                      {"pbh_margin", Json{{"controllability", json_number(pbh_ctrb)},
                                          {"observability_encoders", json_number(pbh_obsv_enc)}}},
                      {"poles", json_complex_list(pole_list)},
                      {"stability", stability_json(stab)},
                      {"integrators", integrator_count(plant.a)},
                      {"time_constants_s", json_vector(taus)},
                      {"zeros_voltages_to_wheel_speeds", json_complex_list(zeros)},
                      {"dc_gain", json_matrix(gain)}}
                     .dump()
              << "\n";
    return 0;
  }
  std::cout << "states " << n << ", inputs " << plant.b.cols() << ", outputs " << plant.c.rows() << "\n";
  std::cout << "controllable: " << (ctrb.controllable_dimension == n ? "yes" : "no")
            << " (staircase dimension " << ctrb.controllable_dimension << " of " << n << ", PBH margin "
            << pbh_ctrb << ")\n";
  std::cout << "observable, full output: " << (obsv_full == n ? "yes" : "no") << " (" << obsv_full << ")\n";
  std::cout << "observable, encoders only: " << (obsv_enc == n ? "yes" : "no") << " (" << obsv_enc
            << ", PBH margin " << pbh_obsv_enc << ")\n";
  std::cout << "observable, encoders + currents: " << (obsv_enc_cur == n ? "yes" : "no") << " ("
            << obsv_enc_cur << ")\n";
  std::cout << "stability: " << to_string(stab) << ", " << integrator_count(plant.a) << " integrators\n";
  std::cout << "poles [1/s]:\n";
  for (const auto& pole : pole_list) {
    std::cout << "  " << pole.real() << (pole.imag() < 0 ? " - " : " + ") << std::abs(pole.imag()) << "j\n";
  }
  std::cout << "time constants [s]:";
  for (const double tau : taus) {
    std::cout << " " << tau;
  }
  std::cout << "\ninvariant zeros, voltages -> wheel speeds:";
  for (const auto& z : zeros) {
    std::cout << " " << z.real() << (z.imag() < 0 ? "-" : "+") << std::abs(z.imag()) << "j";
  }
  if (zeros.empty()) {
    std::cout << " none";
  }
  std::cout << "\n\n";
  print_matrix(std::cout, "DC gain (inf: output integrates)", gain);
  return 0;
}

int cmd_kinematics(int argc, char** argv) {
  const Options options(argc, argv, 2, {"twist", "wheels"}, {"json"});
  const Parameters p = load(options);
  const bool json = options.has("json");
  if (options.has("twist") == options.has("wheels")) {
    throw UsageError("give exactly one of --twist VXI,VETA,OMEGA or --wheels W1,W2,W3");
  }
  if (options.has("twist")) {
    const auto twist = parse_list(options.required("twist"), 3, "--twist");
    const Eigen::Vector3d wheels =
        wheel_speeds_from_twist_matrix<double>(p.geometry) * Eigen::Vector3d(twist[0], twist[1], twist[2]);
    if (json) {
      std::cout << Json{{"wheel_speeds", json_matrix(wheels.transpose())}}.dump() << "\n";
    } else {
      std::cout << "wheel speeds [rad/s]: " << wheels.transpose() << "\n";
    }
    return 0;
  }
  const auto wheels = parse_list(options.required("wheels"), 3, "--wheels");
  const Eigen::Vector3d twist =
      robot_twist_from_wheels_matrix<double>(p.geometry) * Eigen::Vector3d(wheels[0], wheels[1], wheels[2]);
  if (json) {
    std::cout << Json{{"twist", json_matrix(twist.transpose())}}.dump() << "\n";
  } else {
    std::cout << "body twist: xi_dot " << twist(0) << " m/s, eta_dot " << twist(1) << " m/s, omega "
              << twist(2) << " rad/s\n";
  }
  return 0;
}

int cmd_response(int argc, char** argv, Excitation excitation) {
  const Options options(argc, argv, 2, {"input", "t-end", "dt", "csv", "plot", "outputs"}, {"json"});
  const Parameters p = load(options);
  const auto plant = to_dynamic(continuous_state_space<double>(p));
  const int input = parse_index(options, "input", static_cast<int>(plant.b.cols()));
  double t_end = 0.0;
  double dt = 0.0;
  response_time_axis(p, t_end, dt);
  t_end = options.number("t-end", t_end);
  dt = options.number("dt", std::min(dt, t_end / 1000.0));
  if (!(t_end > 0.0) || !(dt > 0.0) || t_end / dt > 2e6) {
    throw UsageError("need --t-end > 0, --dt > 0 and at most 2e6 samples");
  }
  const auto response = time_response(plant, input, excitation, t_end, dt);
  const std::string kind = excitation == Excitation::step ? "step" : "impulse";
  const auto& names = output_names();

  std::ostringstream csv;
  csv << std::setprecision(12) << "t_s";
  for (const auto& name : names) {
    csv << "," << name;
  }
  csv << "\n";
  for (std::size_t k = 0; k < response.time_s.size(); ++k) {
    csv << response.time_s[k];
    for (Eigen::Index j = 0; j < response.outputs.cols(); ++j) {
      csv << "," << response.outputs(static_cast<Eigen::Index>(k), j);
    }
    csv << "\n";
  }
  const std::string csv_path = options.text("csv", "");
  if (!csv_path.empty()) {
    write_text(csv_path, csv.str());
  }
  if (options.has("plot")) {
    if (csv_path.empty()) {
      throw UsageError("--plot is drawn from the CSV: give --csv FILE too");
    }
    const std::string plot = options.required("plot");
    // Default: the wheel speeds; --outputs 7,8,9 picks others (1-based).
    std::vector<int> columns{4, 5, 6};
    if (options.has("outputs")) {
      columns.clear();
      std::stringstream list(options.required("outputs"));
      std::string item;
      while (std::getline(list, item, ',')) {
        const double v = parse_number(item, "--outputs");
        if (v < 1 || v > 12 || static_cast<int>(v) != v) {
          throw UsageError("--outputs: indices from 1 to 12");
        }
        columns.push_back(static_cast<int>(v));
      }
    }
    std::ostringstream script;
    script << plot_terminal(plot) << "\nset output '" << plot
           << "'\nset datafile separator ','\nset termoption noenhanced\n"
           << "set key autotitle columnhead\nset grid\nset xlabel 't [s]'\n"
           << "set title '" << kind << " response, unit input u" << input + 1 << "'\nplot ";
    for (std::size_t i = 0; i < columns.size(); ++i) {
      const auto j = static_cast<std::size_t>(columns[i] - 1);
      script << (i == 0 ? "" : ", ") << "'" << csv_path << "' using 1:" << columns[i] + 1
             << " with lines lw 2 title '" << gnuplot_escape(names[j]) << " [" << output_units()[j] << "]'";
    }
    script << "\n";
    run_gnuplot(plot + ".gp", script.str());
  }
  if (options.has("json")) {
    Json object{{"input", input + 1}, {"time_s", json_vector(response.time_s)}};
    for (Eigen::Index j = 0; j < response.outputs.cols(); ++j) {
      const Eigen::VectorXd column = response.outputs.col(j);
      object[names[static_cast<std::size_t>(j)]] =
          json_vector(std::vector<double>(column.data(), column.data() + column.size()));
    }
    std::cout << object.dump() << "\n";
  } else if (csv_path.empty()) {
    std::cout << csv.str();
  } else {
    std::cout << kind << " response of u" << input + 1 << ": " << response.time_s.size() << " samples, dt "
              << dt << " s, written to " << csv_path << "\n";
  }
  return 0;
}

int cmd_frequency(int argc, char** argv, bool nyquist) {
  const Options options(argc, argv, 2, {"input", "output", "w-min", "w-max", "points", "csv", "plot"},
                        {"json"});
  const Parameters p = load(options);
  const auto plant = to_dynamic(continuous_state_space<double>(p));
  const int input = parse_index(options, "input", static_cast<int>(plant.b.cols()));
  const int output = parse_index(options, "output", static_cast<int>(plant.c.rows()));
  const double w_min = options.number("w-min", 0.1);
  const double w_max = options.number("w-max", 1e5);
  const double points = options.number("points", 400);
  if (!(points >= 2 && points <= 1e6)) {
    throw UsageError("--points from 2 to 1e6");
  }
  const auto response = frequency_response(plant, output, input, w_min, w_max, static_cast<int>(points));
  std::ostringstream csv;
  csv << std::setprecision(12) << "omega_rad_s,re,im,magnitude_db,phase_deg\n";
  for (std::size_t k = 0; k < response.omega_rad_s.size(); ++k) {
    csv << response.omega_rad_s[k] << "," << response.value[k].real() << "," << response.value[k].imag()
        << "," << response.magnitude_db[k] << "," << response.phase_deg[k] << "\n";
  }
  const std::string csv_path = options.text("csv", "");
  if (!csv_path.empty()) {
    write_text(csv_path, csv.str());
  }
  const std::string pair =
      gnuplot_escape(output_names()[static_cast<std::size_t>(output)]) + " / u" + std::to_string(input + 1);
  if (options.has("plot")) {
    if (csv_path.empty()) {
      throw UsageError("--plot is drawn from the CSV: give --csv FILE too");
    }
    const std::string plot = options.required("plot");
    std::ostringstream script;
    script << plot_terminal(plot) << "\nset output '" << plot << "'\nset datafile separator ','\nset grid\n"
           << "set termoption noenhanced\n";
    if (nyquist) {
      script << "set title 'Nyquist, " << pair << "'\nset xlabel 'Re'\nset ylabel 'Im'\nset size ratio -1\n"
             << "plot '" << csv_path
             << "' every ::1 using 2:3 with lines lw 2 title 'omega > 0', '' every ::1 using "
             << "2:(-$3) with lines dt 2 title 'omega < 0'\n";
    } else {
      script << "set multiplot layout 2,1 title 'Bode, " << pair << "'\nset logscale x\n"
             << "set ylabel 'magnitude [dB]'\nplot '" << csv_path
             << "' every ::1 using 1:4 with lines lw 2 notitle\n"
             << "set ylabel 'phase [deg]'\nset xlabel 'omega [rad/s]'\nplot '" << csv_path
             << "' every ::1 using 1:5 with lines lw 2 notitle\nunset multiplot\n";
    }
    run_gnuplot(plot + ".gp", script.str());
  }
  if (options.has("json")) {
    std::vector<double> re;
    std::vector<double> im;
    for (const auto& v : response.value) {
      re.push_back(v.real());
      im.push_back(v.imag());
    }
    std::cout << Json{{"omega_rad_s", json_vector(response.omega_rad_s)},
                      {"re", json_vector(re)},
                      {"im", json_vector(im)},
                      {"magnitude_db", json_vector(response.magnitude_db)},
                      {"phase_deg", json_vector(response.phase_deg)}}
                     .dump()
              << "\n";
  } else if (csv_path.empty()) {
    std::cout << csv.str();
  } else {
    std::cout << (nyquist ? "Nyquist" : "Bode") << " data of "
              << output_names()[static_cast<std::size_t>(output)] << " / u" << input + 1 << " written to "
              << csv_path << "\n";
  }
  return 0;
}

std::vector<std::pair<int, int>> selected_pairs(const Options& options, const DynamicSystem& plant) {
  std::vector<std::pair<int, int>> pairs;
  const int inputs = static_cast<int>(plant.b.cols());
  const int outputs = static_cast<int>(plant.c.rows());
  const bool one_input = options.has("input");
  const bool one_output = options.has("output");
  for (int j = 0; j < outputs; ++j) {
    for (int k = 0; k < inputs; ++k) {
      if ((!one_input || k == parse_index(options, "input", inputs)) &&
          (!one_output || j == parse_index(options, "output", outputs))) {
        pairs.emplace_back(j, k);
      }
    }
  }
  return pairs;
}

std::string format_polynomial(const std::vector<double>& coefficients) {
  std::ostringstream out;
  out << std::setprecision(6);
  const auto degree = static_cast<int>(coefficients.size()) - 1;
  bool first = true;
  for (int i = 0; i <= degree; ++i) {
    const double c = coefficients[static_cast<std::size_t>(i)];
    if (c == 0.0 && degree > 0) {
      continue;
    }
    out << (first ? "" : (c < 0 ? " - " : " + ")) << (first ? c : std::abs(c));
    const int power = degree - i;
    if (power > 0) {
      out << " s";
      if (power > 1) {
        out << '^' << power;  // streamed, not "^" + to_string: GCC 12 -O3 -Wrestrict false positive
      }
    }
    first = false;
  }
  return first ? "0" : out.str();
}

int cmd_tf(int argc, char** argv, bool zpk_form) {
  const Options options(argc, argv, 2, {"input", "output"}, {"json"});
  const Parameters p = load(options);
  const auto plant = to_dynamic(continuous_state_space<double>(p));
  const auto pairs = selected_pairs(options, plant);
  const bool json = options.has("json");
  Json list = Json::array();
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const auto [output, input] = pairs[i];
    const std::string label =
        output_names()[static_cast<std::size_t>(output)] + " / u" + std::to_string(input + 1);
    Json object{{"output", output + 1}, {"input", input + 1}};
    if (zpk_form) {
      const auto zpk = zero_pole_gain(plant, output, input);
      object["zeros"] = json_complex_list(zpk.zeros);
      object["poles"] = json_complex_list(zpk.poles);
      object["gain"] = json_number(zpk.gain);
      if (!json) {
        std::cout << label << ": gain " << zpk.gain << ", zeros";
        for (const auto& z : zpk.zeros) {
          std::cout << " " << z.real() << (z.imag() < 0 ? "-" : "+") << std::abs(z.imag()) << "j";
        }
        std::cout << (zpk.gain == 0.0 ? " (identically zero)" : "") << "\n";
      }
    } else {
      const auto tf = transfer_function(plant, output, input);
      object["numerator"] = json_vector(tf.numerator);
      object["denominator"] = json_vector(tf.denominator);
      if (!json) {
        std::cout << label << ":\n  num: " << format_polynomial(tf.numerator)
                  << "\n  den: " << format_polynomial(tf.denominator) << "\n";
      }
    }
    list.push_back(object);
  }
  if (json) {
    std::cout << list.dump() << "\n";
  } else if (zpk_form) {
    std::cout << "poles (common to all pairs):";
    for (const auto& pole : poles(plant.a)) {
      std::cout << " " << pole.real() << (pole.imag() < 0 ? "-" : "+") << std::abs(pole.imag()) << "j";
    }
    std::cout << "\n";
  }
  return 0;
}

int cmd_params(int argc, char** argv) {
  const Options options(argc, argv, 2, {}, {});
  std::cout << format_parameters(load(options));
  return 0;
}

void usage(std::ostream& out) {
  out << "usage: kiwi-model COMMAND [--params FILE] [options]\n"
         "  matrices [--json]                         T_robot, M, A, B, C, D\n"
         "  c2d --ts S [--method zoh|foh|tustin|euler|impulse] [--prewarp RAD_S] [--json]\n"
         "  analyze [--json]                          controllability, observability, poles, ...\n"
         "  kinematics --twist VXI,VETA,OMEGA | --wheels W1,W2,W3 [--json]\n"
         "  step|impulse --input K [--t-end T] [--dt DT] [--csv FILE [--plot FILE.png|.svg]\n"
         "               [--outputs J,...]] [--json]\n"
         "  bode|nyquist --input K --output J [--w-min W] [--w-max W] [--points N]\n"
         "               [--csv FILE [--plot FILE.png|.svg]] [--json]\n"
         "  tf|zpk [--input K] [--output J] [--json]\n"
         "  paper --out DIR                           Figures 11-14 and the paper's five checks\n"
         "  params                                    the parameter set in SI units, as CSV\n"
         "Inputs K = 1..3 (u1..u3), outputs J = 1..12 (phi_n1..3, dphi_n1..3, i1..3, xi_dot,\n"
         "eta_dot, omega). Default parameters: "
      << KIWI_MODEL_DEFAULT_PARAMS << "\n";
}

}  // namespace

int run(int argc, char** argv) {
  if (argc < 2) {
    usage(std::cerr);
    return 2;
  }
  const std::string command = argv[1];
  try {
    if (command == "matrices") {
      return cmd_matrices(argc, argv);
    }
    if (command == "c2d") {
      return cmd_c2d(argc, argv);
    }
    if (command == "analyze") {
      return cmd_analyze(argc, argv);
    }
    if (command == "kinematics") {
      return cmd_kinematics(argc, argv);
    }
    if (command == "step") {
      return cmd_response(argc, argv, Excitation::step);
    }
    if (command == "impulse") {
      return cmd_response(argc, argv, Excitation::impulse);
    }
    if (command == "bode") {
      return cmd_frequency(argc, argv, false);
    }
    if (command == "nyquist") {
      return cmd_frequency(argc, argv, true);
    }
    if (command == "tf") {
      return cmd_tf(argc, argv, false);
    }
    if (command == "zpk") {
      return cmd_tf(argc, argv, true);
    }
    if (command == "paper") {
      return cmd_paper(argc, argv);
    }
    if (command == "params") {
      return cmd_params(argc, argv);
    }
    if (command == "--help" || command == "-h" || command == "help") {
      usage(std::cout);
      return 0;
    }
    throw UsageError("unknown command '" + command + "'");
  } catch (const UsageError& error) {
    std::cerr << "kiwi-model " << command << ": " << error.what() << "\n";
    return 2;
  } catch (const std::exception& error) {
    std::cerr << "kiwi-model " << command << ": " << error.what() << "\n";
    return 1;
  }
}

}  // namespace kiwi::tool

int main(int argc, char** argv) {
  return kiwi::tool::run(argc, argv);
}
