// The capture's download over CAN, a multi-frame transfer the host asks for
// by frame index, so it resumes after a lost frame by asking again from
// there. CaptureData frames carry six bytes each of the capture image: a
// 12-byte header (frames 0 and 1) and then the samples, three frames a sample
// (capture_sample.hpp). The header says the capture's state, id, length and
// CRC-32 over the sample bytes, which the host checks after reassembly; the
// drive sends it on a status request and whenever the capture or the
// excitation changes state. The CRC follows the recording a few samples per
// poll, so no poll costs more than that. A read sends the next 64 frames from
// the one asked for; a read of another capture, beyond its end or before it
// is complete is counted and ignored; a new read replaces the one being
// served. Data frames go out a few per poll and wait
// while the transmit queue is full, so the download never crowds out the
// drive's own frames and drops none.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "kiwi/firmware/capture_recorder.hpp"
#include "kiwi/firmware/capture_sample.hpp"
#include "kiwi/firmware/crc32.hpp"
#include "kiwi/firmware/data_frame.hpp"
#include "kiwi/firmware/excitation.hpp"
#include "kiwi/firmware/frame_sender.hpp"
#include "kiwi/protocol/frames.hpp"

namespace kiwi::firmware {

// The header of the capture image (little-endian):
//   0 state (CaptureRecorder::State)   1 crc_ready (0/1)   2 excitation result
//   3 capture id   4 ticks per sample   5 zero   6 sample count (u16)   8 CRC-32 (u32)
inline constexpr std::size_t kCaptureHeaderBytes = 12;
inline constexpr std::uint32_t kCaptureHeaderFrames = kCaptureHeaderBytes / kCaptureFrameBytes;

class CaptureDownload {
 public:
  static constexpr std::uint32_t kDataFramesPerPoll = 4;
  // A read sends at most this many frames: the host asks window by window,
  // which paces the drive to what the host takes in (a lost frame costs a
  // window, not the rest of the capture).
  static constexpr std::uint32_t kReadWindowFrames = 64;
  static constexpr std::size_t kCrcSamplesPerPoll =
      4;  // > 1: the CRC keeps up with a recording at the tick rate

  explicit CaptureDownload(const CaptureRecorder& capture) : capture_(capture) {}

  // A status or read request (CaptureRequest); false when refused (and counted).
  bool request(const protocol::CaptureRequest& message, BadInputCounters& bad_input) {
    if (static_cast<protocol::CaptureOperation>(message.operation) == protocol::CaptureOperation::status) {
      header_due_ = true;
      return true;
    }
    if (capture_.state() != CaptureRecorder::State::complete || message.capture_id != capture_.id()) {
      count(bad_input.wrong_state);
      return false;
    }
    if (message.first_frame >= image_frames()) {
      count(bad_input.out_of_range);
      return false;
    }
    // The header's frames are sent fresh, whatever was asked of them.
    header_due_ = header_due_ || message.first_frame < kCaptureHeaderFrames;
    next_frame_ = message.first_frame < kCaptureHeaderFrames ? kCaptureHeaderFrames : message.first_frame;
    end_frame_ =
        next_frame_ + kReadWindowFrames < image_frames() ? next_frame_ + kReadWindowFrames : image_frames();
    return true;
  }

  // Each CAN poll: the CRC a few samples on, the header when asked for or
  // when the capture or the excitation changed state, then the next data
  // frames of the read being served.
  void poll(ExcitationResult excitation, FrameSender& out) {
    follow_recording();
    excitation_ = excitation;
    const bool changed = capture_.state() != reported_state_ || capture_.id() != reported_id_ ||
                         excitation != reported_excitation_ || crc_ready() != reported_crc_;
    if ((changed || header_due_) && !sending_header_) {
      snapshot_header();
    }
    std::uint32_t budget = kDataFramesPerPoll;
    for (; budget > 0 && sending_header_; --budget) {
      if (!out.try_send(header_data(header_frame_))) {
        return;  // the queue is full: the rest next poll
      }
      sending_header_ = ++header_frame_ < kCaptureHeaderFrames;
    }
    for (; budget > 0 && next_frame_ < end_frame_; --budget) {
      if (!out.try_send(sample_data(next_frame_))) {
        return;
      }
      ++next_frame_;
    }
  }

