#include "kiwi/model/parameter_file.hpp"

#include <Eigen/Dense>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string_view>
#include <vector>

#include "kiwi/model/constants.hpp"
#include "kiwi/model/kinematics.hpp"

namespace kiwi::model {

ParameterError::ParameterError(const std::string& file, std::size_t line, const std::string& reason)
    : std::runtime_error(file + ":" + std::to_string(line) + ": " + reason),
      file_(file),
      line_(line),
      reason_(reason) {}

namespace {

// si = value * multiply / divide, kept as two factors so that the degree and
// rpm conversions round exactly like builtin_parameters.hpp.
struct Unit {
  std::string_view name;
  double multiply;
  double divide;
};

enum class Dimension {
  length,
  angle,
  mass,
  acceleration,
  inductance,
  resistance,
  torque_constant,
  speed_constant,
  inertia,
  damping,
  ratio,
  counts,
  current,
  voltage,
  angular_speed,
};

std::vector<Unit> units_of(Dimension dimension) {
  constexpr double kRpm = 2.0 * kPi / 60.0;
  switch (dimension) {
    case Dimension::length:
      return {{"m", 1.0, 1.0}, {"cm", 1.0, 100.0}, {"mm", 1.0, 1000.0}};
    case Dimension::angle:
      return {{"deg", kPi, 180.0}, {"rad", 1.0, 1.0}};
    case Dimension::mass:
      return {{"kg", 1.0, 1.0}, {"g", 1.0, 1000.0}};
    case Dimension::acceleration:
      return {{"m/s^2", 1.0, 1.0}};
    case Dimension::inductance:
      return {{"H", 1.0, 1.0}, {"mH", 1.0, 1e3}, {"uH", 1.0, 1e6}};
    case Dimension::resistance:
      return {{"Ohm", 1.0, 1.0}, {"ohm", 1.0, 1.0}, {"mOhm", 1.0, 1e3}};
    case Dimension::torque_constant:
      return {{"N*m/A", 1.0, 1.0}, {"Nm/A", 1.0, 1.0}, {"mNm/A", 1.0, 1e3}};
    case Dimension::speed_constant:
      return {{"V*s/rad", 1.0, 1.0},
              {"Vs/rad", 1.0, 1.0},
              {"V/(rad/s)", 1.0, 1.0},
              {"V/rpm", 1.0, kRpm},
              {"mV/rpm", 1.0, 1e3 * kRpm}};
    case Dimension::inertia:
      return {{"kg*m^2", 1.0, 1.0}, {"kgm^2", 1.0, 1.0}, {"g*cm^2", 1.0, 1e7}};
    case Dimension::damping:
      return {{"N*m*s/rad", 1.0, 1.0}, {"Nms/rad", 1.0, 1.0}, {"kg*m^2/s", 1.0, 1.0}, {"kgm^2/s", 1.0, 1.0}};
    case Dimension::ratio:
      return {{"1", 1.0, 1.0}, {"-", 1.0, 1.0}};
    case Dimension::counts:
      return {{"counts", 1.0, 1.0}};
    case Dimension::current:
      return {{"A", 1.0, 1.0}, {"mA", 1.0, 1e3}};
    case Dimension::voltage:
      return {{"V", 1.0, 1.0}};
    case Dimension::angular_speed:
      return {{"rad/s", 1.0, 1.0}, {"rpm", kRpm, 1.0}};
  }
  return {};
}

enum class Bound { positive, non_negative };

struct Spec {
  std::string_view name;
  Dimension dimension;
  bool per_motor;
  bool required;
  Bound bound;
};

// Table A1 names in ASCII, plus what the observer and firmware need.
const std::array kSpecs{
    Spec{"l", Dimension::length, false, true, Bound::positive},
    Spec{"beta", Dimension::angle, false, true, Bound::positive},
    Spec{"r", Dimension::length, false, true, Bound::positive},
    Spec{"m_r", Dimension::mass, false, true, Bound::positive},
    Spec{"R_r", Dimension::length, false, true, Bound::positive},
    Spec{"h_r", Dimension::length, false, true, Bound::positive},
    Spec{"m_wheel", Dimension::mass, false, true, Bound::non_negative},
    Spec{"g", Dimension::acceleration, false, false, Bound::positive},  // not used by the model
    Spec{"L", Dimension::inductance, true, true, Bound::positive},
    Spec{"R", Dimension::resistance, true, true, Bound::positive},
    Spec{"k_m_t", Dimension::torque_constant, true, true, Bound::positive},
    Spec{"k_m_e", Dimension::speed_constant, true, true, Bound::positive},
    // Θ_Σ and B_Σ in the paper's convention, or the motor-side Θ_m and B_m
    // they are converted from (Θ_Σ = Θ_m / n, B_Σ = B_m / n; drivetrain.hpp).
    Spec{"Theta_Sigma", Dimension::inertia, true, false, Bound::positive},
    Spec{"B_Sigma", Dimension::damping, true, false, Bound::non_negative},
    Spec{"Theta_m", Dimension::inertia, true, false, Bound::positive},
    Spec{"B_m", Dimension::damping, true, false, Bound::non_negative},
    Spec{"n_1", Dimension::ratio, false, true, Bound::positive},
    Spec{"n_2", Dimension::ratio, false, false, Bound::positive},
    Spec{"encoder_counts_per_motor_rev", Dimension::counts, false, true, Bound::positive},
    Spec{"current_noise", Dimension::current, false, true, Bound::non_negative},
    Spec{"bus_voltage", Dimension::voltage, false, true, Bound::positive},
    Spec{"current_limit", Dimension::current, false, true, Bound::positive},
    Spec{"wheel_speed_limit", Dimension::angular_speed, false, true, Bound::positive},
};

struct Value {
  double si = 0.0;
  std::size_t line = 0;
};

// One parameter's values: for all motors at once, or per motor.
struct Slot {
  std::optional<Value> all;
  std::array<std::optional<Value>, kWheelCount> motor;
};

std::string trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) {
    return {};
  }
  const auto last = text.find_last_not_of(" \t\r\n");
  return std::string(text.substr(first, last - first + 1));
}

