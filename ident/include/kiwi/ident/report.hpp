// The identified parameter file: model/params format (parse_parameters reads
// it), headed by comment lines that say how each value was identified and its
// standard error, one machine-readable line per estimate:
//   # identified,NAME,VALUE,STANDARD_ERROR,UNIT,METHOD
// The Coulomb friction, which the model's parameter set has no row for, is
// carried in these lines (coulomb_N) for validation to read back.
#pragma once

#include <istream>
#include <string>

#include "kiwi/ident/identification.hpp"

namespace kiwi::ident {

std::string format_identified_parameters(const Identification& identification,
                                         const std::string& capture_name);

// The parameters and the Coulomb friction of a file written above.
IdentifiedModel load_identified_model(const std::string& path);

// R, L, k_e and their standard errors from a file written above by `fit
// --electrical-only` at the PWM rate. Refused (model::ParameterError, with
// the line) when an L was not identified or the file has another gear ratio
// or encoder than `base`.
ElectricalConstants parse_electrical_constants(std::istream& input, const std::string& name,
                                               const model::Parameters& base);
ElectricalConstants load_electrical_constants(const std::string& path, const model::Parameters& base);

}  // namespace kiwi::ident
