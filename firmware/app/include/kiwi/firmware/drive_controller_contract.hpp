// What the drive application needs of a controller: the control layer's
// contract (kiwi/control/controller_contract.hpp), and optionally more than
// one gain set, chosen on enable.
#pragma once

#include <concepts>
#include <cstddef>

#include "kiwi/control/controller_contract.hpp"

namespace kiwi::firmware {

using control::ControllerScalar;
using control::DriveControllerContract;

// Controllers with more than one gain set choose one on enable.
template <typename C>
concept HasGainSets = requires(C& c) {
  { c.select_gain_set(std::size_t{}) } -> std::convertible_to<bool>;
};

}  // namespace kiwi::firmware