// Splits one CSV record; double quotes protect commas ("" is a quote).
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  for (auto& field : fields) {
    field = trim(field);
  }
  return fields;
}

std::string unit_list(Dimension dimension) {
  std::string text;
  for (const auto& unit : units_of(dimension)) {
    text += text.empty() ? "" : ", ";
    text += unit.name;
  }
  return text;
}

std::string known_names() {
  std::string text;
  for (const auto& spec : kSpecs) {
    text += text.empty() ? "" : ", ";
    text += spec.name;
    if (spec.per_motor) {
      text += "[_1.._3]";
    }
  }
  return text;
}

class Parser {
 public:
  explicit Parser(std::string file) : file_(std::move(file)) {}

  Parameters parse(std::istream& input) {
    std::string line;
    bool header_seen = false;
    while (std::getline(input, line)) {
      ++line_number_;
      const std::string content = trim(line);
      if (content.empty() || content.front() == '#') {
        continue;
      }
      const auto fields = split_csv(content);
      if (!header_seen) {
        check_header(fields);
        header_seen = true;
        continue;
      }
      parse_row(fields);
    }
    if (!header_seen) {
      fail(line_number_, "empty file: expected the header 'name,value,unit,description'");
    }
    return build();
  }

 private:
  [[noreturn]] void fail(std::size_t line, const std::string& reason) const {
    throw ParameterError(file_, line, reason);
  }

  void check_header(const std::vector<std::string>& fields) const {
    const std::array<std::string_view, 4> expected{"name", "value", "unit", "description"};
    bool ok = fields.size() >= 3 && fields.size() <= 4;
    for (std::size_t i = 0; ok && i < fields.size(); ++i) {
      ok = fields[i] == expected[i];
    }
    if (!ok) {
      fail(line_number_, "expected the header 'name,value,unit,description'");
    }
  }

  void parse_row(const std::vector<std::string>& fields) {
    if (fields.size() < 3) {
      fail(line_number_,
           "expected 'name,value,unit,description', got " + std::to_string(fields.size()) + " field(s)");
    }
    const std::string& name = fields[0];
    const auto [spec, motor] = find_spec(name);
    const double value = parse_number(name, fields[1]);
    const double si = convert(*spec, name, value, fields[2]);
    check_bound(*spec, name, si);

    Slot& slot = slots_[std::string(spec->name)];
    const Value entry{si, line_number_};
    if (motor) {
      if (slot.all) {
        fail(line_number_, "'" + name + "' given per motor, but '" + std::string(spec->name) +
                               "' was already given for all motors on line " +
                               std::to_string(slot.all->line));
      }
      auto& target = slot.motor[*motor];
      if (target) {
        fail(line_number_,
             "duplicate parameter '" + name + "' (first on line " + std::to_string(target->line) + ")");
      }
      target = entry;
    } else {
      if (slot.all) {
        fail(line_number_,
             "duplicate parameter '" + name + "' (first on line " + std::to_string(slot.all->line) + ")");
      }
      for (const auto& per_motor : slot.motor) {
        if (per_motor) {
          fail(line_number_, "'" + name + "' given for all motors, but also per motor on line " +
                                 std::to_string(per_motor->line));
        }
      }
      slot.all = entry;
    }
  }