  [[nodiscard]] bool crc_ready() const {
    return capture_.state() == CaptureRecorder::State::complete && crc_samples_ == capture_.count() &&
           crc_id_ == capture_.id();
  }
  [[nodiscard]] std::uint32_t crc() const { return crc_; }
  // Header and samples, in CaptureData frames.
  [[nodiscard]] std::uint32_t image_frames() const {
    return kCaptureHeaderFrames + static_cast<std::uint32_t>(capture_.count() * kCaptureFramesPerSample);
  }

 private:
  void follow_recording() {
    if (crc_id_ != capture_.id()) {
      crc_id_ = capture_.id();  // a new capture: the CRC starts again, the old read ends
      crc_ = 0;
      crc_samples_ = 0;
      next_frame_ = 0;
      end_frame_ = 0;
    }
    for (std::size_t i = 0; i < kCrcSamplesPerPoll && crc_samples_ < capture_.count(); ++i) {
      const auto bytes = capture_bytes(capture_.sample(crc_samples_));
      crc_ = crc32_update_by_nibble(crc_, bytes.data(), bytes.size());
      ++crc_samples_;
    }
  }

  // The header is taken once per sending, so its two frames agree.
  void snapshot_header() {
    const bool ready = crc_ready();
    const auto count_samples = static_cast<std::uint16_t>(capture_.count());
    const std::uint32_t crc = ready ? crc_ : 0U;
    header_ = {static_cast<std::uint8_t>(capture_.state()),
               static_cast<std::uint8_t>(ready ? 1U : 0U),
               static_cast<std::uint8_t>(excitation_),
               capture_.id(),
               capture_.ticks_per_sample(),
               0,
               static_cast<std::uint8_t>(count_samples & 0xFFU),
               static_cast<std::uint8_t>(count_samples >> 8U),
               static_cast<std::uint8_t>(crc & 0xFFU),
               static_cast<std::uint8_t>((crc >> 8U) & 0xFFU),
               static_cast<std::uint8_t>((crc >> 16U) & 0xFFU),
               static_cast<std::uint8_t>(crc >> 24U)};
    reported_state_ = capture_.state();
    reported_id_ = capture_.id();
    reported_crc_ = ready;
    reported_excitation_ = excitation_;
    header_due_ = false;
    sending_header_ = true;
    header_frame_ = 0;
  }

  [[nodiscard]] static protocol::CaptureData frame_of(std::uint32_t index, const std::uint8_t* six) {
    protocol::CaptureData message;
    message.frame_index = static_cast<std::uint16_t>(index);
    put_data_bytes(message, six);
    return message;
  }

  [[nodiscard]] protocol::CaptureData header_data(std::uint32_t frame) const {
    return frame_of(frame, &header_[frame * kCaptureFrameBytes]);
  }

  [[nodiscard]] protocol::CaptureData sample_data(std::uint32_t frame) const {
    const std::uint32_t in_samples = frame - kCaptureHeaderFrames;
    const auto bytes = capture_bytes(capture_.sample(in_samples / kCaptureFramesPerSample));
    return frame_of(frame, &bytes[(in_samples % kCaptureFramesPerSample) * kCaptureFrameBytes]);
  }

  const CaptureRecorder& capture_;
  std::array<std::uint8_t, kCaptureHeaderBytes> header_{};
  std::uint32_t crc_ = 0;
  std::size_t crc_samples_ = 0;
  std::uint32_t next_frame_ = 0;
  std::uint32_t end_frame_ = 0;
  std::uint32_t header_frame_ = 0;  // the next header frame to send
  std::uint8_t crc_id_ = 0;
  std::uint8_t reported_id_ = 0;
  CaptureRecorder::State reported_state_ = CaptureRecorder::State::idle;
  ExcitationResult excitation_ = ExcitationResult::none;
  ExcitationResult reported_excitation_ = ExcitationResult::none;
  bool reported_crc_ = false;
  bool header_due_ = false;
  bool sending_header_ = false;
};

}  // namespace kiwi::firmware
