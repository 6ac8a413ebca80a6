// Replays measured voltages through an identified model (eqs. 29-37 plus the
// Coulomb friction and rotating-frame load the fit also uses): what
// validation compares with the measurement.
#pragma once

#include <array>
#include <vector>

#include "kiwi/ident/identification.hpp"

namespace kiwi::ident {

struct Prediction {
  std::vector<std::array<double, 3>> current_a;         // as the capture records it (capture.hpp)
  std::vector<std::array<double, 3>> mean_speed_rad_s;  // over the tick before, as the encoder sees it
};

// bodyless: the wheels lifted (no body inertia).
Prediction predict(const IdentifiedModel& model, const std::vector<std::array<double, 3>>& voltage_v,
                   double period_s, bool bodyless);

}  // namespace kiwi::ident