  std::pair<const Spec*, std::optional<std::size_t>> find_spec(const std::string& name) const {
    if (name.empty()) {
      fail(line_number_, "missing parameter name");
    }
    for (const auto& spec : kSpecs) {
      if (name == spec.name) {
        return {&spec, std::nullopt};
      }
      // Per-motor form: <name>_<1..3>.
      if (spec.per_motor && name.size() == spec.name.size() + 2 &&
          name.compare(0, spec.name.size(), spec.name) == 0 && name[spec.name.size()] == '_' &&
          name.back() >= '1' && name.back() < static_cast<char>('1' + static_cast<int>(kWheelCount))) {
        return {&spec, static_cast<std::size_t>(name.back() - '1')};
      }
    }
    fail(line_number_, "unknown parameter '" + name + "' (known: " + known_names() + ")");
  }

  double parse_number(const std::string& name, const std::string& text) const {
    if (text.empty()) {
      fail(line_number_, "missing value for '" + name + "'");
    }
    char* end = nullptr;
    errno = 0;
    const double value = std::strtod(text.c_str(), &end);
    if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(value)) {
      fail(line_number_, "value '" + text + "' of '" + name + "' is not a finite number");
    }
    return value;
  }

  double convert(const Spec& spec, const std::string& name, double value,
                 const std::string& unit_name) const {
    if (unit_name.empty()) {
      fail(line_number_,
           "missing unit for '" + name + "' (expected one of: " + unit_list(spec.dimension) + ")");
    }
    for (const auto& unit : units_of(spec.dimension)) {
      if (unit_name == unit.name) {
        return value * unit.multiply / unit.divide;
      }
    }
    fail(line_number_, "unknown unit '" + unit_name + "' for '" + name +
                           "' (expected one of: " + unit_list(spec.dimension) + ")");
  }

  void check_bound(const Spec& spec, const std::string& name, double si) const {
    if (spec.bound == Bound::positive && !(si > 0.0)) {
      fail(line_number_, "non-physical value for '" + name + "': must be positive");
    }
    if (spec.bound == Bound::non_negative && si < 0.0) {
      fail(line_number_, "non-physical value for '" + name + "': must not be negative");
    }
  }

  const Slot* slot(std::string_view name) const {
    const auto found = slots_.find(std::string(name));
    return found == slots_.end() ? nullptr : &found->second;
  }

  bool given(std::string_view name) const { return slot(name) != nullptr; }

  Value scalar(std::string_view name) const {
    const Slot* s = slot(name);
    if (s == nullptr || !s->all) {
      fail(line_number_, "missing parameter '" + std::string(name) + "'");
    }
    return *s->all;
  }

  Value for_motor(std::string_view name, std::size_t motor) const {
    const Slot* s = slot(name);
    if (s == nullptr) {
      fail(line_number_, "missing parameter '" + std::string(name) + "' (give it once or as " +
                             std::string(name) + "_1.." + std::string(name) + "_3)");
    }
    if (s->all) {
      return *s->all;
    }
    if (!s->motor[motor]) {
      fail(line_number_, "missing parameter '" + std::string(name) + "_" + std::to_string(motor + 1) + "'");
    }
    return *s->motor[motor];
  }

  // Θ_Σ (paper convention) directly, or converted from the motor side.
  double resultant(std::string_view paper_name, std::string_view motor_name, std::size_t motor,
                   double ratio) const {
    const bool paper = given(paper_name);
    const bool motor_side = given(motor_name);
    if (paper && motor_side) {
      const std::size_t line = std::max(for_motor(paper_name, motor).line, for_motor(motor_name, motor).line);
      fail(line, "give '" + std::string(paper_name) + "' or '" + std::string(motor_name) + "', not both");
    }
    if (!paper && !motor_side) {
      fail(line_number_, "missing parameter '" + std::string(paper_name) + "' (or the motor-side '" +
                             std::string(motor_name) + "')");
    }
    return paper ? for_motor(paper_name, motor).si : for_motor(motor_name, motor).si / ratio;
  }

  Parameters build() const {
    for (const auto& spec : kSpecs) {
      if (spec.required && !given(spec.name)) {
        fail(line_number_, "missing parameter '" + std::string(spec.name) + "'");
      }
    }
    Parameters p;
    p.geometry = Geometry{scalar("l").si, scalar("beta").si, scalar("r").si};
    p.body = Body{scalar("m_r").si, scalar("R_r").si, scalar("h_r").si, scalar("m_wheel").si};
    p.gear_ratio = scalar("n_1").si;
    if (given("n_2")) {
      p.gear_ratio *= scalar("n_2").si;
    }
    for (std::size_t i = 0; i < kWheelCount; ++i) {
      auto& motor = p.motors[i];
      motor.inductance_h = for_motor("L", i).si;
      motor.resistance_ohm = for_motor("R", i).si;
      motor.torque_constant_nm_per_a = for_motor("k_m_t", i).si;
      motor.speed_constant_v_s_per_rad = for_motor("k_m_e", i).si;
      motor.resultant_inertia_kg_m2 = resultant("Theta_Sigma", "Theta_m", i, p.gear_ratio);
      motor.resultant_damping_nm_s_per_rad = resultant("B_Sigma", "B_m", i, p.gear_ratio);
    }
    p.electronics = DriveElectronics{scalar("encoder_counts_per_motor_rev").si, scalar("current_noise").si,
                                     scalar("bus_voltage").si, scalar("current_limit").si,
                                     scalar("wheel_speed_limit").si};
    check_geometry(p.geometry);
    return p;
  }

  void check_geometry(const Geometry& geometry) const {
    const Eigen::Matrix3d j_inv = wheel_speeds_from_twist_matrix<double>(geometry);
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(j_inv);
    const double ratio = svd.singularValues()(2) / svd.singularValues()(0);
    if (!(ratio > 1e-9)) {
      fail(scalar("beta").line,
           "singular geometry: with beta = " + std::to_string(geometry.half_angle_rad * 180.0 / kPi) +
               " deg the wheels cannot produce every body twist");
    }
  }

  std::string file_;
  std::size_t line_number_ = 0;
  std::map<std::string, Slot, std::less<>> slots_;
};

}  // namespace

