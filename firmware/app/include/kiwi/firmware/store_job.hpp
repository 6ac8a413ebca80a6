// A flash write taken out of the CAN poll: the poll queues it, the main loop
// runs it, and the poll sends the answer once it is done. A page erase alone
// takes up to 22 ms on the G474, longer than the watchdog, and the Nucleo runs
// the CAN poll in the tick interrupt; in the main loop the tick preempts the
// write and keeps the drive (and the watchdog) running.
//
// One job at a time. While one is pending the drive refuses what would change
// what is being written, and enabling (drive_application.hpp).
#pragma once

#include <atomic>
#include <cstdint>

#include "kiwi/firmware/frame_sender.hpp"

namespace kiwi::firmware {

// What a job writes and how it answers.
class StoreWriter {
 public:
  // The main loop's: the write itself; whether it succeeded.
  virtual bool write() = 0;
  // The CAN poll's, after write() returned: the answer to the request.
  virtual void written(bool succeeded, FrameSender& out) = 0;

 protected:
  ~StoreWriter() = default;
};

class StoreJob {
 public:
  // The CAN poll's. false when a job is already pending.
  bool queue(StoreWriter& writer) {
    if (phase_.load(std::memory_order_acquire) != Phase::idle) {
      return false;
    }
    writer_ = &writer;
    phase_.store(Phase::queued, std::memory_order_release);
    return true;
  }

  // From queue() until the answer has been sent.
  [[nodiscard]] bool pending() const { return phase_.load(std::memory_order_acquire) != Phase::idle; }

  // The main loop's: runs the queued job, if there is one.
  void run() {
    if (phase_.load(std::memory_order_acquire) != Phase::queued) {
      return;
    }
    succeeded_ = writer_->write();
    phase_.store(Phase::written, std::memory_order_release);
  }

  // The CAN poll's: answers a job that has run, and takes the next one.
  void answer(FrameSender& out) {
    if (phase_.load(std::memory_order_acquire) != Phase::written) {
      return;
    }
    writer_->written(succeeded_, out);
    phase_.store(Phase::idle, std::memory_order_release);
  }

 private:
  enum class Phase : std::uint8_t { idle, queued, written };
  static_assert(std::atomic<Phase>::is_always_lock_free,
                "the tick interrupt must never wait on the main loop");

  std::atomic<Phase> phase_{Phase::idle};
  StoreWriter* writer_ = nullptr;
  bool succeeded_ = false;
};

}  // namespace kiwi::firmware
