#include "kiwi/control/gain_file.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

namespace kiwi::control {

namespace {

template <typename Field>
std::size_t size_of(const Field& field) {
  if constexpr (std::is_arithmetic_v<std::remove_cvref_t<Field>>) {
    return 1;
  } else {
    return static_cast<std::size_t>(field.size());
  }
}

template <typename Field, typename F>
void for_each_value(Field& field, F&& f) {
  if constexpr (std::is_arithmetic_v<std::remove_cvref_t<Field>>) {
    f(field);
  } else {
    for (Eigen::Index r = 0; r < field.rows(); ++r) {
      for (Eigen::Index c = 0; c < field.cols(); ++c) {
        f(field(r, c));
      }
    }
  }
}

std::string number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

}  // namespace

std::string format_gain_file(const ControllerGains<double>& gains, const std::string& comment) {
  std::ostringstream s;
  s << "# kiwidrive gain set (kiwi-gains). " << comment << "\n";
  visit_fields(gains, [&s](const char* name, const auto& field) {
    s << name;
    for_each_value(field, [&s](double v) { s << ' ' << number(v); });
    s << '\n';
  });
  return s.str();
}

ControllerGains<double> parse_gain_file(const std::string& text, const std::string& file) {
  std::map<std::string, std::pair<std::size_t, std::vector<double>>> rows;
  std::istringstream in(text);
  std::string line;
  std::size_t line_number = 0;
  auto fail = [&file](std::size_t at, const std::string& why) {
    throw GainFileError(file + ":" + std::to_string(at) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++line_number;
    const auto hash = line.find('#');
    if (hash != std::string::npos) {
      line.erase(hash);
    }
    std::istringstream fields(line);
    std::string name;
    if (!(fields >> name)) {
      continue;
    }
    std::vector<double> values;
    std::string token;
    while (fields >> token) {
      std::size_t used = 0;
      double v = 0.0;
      try {
        v = std::stod(token, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != token.size() || !std::isfinite(v)) {
        std::string problem = "'";
        problem.append(token).append("' is not a finite number (field ").append(name).append(")");
        fail(line_number, problem);
      }
      values.push_back(v);
    }
    if (rows.count(name) != 0) {
      fail(line_number,
           "field " + name + " given twice (first on line " + std::to_string(rows[name].first) + ")");
    }
    rows[name] = {line_number, values};
  }
  ControllerGains<double> gains;
  std::size_t known = 0;
  visit_fields(gains, [&](const char* name, auto& field) {
    const auto it = rows.find(name);
    if (it == rows.end()) {
      fail(line_number, std::string("field ") + name + " missing");
    }
    ++known;
    // Named references, not structured bindings: clang 14 (clang-tidy) cannot
    // capture bindings in the lambda below.
    const std::size_t at = it->second.first;
    const std::vector<double>& values = it->second.second;
    if (values.size() != size_of(field)) {
      fail(at, std::string("field ") + name + " needs " + std::to_string(size_of(field)) + " values, has " +
                   std::to_string(values.size()));
    }
    std::size_t k = 0;
    for_each_value(field, [&](auto& v) { v = values[k++]; });
  });
  if (known != rows.size()) {
    for (const auto& row : rows) {
      const std::string& name = row.first;
      bool found = false;
      visit_fields(gains, [&](const char* field_name, const auto&) { found = found || name == field_name; });
      if (!found) {
        fail(row.second.first, "unknown field " + name);
      }
    }
  }
  return gains;
}

ControllerGains<double> load_gain_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw GainFileError(path + ":0: cannot open the gain file");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_gain_file(text.str(), path);
}

namespace {

template <int R, int C>
void put_fixed_matrix(std::ostringstream& s, const char* name, const fixed::FixedMatrix<R, C>& m) {
  s << "      ." << name << " = {{{";
  for (int r = 0; r < R; ++r) {
    s << (r ? ", " : "") << "{{";
    for (int c = 0; c < C; ++c) {
      s << (c ? ", " : "") << m.entry[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
    }
    s << "}}";
  }
  s << "}}, {{";
  for (int r = 0; r < R; ++r) {
    s << (r ? ", " : "") << static_cast<int>(m.shift[static_cast<std::size_t>(r)]);
  }
  s << "}}},\n";
}

void put_scalar(std::ostringstream& s, const char* name, const fixed::FixedScalar& v) {
  s << "      ." << name << " = {" << v.value << ", " << static_cast<int>(v.shift) << "},\n";
}

}  // namespace

std::string generate_gain_header(const std::string& identifier, const std::string& source_description,
                                 const ControllerGains<double>& gains, const FixedGains& f) {
  std::ostringstream s;
  s << "// Generated by kiwi-gains from " << source_description
    << ". Do not edit: the build regenerates it.\n"
    << "#pragma once\n\n#include <array>\n#include <cstdint>\n\n"
    << "#include \"kiwi/control/drive_gains.hpp\"\n#include \"kiwi/control/fixed_point_controller.hpp\"\n\n"
    << "namespace kiwi::control::gains::" << identifier << " {\n\n";
  std::vector<double> packed;
  visit_fields(gains, [&packed](const char*, const auto& field) {
    for_each_value(field, [&packed](double v) { packed.push_back(v); });
  });
  s << "inline constexpr std::array<float, " << packed.size() << "> kPackedFloat{{\n";
  for (std::size_t k = 0; k < packed.size(); ++k) {
    char buffer[40];
    std::snprintf(buffer, sizeof buffer, "%.9ef", packed[k]);
    s << (k % 4 == 0 ? "    " : " ") << buffer << (k + 1 < packed.size() ? "," : "")
      << (k % 4 == 3 ? "\n" : "");
  }
  s << "}};\n\n";
  s << "// Float gains (Cortex-M4F); double for host comparisons.\n"
    << "inline ControllerGains<float> float_gains() { return "
       "unpack_controller_gains<float>(kPackedFloat.data()); }\n\n";
  const FixedFormat& fm = f.format;
  s << "inline constexpr FixedGains kFixed{\n"
    << "      .format = {" << int{fm.angle_bits} << ", " << int{fm.speed_bits} << ", " << int{fm.current_bits}
    << ", " << int{fm.voltage_bits} << ", " << int{fm.integrator_bits} << ", " << int{fm.twist_bits} << ", "
    << int{fm.wheel_accel_bits} << ", " << int{fm.force_bits} << "},\n";
  put_fixed_matrix(s, "predict", f.predict);
  put_fixed_matrix(s, "predict_angle", f.predict_angle);
  put_fixed_matrix(s, "observer_gain", f.observer_gain);
  put_fixed_matrix(s, "observer_gain_angles", f.observer_gain_angles);
  put_fixed_matrix(s, "feedback", f.feedback);
  put_fixed_matrix(s, "wheel_speeds_from_twist", f.wheel_speeds_from_twist);
  put_fixed_matrix(s, "wheel_accels_from_twist", f.wheel_accels_from_twist);
  put_fixed_matrix(s, "current_ref", f.current_ref);
  put_fixed_matrix(s, "voltage_ff", f.voltage_ff);
  put_fixed_matrix(s, "twist_from_wheel_speeds", f.twist_from_wheel_speeds);
  put_fixed_matrix(s, "back_emf", f.back_emf);
  s << "      .drive_limit = {{" << f.drive_limit[0] << ", " << f.drive_limit[1] << ", " << f.drive_limit[2]
    << "}},\n";
  put_scalar(s, "integrator_step", f.integrator_step);
  put_scalar(s, "integrator_from_angle", f.integrator_from_angle);
  put_scalar(s, "twist_step", f.twist_step);
  put_scalar(s, "weighted_from_rad_s", f.weighted_from_rad_s);
  put_scalar(s, "force_from_twist_product", f.force_from_twist_product);
  put_scalar(s, "radians_per_count", f.radians_per_count);
  s << "      .integrator_limit = " << f.integrator_limit
    << ",\n      .wheel_speed_limit = " << f.wheel_speed_limit << ",\n      .accel_limit = " << f.accel_limit
    << ",\n      .jerk_limit = " << f.jerk_limit << ",\n      .jerk_per_tick = " << f.jerk_per_tick
    << ",\n      .shaping = " << (f.shaping ? "true" : "false") << "};\n\n";
  s << "inline constexpr double kControlPeriodS = " << number(gains.mimo.ts_s) << ";\n\n";
  s << "}  // namespace kiwi::control::gains::" << identifier << "\n";
  return s.str();
}

}  // namespace kiwi::control