Parameters parse_parameters(std::istream& input, const std::string& name_for_messages) {
  return Parser(name_for_messages).parse(input);
}

Parameters load_parameters(const std::string& path) {
  std::ifstream file(path);
  if (!file) {
    throw ParameterError(path, 0, "cannot open the parameter file");
  }
  return parse_parameters(file, path);
}

std::string format_parameters(const Parameters& parameters) {
  const Parameters& p = parameters;
  std::ostringstream out;
  out.precision(17);
  out << "name,value,unit,description\n";
  const auto row = [&out](const std::string& name, double value, std::string_view unit,
                          std::string_view what) {
    out << name << ',' << value << ',' << unit << ',' << what << '\n';
  };
  row("l", p.geometry.pitch_radius_m, "m", "pitch radius");
  row("beta", p.geometry.half_angle_rad, "rad", "half angle between shafts");
  row("r", p.geometry.wheel_radius_m, "m", "wheel radius");
  row("m_r", p.body.mass_kg, "kg", "robot mass");
  row("R_r", p.body.radius_m, "m", "robot radius");
  row("h_r", p.body.height_m, "m", "robot height");
  row("m_wheel", p.body.wheel_mass_kg, "kg", "wheel mass");
  for (std::size_t i = 0; i < kWheelCount; ++i) {
    // Appended, not "_" + std::to_string(): GCC 12 at -O3 flags operator+(const
    // char*, string&&) with a -Wrestrict false positive (GCC bug 105329).
    std::string suffix = "_";
    suffix += std::to_string(i + 1);
    const auto& m = p.motors[i];
    row("L" + suffix, m.inductance_h, "H", "inductance");
    row("R" + suffix, m.resistance_ohm, "Ohm", "resistance");
    row("k_m_t" + suffix, m.torque_constant_nm_per_a, "N*m/A", "torque constant");
    row("k_m_e" + suffix, m.speed_constant_v_s_per_rad, "V*s/rad", "speed constant");
    row("Theta_Sigma" + suffix, m.resultant_inertia_kg_m2, "kg*m^2", "resultant inertia (paper convention)");
    row("B_Sigma" + suffix, m.resultant_damping_nm_s_per_rad, "N*m*s/rad",
        "resultant damping (paper convention)");
  }
  row("n_1", p.gear_ratio, "1", "overall gear ratio wheel/motor");
  row("encoder_counts_per_motor_rev", p.electronics.encoder_counts_per_motor_rev, "counts", "encoder counts");
  row("current_noise", p.electronics.current_noise_a, "A", "current-sense noise (1 sigma)");
  row("bus_voltage", p.electronics.bus_voltage_v, "V", "bus voltage");
  row("current_limit", p.electronics.current_limit_a, "A", "current limit");
  row("wheel_speed_limit", p.electronics.wheel_speed_limit_rad_s, "rad/s", "wheel speed limit");
  return out.str();
}

}  // namespace kiwi::model
