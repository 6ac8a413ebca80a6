// The drivetrain's discrete model in double, for host programs and the design
// code. Compiled once (model/src/discrete_drivetrain.cpp, kiwi_model_params):
// discretize() instantiates the matrix exponential for every method's
// augmented size, about 20 s of compile time in each file that calls it.
#pragma once

#include "kiwi/model/discretization.hpp"
#include "kiwi/model/parameters.hpp"

namespace kiwi::model {

// `prewarp_rad_s` is used by tustin only; 0 means no pre-warping.
DiscreteModel<double> discretize_drivetrain(const Parameters& p, double ts_s,
                                            DiscretizationMethod method = DiscretizationMethod::zoh,
                                            double prewarp_rad_s = 0.0);

}  // namespace kiwi::model
