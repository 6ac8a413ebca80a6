// A gain set uploaded over CAN into the parameter store, so a drive in a
// closed box can be retuned. The host begins a transfer (slot, size, CRC-32),
// sends the payload (gain_payload.hpp) six bytes a GainUploadData frame, asks
// for the status to learn the first frame still missing (a lost frame, or a
// host that restarted and begins the same transfer again, resumes there) and
// commits. The commit checks the CRC, the format, the size and dimensions,
// the field layout, finite values, the period against the drive's tick and
// that the controller takes uploaded gains; then the owner (gain_sets.hpp)
// has the set written off the CAN poll (store_job.hpp) and store() and
// stored() finish it. A refusal says why (GainUploadReason), is counted, and
// leaves the stored set as it was. Nothing here touches the controller.
#pragma once

#include <cstddef>
#include <cstdint>

#include "kiwi/firmware/data_frame.hpp"
#include "kiwi/firmware/frame_sender.hpp"
#include "kiwi/firmware/gain_payload.hpp"
#include "kiwi/firmware/parameter_store.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

// What the drive's controller and tick are, for the commit's checks.
struct GainUploadTarget {
  std::uint32_t tick_period_us = 0;
  bool controller_takes_gains = false;  // the controller is built from ControllerGains
};

class GainUpload {
 public:
  // The gain_set value that selects the uploaded set (the drive has one slot).
  static constexpr std::uint8_t kSlot = 3;

  explicit GainUpload(GainUploadTarget target) : target_(target) {}

  // The stored set, if any, from the store (at start) into payload(); one
  // that does not fit (another format, layout or tick) is not used, and
  // reason() says why.
  void load(const ParameterStore& store);

  // A GainUploadRequest; answers GainUploadStatus, except for a commit that
  // starts storing (state() == storing), answered by stored(). false when
  // refused (and counted). `store_busy`: a flash write is pending.
  bool request(const protocol::GainUploadRequest& message, bool power_stage_on, bool store_busy,
               BadInputCounters& bad_input, FrameSender& out);
  // A GainUploadData frame: taken when it is the next one of the transfer.
  bool data(const protocol::GainUploadData& message, BadInputCounters& bad_input);

  // The main loop's, while storing: writes the set; none when written.
  [[nodiscard]] protocol::GainUploadReason store(ParameterStore& store) const;
  // The CAN poll's, after store() (or a check of the owner's) gave `reason`:
  // the set is stored (none) or refused, and the host is answered.
  void stored(protocol::GainUploadReason reason, FrameSender& out);

  [[nodiscard]] bool has_stored() const { return has_stored_; }
  // The bytes of the transfer: the stored set right after load() and while
  // storing (the owner decodes it then: one buffer, not two, on a board whose
  // application lives on main's stack).
  [[nodiscard]] const GainPayload& payload() const { return receiving_; }
  [[nodiscard]] std::uint32_t stored_crc() const { return stored_crc_; }
  [[nodiscard]] protocol::GainUploadState state() const { return state_; }
  [[nodiscard]] protocol::GainUploadReason reason() const { return reason_; }
  [[nodiscard]] std::uint16_t next_frame() const { return next_frame_; }
  [[nodiscard]] std::uint8_t refused_count() const { return refused_count_; }
  // GainUploadStatus; `request_id`: of the request answered (0: not an
  // answer), so a host tells a late answer to an earlier request apart.
  void send_status(FrameSender& out, std::uint8_t request_id) const;

 private:
  bool begin(const protocol::GainUploadRequest& message, bool power_stage_on, bool store_busy);
  bool commit(bool power_stage_on, bool store_busy);
  bool refuse(protocol::GainUploadReason reason);
  bool decline(protocol::GainUploadReason reason);
  [[nodiscard]] std::uint16_t frames_needed() const {
    return static_cast<std::uint16_t>((size_bytes_ + kFrameBytes - 1) / kFrameBytes);
  }

  static constexpr std::size_t kFrameBytes = kDataFrameBytes;

  GainUploadTarget target_;
  GainPayload receiving_{};  // the transfer's bytes, in order
  std::uint32_t stored_crc_ = 0;
  std::uint32_t expected_crc_ = 0;
  std::uint32_t running_crc_ = 0;  // of the bytes received, so the commit needs no pass over them
  std::uint16_t size_bytes_ = 0;
  std::uint16_t next_frame_ = 0;
  std::uint8_t slot_ = kSlot;
  std::uint8_t refused_count_ = 0;
  std::uint8_t commit_request_id_ = 0;  // of the commit being written
  bool has_stored_ = false;
  protocol::GainUploadState state_ = protocol::GainUploadState::idle;
  protocol::GainUploadReason reason_ = protocol::GainUploadReason::none;
};

}  // namespace kiwi::firmware
