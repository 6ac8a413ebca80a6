#include "kiwi/ident/report.hpp"

#include <array>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>
#include <utility>

#include "kiwi/ident/capture.hpp"
#include "kiwi/model/parameter_file.hpp"

namespace kiwi::ident {

namespace {
constexpr const char* kElectrical =
    "least squares on the ZOH-discretised electrical equation, electrical phase (wheels lifted, PWM rate)";
constexpr const char* kElectricalQuasiStatic =
    "least squares on the settled electrical equation (samples with the voltage held a tick before), "
    "electrical "
    "phase (wheels lifted, decimated)";
constexpr const char* kBlocks =
    "least squares on the Gaussian-filtered torque balance of the lifted wheel, blocks phase";
constexpr const char* kFloor =
    "least squares on the filtered coupled torque balance (eq. 24 mass matrix + rotating frame), floor phase";
}  // namespace

std::string format_identified_parameters(const Identification& identification,
                                         const std::string& capture_name) {
  std::ostringstream out;
  out.precision(6);
  out << "# Identified by kiwi-ident fit from " << capture_name << "\n";
  out << "# Uncertainties are 1-sigma standard errors of the least-squares fits (delta method for derived "
         "values).\n";
  out << "# Geometry, gear ratio, encoder and electronics are taken from the base parameter file.\n";
  const bool electrical_only = identification.electrical_only;
  if (electrical_only) {
    out << "# Only the electrical phase was fitted (kiwi-ident fit --electrical-only).\n";
  }
  const auto line = [&out](const std::string& name, const Estimate& e, const char* unit, const char* method) {
    out << "# identified," << name << ',' << e.value << ',' << e.standard_error << ',' << unit << ','
        << method << '\n';
  };
  // What the electrical phase cannot give stays the base file's; fitted alone, the file says so.
  const auto mechanical = [&](const std::string& name, const Estimate& e, const char* unit,
                              const char* method, const char* phase) {
    if (electrical_only) {
      out << "# not identified," << name << ',' << e.value << ",," << unit
          << ",the base file's value: only the electrical phase was fitted, the " << phase
          << " phase gives it\n";
    } else {
      line(name, e, unit, method);
    }
  };
  const bool from_file = !identification.electrical_source.empty();
  const std::string taken =
      "from " + identification.electrical_source + " (kiwi-ident fit --electrical-only)";
  if (from_file) {
    out << "# R, L and k_e per motor are those of " << identification.electrical_source
        << "; the blocks and floor phases were fitted with them (kiwi-ident fit --electrical-from).\n";
  }
  const bool decimated = !from_file && is_decimated(identification.electrical_period_s);
  const char* electrical = from_file ? taken.c_str() : (decimated ? kElectricalQuasiStatic : kElectrical);
  for (std::size_t w = 0; w < 3; ++w) {
    const std::string s = "_" + std::to_string(w + 1);
    const auto& m = identification.motors[w];
    line("R" + s, m.resistance_ohm, "Ohm", electrical);
    if (decimated) {
      out << "# not identified,L" << s << ',' << m.inductance_h.value
          << ",,H,the base file's value: the electrical "
          << "phase was recorded every " << identification.electrical_period_s * 1e6
          << " us and the electrical time constant (about L/R) needs the PWM rate (" << kPwmPeriodS * 1e6
          << " us)\n";
    } else {
      line("L" + s, m.inductance_h, "H", electrical);
    }
    line("k_m_e" + s, m.speed_constant_v_s_per_rad, "V*s/rad", electrical);
    line("k_m_t" + s, m.speed_constant_v_s_per_rad, "N*m/A", "equal to k_m_e in SI units");
    mechanical("Theta_Sigma" + s, m.resultant_inertia_kg_m2, "kg*m^2", kBlocks, "blocks");
    mechanical("B_Sigma" + s, m.resultant_damping_nm_s_per_rad, "N*m*s/rad", kBlocks, "blocks");
    if (electrical_only) {
      out << "# Coulomb friction (coulomb" << s << "): not identified, the blocks phase gives it; "
          << "kiwi-ident validate needs it\n";
    } else {
      line("coulomb" + s, m.coulomb_wheel_nm, "N*m", "at the wheel; not a model parameter; blocks phase");
    }
  }
  mechanical("m_r", identification.body.mass_kg, "kg", kFloor, "floor");
  mechanical("Theta_z", identification.body.yaw_inertia_kg_m2, "kg*m^2", kFloor, "floor");
  out << "# R_r is sqrt(2 Theta_z / m_r): the model's body is a cylinder (eq. 22).\n";
  for (const auto& r : identification.regressions) {
    out << "# regression," << r.name << ",rows " << r.rows << ",condition number " << r.condition_number
        << ",residual rms " << r.residual_rms << '\n';
  }
  out << model::format_parameters(identification.model.parameters);
  return out.str();
}

namespace {

// The estimate lines of a file written above, by name: what follows
// "# identified,NAME," or "# not identified,NAME,", and the line's number.
struct StatedLine {
  bool identified = false;
  std::string rest;
  std::size_t number = 0;
};

std::map<std::string, StatedLine> stated_lines(std::istream& input) {
  std::map<std::string, StatedLine> out;
  std::string line;
  for (std::size_t number = 1; std::getline(input, line); ++number) {
    for (const bool identified : {true, false}) {
      const std::string prefix = identified ? "# identified," : "# not identified,";
      if (line.rfind(prefix, 0) == 0) {
        const std::size_t comma = line.find(',', prefix.size());
        if (comma != std::string::npos) {
          out[line.substr(prefix.size(), comma - prefix.size())] = {identified, line.substr(comma + 1),
                                                                    number};
        }
      }
    }
  }
  return out;
}

// NAME's "VALUE,STANDARD_ERROR" from its "# identified" line.
Estimate stated_estimate(const StatedLine& stated, const std::string& name, const std::string& file) {
  Estimate estimate;
  std::istringstream values(stated.rest);
  char comma = 0;
  if (!(values >> estimate.value >> comma >> estimate.standard_error) || comma != ',') {
    throw model::ParameterError(file, stated.number,
                                "expected VALUE,STANDARD_ERROR after '# identified," + name + ",'");
  }
  return estimate;
}

}  // namespace

ElectricalConstants parse_electrical_constants(std::istream& input, const std::string& name,
                                               const model::Parameters& base) {
  std::stringstream text;
  text << input.rdbuf();
  const model::Parameters file = model::parse_parameters(text, name);
  for (const auto& [what, ours, theirs] :
       {std::tuple{"gear ratio", base.gear_ratio, file.gear_ratio},
        std::tuple{"encoder counts per motor revolution", base.electronics.encoder_counts_per_motor_rev,
                   file.electronics.encoder_counts_per_motor_rev}}) {
    if (ours != theirs) {
      throw model::ParameterError(name, 0,
                                  std::string("its ") + what + " (" + std::to_string(theirs) +
                                      ") is not the base file's (" + std::to_string(ours) +
                                      "): identify both with the same base file");
    }
  }
  text.clear();
  text.seekg(0);
  const std::map<std::string, StatedLine> stated = stated_lines(text);
  ElectricalConstants out;
  out.source = name;
  for (std::size_t w = 0; w < 3; ++w) {
    const std::string s = "_" + std::to_string(w + 1);
    if (const auto l = stated.find("L" + s); l != stated.end() && !l->second.identified) {
      throw model::ParameterError(name, l->second.number,
                                  "L" + s +
                                      " is not identified (its electrical phase was recorded slower than "
                                      "the PWM rate): record it with `kiwidrive identify --electrical-only "
                                      "--tick-us 50` on a drive that ticks at 20 kHz");
    }
  }
  for (std::size_t w = 0; w < 3; ++w) {
    const std::string s = "_" + std::to_string(w + 1);
    auto& motor = out.motors[w];
    for (const auto& [field, estimate] :
         {std::pair{"R", &motor.resistance_ohm}, std::pair{"L", &motor.inductance_h},
          std::pair{"k_m_e", &motor.speed_constant_v_s_per_rad}}) {
      const std::string key = field + s;
      const auto found = stated.find(key);
      if (found == stated.end() || !found->second.identified) {
        throw model::ParameterError(
            name, 0,
            "no '# identified," + key + ",...' line: not a file written by kiwi-ident fit --electrical-only");
      }
      *estimate = stated_estimate(found->second, key, name);
    }
  }
  return out;
}

ElectricalConstants load_electrical_constants(const std::string& path, const model::Parameters& base) {
  std::ifstream file(path);
  if (!file) {
    throw model::ParameterError(path, 0, "cannot be read");
  }
  return parse_electrical_constants(file, path, base);
}

IdentifiedModel load_identified_model(const std::string& path) {
  IdentifiedModel model;
  model.parameters = model::load_parameters(path);
  std::ifstream file(path);
  const std::map<std::string, StatedLine> stated = stated_lines(file);
  for (std::size_t w = 0; w < 3; ++w) {
    const std::string key = "coulomb_" + std::to_string(w + 1);
    const auto found = stated.find(key);
    if (found == stated.end() || !found->second.identified) {
      throw model::ParameterError(path, 0,
                                  "no '# identified," + key +
                                      ",...' line: not a file written by kiwi-ident fit of the whole "
                                      "procedure (the Coulomb friction comes from its blocks phase)");
    }
    model.coulomb_wheel_nm[w] = stated_estimate(found->second, key, path).value;
  }
  return model;
}

}  // namespace kiwi::ident
