#include "kiwi/firmware/gain_upload.hpp"

#include <algorithm>
#include <array>

#include "kiwi/firmware/crc32.hpp"

namespace kiwi::firmware {

using protocol::GainUploadOperation;
using protocol::GainUploadReason;
using protocol::GainUploadState;

void GainUpload::load(const ParameterStore& store) {
  std::size_t bytes = 0;
  std::uint32_t crc = 0;
  const bool found = store.load_gains(receiving_.data(), receiving_.size(), bytes, crc);
  // A set stored by firmware of another format, layout or tick is not used,
  // and the status says why until a transfer begins.
  reason_ =
      found ? check_gain_payload(receiving_.data(), bytes, target_.tick_period_us) : GainUploadReason::none;
  has_stored_ = found && reason_ == GainUploadReason::none;
  stored_crc_ = has_stored_ ? crc : 0U;
}

bool GainUpload::request(const protocol::GainUploadRequest& message, bool power_stage_on, bool store_busy,
                         BadInputCounters& bad_input, FrameSender& out) {
  bool accepted = true;
  const auto operation = static_cast<GainUploadOperation>(message.operation);
  switch (operation) {
    case GainUploadOperation::status:
      break;
    case GainUploadOperation::begin:
      accepted = begin(message, power_stage_on, store_busy);
      break;
    case GainUploadOperation::commit:
      accepted = commit(power_stage_on, store_busy);
      break;
    case GainUploadOperation::abort:
      if (state_ == GainUploadState::storing) {
        accepted = decline(GainUploadReason::busy);  // the main loop is writing it
        break;
      }
      state_ = GainUploadState::idle;
      reason_ = GainUploadReason::none;
      next_frame_ = 0;
      break;
  }
  if (!accepted && (reason_ == GainUploadReason::no_transfer ||
                    reason_ == GainUploadReason::not_while_enabled || reason_ == GainUploadReason::busy)) {
    count(bad_input.wrong_state);
  }
  if (operation == GainUploadOperation::commit && state_ == GainUploadState::storing) {
    commit_request_id_ = message.request_id;  // a commit being written is answered by stored()
  } else {
    send_status(out, message.request_id);
  }
  return accepted;
}

bool GainUpload::begin(const protocol::GainUploadRequest& message, bool power_stage_on, bool store_busy) {
  if (power_stage_on) {
    return decline(GainUploadReason::not_while_enabled);
  }
  if (store_busy || state_ == GainUploadState::storing) {
    return decline(GainUploadReason::busy);
  }
  if (message.slot != kSlot) {
    return refuse(GainUploadReason::slot);
  }
  if (message.size_bytes == 0 || message.size_bytes > receiving_.size()) {
    return refuse(GainUploadReason::size);
  }
  const bool same_transfer = state_ == GainUploadState::receiving && message.size_bytes == size_bytes_ &&
                             message.crc32 == expected_crc_ && message.slot == slot_;
  if (!same_transfer) {  // the same one again resumes where it stands
    slot_ = message.slot;
    size_bytes_ = message.size_bytes;
    expected_crc_ = message.crc32;
    running_crc_ = 0;
    next_frame_ = 0;
  }
  state_ = GainUploadState::receiving;
  reason_ = GainUploadReason::none;
  return true;
}

bool GainUpload::data(const protocol::GainUploadData& message, BadInputCounters& bad_input) {
  if (state_ != GainUploadState::receiving) {
    count(bad_input.wrong_state);
    return false;
  }
  if (message.frame_index != next_frame_ || next_frame_ >= frames_needed()) {
    return false;  // a repeat or one after a gap: the host resumes from next_frame
  }
  const std::array<std::uint8_t, kFrameBytes> six = data_bytes(message);
  const std::size_t at = static_cast<std::size_t>(next_frame_) * kFrameBytes;
  const std::size_t count_bytes = std::min<std::size_t>(size_bytes_ - at, kFrameBytes);
  std::copy_n(six.data(), count_bytes, &receiving_[at]);
  running_crc_ = crc32_update_by_nibble(running_crc_, &receiving_[at], count_bytes);
  ++next_frame_;
  return true;
}

bool GainUpload::commit(bool power_stage_on, bool store_busy) {
  if (state_ == GainUploadState::storing || state_ == GainUploadState::stored) {
    return true;  // a repeat (its answer lost): the answer comes, or came, once written
  }
  if (state_ != GainUploadState::receiving) {
    return refuse(GainUploadReason::no_transfer);
  }
  if (power_stage_on) {
    return decline(GainUploadReason::not_while_enabled);
  }
  if (store_busy) {
    return decline(GainUploadReason::busy);
  }
  if (next_frame_ < frames_needed()) {
    return refuse(GainUploadReason::incomplete);
  }
  if (running_crc_ != expected_crc_) {
    return refuse(GainUploadReason::crc_mismatch);
  }
  const GainUploadReason fit = check_gain_payload(receiving_.data(), size_bytes_, target_.tick_period_us);
  if (fit != GainUploadReason::none) {
    return refuse(fit);
  }
  if (!target_.controller_takes_gains) {
    return refuse(GainUploadReason::controller);
  }
  state_ = GainUploadState::storing;  // the owner queues the write (store_job.hpp)
  reason_ = GainUploadReason::none;
  return true;
}

GainUploadReason GainUpload::store(ParameterStore& store) const {
  return store.save_gains(receiving_.data(), size_bytes_, expected_crc_) ? GainUploadReason::none
                                                                         : GainUploadReason::storage_failed;
}

void GainUpload::stored(GainUploadReason reason, FrameSender& out) {
  if (reason == GainUploadReason::none) {
    stored_crc_ = expected_crc_;
    has_stored_ = true;
    state_ = GainUploadState::stored;
    reason_ = GainUploadReason::none;
  } else {
    refuse(reason);
  }
  send_status(out, commit_request_id_);
}

// A refused transfer is over: the host begins again.
bool GainUpload::refuse(GainUploadReason reason) {
  state_ = GainUploadState::refused;
  next_frame_ = 0;
  return decline(reason);
}

// Refused for now, the transfer kept: the host asks again later.
bool GainUpload::decline(GainUploadReason reason) {
  reason_ = reason;
  refused_count_ = static_cast<std::uint8_t>(refused_count_ + 1U);
  return false;
}

void GainUpload::send_status(FrameSender& out, std::uint8_t request_id) const {
  protocol::GainUploadStatus status;
  status.request_id = request_id;
  status.state = static_cast<std::uint8_t>(state_);
  status.reason = static_cast<std::uint8_t>(reason_);
  status.slot = slot_;
  status.next_frame = next_frame_;
  status.refused_count = refused_count_;
  status.stored = has_stored_;
  out.send(status);
}

}  // namespace kiwi::firmware
