// Mathematical constants shared by the model, the tools and the tests.
#pragma once

#include <numbers>

namespace kiwi::model {

inline constexpr double kPi = std::numbers::pi;

}  // namespace kiwi::model
