// Which gains the controller runs: one of its compiled-in sets, or the set
// uploaded over CAN (gain_sets.hpp). The choice is made only at rest, before
// enabling.
#pragma once

#include <cstddef>
#include <memory>
#include <type_traits>

#include "kiwi/control/drive_gains.hpp"
#include "kiwi/firmware/drive_controller_contract.hpp"
#include "kiwi/firmware/gain_upload.hpp"
#include "kiwi/firmware/winding_constants.hpp"

namespace kiwi::firmware {

template <DriveControllerContract Controller>
class GainSelector {
 public:
  using Scalar = ControllerScalar<Controller>;
  // A controller built from ControllerGains can run an uploaded gain set.
  static constexpr bool kTakesUploadedGains =
      std::is_constructible_v<Controller, const control::ControllerGains<Scalar>&> &&
      std::is_copy_assignable_v<Controller>;

  // `compiled`: the controller as the composition root built it, to go back
  // to from an uploaded set.
  explicit GainSelector(const Controller& compiled)
      : compiled_(copy_of(compiled)), uploaded_(copy_of(compiled)) {}

  // The controller of the uploaded set, built once (at start and after a
  // commit, in the main loop), so an enable onto it is one copy.
  void take(const control::ControllerGains<Scalar>& gains) {
    if constexpr (kTakesUploadedGains) {
      // Built in place: a temporary would add a whole controller to the main
      // loop's frame, on a stack the tick interrupt shares (CCM on the G474).
      std::destroy_at(&uploaded_);
      std::construct_at(&uploaded_, gains);
      uploaded_winding_ = winding_constants_from(gains.mimo);
    }
  }

  // Puts `controller` on `gain_set`; false if it has no such set.
  // `have_uploaded`: take() has been given the stored set.
  bool select(Controller& controller, std::size_t gain_set, bool have_uploaded) {
    if (gain_set == GainUpload::kSlot) {
      if constexpr (kTakesUploadedGains) {
        if (!have_uploaded) {
          return false;
        }
        controller = uploaded_;
        running_uploaded_ = true;
        return true;
      } else {
        return false;  // this controller takes no uploaded gains
      }
    }
    if constexpr (kTakesUploadedGains) {
      if (running_uploaded_) {
        controller = compiled_;
        running_uploaded_ = false;
      }
    }
    if constexpr (HasGainSets<Controller>) {
      return controller.select_gain_set(gain_set);
    } else {
      return gain_set == 0;  // this controller has one compiled-in gain set
    }
  }

  // Whether the controller runs the uploaded set (since the last selection).
  [[nodiscard]] bool running_uploaded() const { return running_uploaded_; }
  // The motor constants the uploaded set was designed with (zero before take()).
  [[nodiscard]] const WindingConstants& uploaded_winding() const { return uploaded_winding_; }

 private:
  struct Nothing {};
  using ControllerCopy = std::conditional_t<kTakesUploadedGains, Controller, Nothing>;
  static ControllerCopy copy_of(const Controller& controller) {
    if constexpr (kTakesUploadedGains) {
      return controller;
    } else {
      return Nothing{};
    }
  }

  ControllerCopy compiled_;
  ControllerCopy uploaded_;
  WindingConstants uploaded_winding_;
  bool running_uploaded_ = false;
};

}  // namespace kiwi::firmware
