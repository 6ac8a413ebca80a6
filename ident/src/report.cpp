#include "kiwi/ident/report.hpp"

#include <fstream>
#include <sstream>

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
  const bool decimated = is_decimated(identification.electrical_period_s);
  const char* electrical = decimated ? kElectricalQuasiStatic : kElectrical;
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

IdentifiedModel load_identified_model(const std::string& path) {
  IdentifiedModel model;
  model.parameters = model::load_parameters(path);
  std::ifstream file(path);
  std::string line;
  std::array<bool, 3> found{};
  while (std::getline(file, line)) {
    for (std::size_t w = 0; w < 3; ++w) {
      const std::string prefix = "# identified,coulomb_" + std::to_string(w + 1) + ",";
      if (line.rfind(prefix, 0) == 0) {
        model.coulomb_wheel_nm[w] = std::stod(line.substr(prefix.size()));
        found[w] = true;
      }
    }
  }
  for (std::size_t w = 0; w < 3; ++w) {
    if (!found[w]) {
      throw model::ParameterError(path, 0,
                                  "no '# identified,coulomb_" + std::to_string(w + 1) +
                                      ",...' line: not a file written by kiwi-ident fit of the whole "
                                      "procedure (the Coulomb friction comes from its blocks phase)");
    }
  }
  return model;
}

}  // namespace kiwi::ident
