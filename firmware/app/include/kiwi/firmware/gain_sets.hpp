// The controller's gain sets: its compiled-in ones and the one uploaded over
// CAN. One owner for the uploaded set: its transfer and storage
// (gain_upload.hpp), the controller built from it and the choice at enable
// (gain_selector.hpp), and the record of what runs (GainSetInUse). A commit
// is written in the main loop (store_job.hpp), where the set is also checked
// against the drive's limits and its controller built.
#pragma once

#include <cstddef>
#include <cstdint>

#include "kiwi/firmware/drive_controller_contract.hpp"
#include "kiwi/firmware/frame_sender.hpp"
#include "kiwi/firmware/gain_payload.hpp"
#include "kiwi/firmware/gain_selector.hpp"
#include "kiwi/firmware/gain_upload.hpp"
#include "kiwi/firmware/parameter_server.hpp"
#include "kiwi/firmware/parameter_store.hpp"
#include "kiwi/firmware/store_job.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

template <DriveControllerContract Controller>
class GainSets final : public StoreWriter {
 public:
  using Scalar = ControllerScalar<Controller>;
  using Selector = GainSelector<Controller>;

  // `compiled`: the controller as the composition root built it. `limits`:
  // the parameter server's, which an uploaded set must fit.
  GainSets(const Controller& compiled, ParameterStore& store, const DriveLimits& limits,
           std::uint32_t tick_period_us)
      : upload_(GainUploadTarget{tick_period_us, Selector::kTakesUploadedGains}),
        selector_(compiled),
        store_(store),
        limits_(limits) {}

  // At start: the stored set, if any, and its controller.
  void load() {
    upload_.load(store_);
    if constexpr (Selector::kTakesUploadedGains) {
      if (upload_.has_stored()) {
        selector_.take(decode_gain_payload<Scalar>(upload_.payload()));
      }
    }
  }

  // A GainUploadRequest (gain_upload.hpp); a commit that passes its checks
  // is queued on `job` and answered once written. false when refused.
  bool request(const protocol::GainUploadRequest& message, bool power_stage_on, StoreJob& job,
               BadInputCounters& bad_input, FrameSender& out) {
    const bool accepted = upload_.request(message, power_stage_on, job.pending(), bad_input, out);
    const auto operation = static_cast<protocol::GainUploadOperation>(message.operation);
    if (operation == protocol::GainUploadOperation::commit &&
        upload_.state() == protocol::GainUploadState::storing && !job.pending()) {
      job.queue(*this);
    }
    if (operation == protocol::GainUploadOperation::status) {
      // After the status: a host waiting for either sees its own answer.
      send_in_use(out, message.request_id);
    }
    return accepted;
  }

  bool data(const protocol::GainUploadData& message, BadInputCounters& bad_input) {
    return upload_.data(message, bad_input);
  }

  // Puts `controller` on `gain_set` at enable and reports it in GainSetInUse;
  // false if there is no such set (for the uploaded slot, GainUploadStatus says so).
  bool select(Controller& controller, std::size_t gain_set, FrameSender& out) {
    if (!selector_.select(controller, gain_set, upload_.has_stored())) {
      if (gain_set == GainUpload::kSlot) {
        upload_.send_status(out, 0);  // why the enable is refused: stored = 0
      }
      return false;
    }
    in_use_set_ = static_cast<std::uint8_t>(gain_set);
    in_use_crc_ = selector_.running_uploaded() ? upload_.stored_crc() : 0U;
    send_in_use(out, 0);  // not an answer
    return true;
  }

  [[nodiscard]] const GainUpload& upload() const { return upload_; }
  // Whether the controller runs the uploaded set (since the last enable).
  [[nodiscard]] bool running_uploaded() const { return selector_.running_uploaded(); }
  // The motor constants of the set in use: the uploaded set's, or `compiled`
  // (the constants the drive started with: its parameter file's).
  [[nodiscard]] const WindingConstants& winding_in_use(const WindingConstants& compiled) const {
    return selector_.running_uploaded() ? selector_.uploaded_winding() : compiled;
  }

  // The main loop's (StoreJob): the limits, the write, the controller.
  bool write() override {
    if constexpr (Selector::kTakesUploadedGains) {
      const control::ControllerGains<Scalar> gains = decode_gain_payload<Scalar>(upload_.payload());
      reason_ = check_gain_limits(gains, limits_.safety.over_current_a);
      if (reason_ == protocol::GainUploadReason::none) {
        reason_ = upload_.store(store_);
      }
      if (reason_ == protocol::GainUploadReason::none) {
        selector_.take(gains);
      }
    } else {
      reason_ = protocol::GainUploadReason::controller;
    }
    return reason_ == protocol::GainUploadReason::none;
  }

  void written(bool /*succeeded: reason_ says why not*/, FrameSender& out) override {
    upload_.stored(reason_, out);
  }

 private:
  void send_in_use(FrameSender& out, std::uint8_t request_id) const {
    protocol::GainSetInUse in_use;
    in_use.request_id = request_id;
    in_use.gain_set = in_use_set_;
    in_use.uploaded = selector_.running_uploaded();
    in_use.format = selector_.running_uploaded() ? static_cast<std::uint8_t>(kGainPayloadFormat) : 0U;
    in_use.payload_crc = in_use_crc_;
    out.send(in_use);
  }

  GainUpload upload_;
  Selector selector_;
  ParameterStore& store_;
  const DriveLimits& limits_;
  protocol::GainUploadReason reason_ = protocol::GainUploadReason::none;  // of the last write()
  std::uint8_t in_use_set_ = 0;
  std::uint32_t in_use_crc_ = 0;
};

}  // namespace kiwi::firmware
