#include "kiwi/model/discrete_drivetrain.hpp"

#include "kiwi/model/drivetrain.hpp"

namespace kiwi::model {

DiscreteModel<double> discretize_drivetrain(const Parameters& p, double ts_s, DiscretizationMethod method,
                                            double prewarp_rad_s) {
  return discretize(continuous_state_space<double>(p), ts_s, method, prewarp_rad_s);
}

}  // namespace kiwi::model
