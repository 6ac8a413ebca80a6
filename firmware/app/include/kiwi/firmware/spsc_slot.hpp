// A lock-free single-producer/single-consumer slot: the producer (e.g. the
// tick interrupt) hands the newest value to the consumer (e.g. the main
// loop), and neither ever waits for the other. Three buffers: the producer
// fills its own, then swaps it with the middle one in one atomic exchange;
// the consumer swaps the middle one with its own when it is fresh. Each side
// only touches its own buffer between swaps, so a reader always sees one
// whole published value. Values published while the consumer did not look
// are replaced, not queued: publish running totals, not increments.
// Atomic: the exchange word's type (the tests put one there that runs the
// other side at each of its accesses).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace kiwi::firmware {

template <typename T, typename Atomic = std::atomic<std::uint8_t>>
class SpscSlot {
  static_assert(Atomic::is_always_lock_free, "the slot's exchange must not take a lock");

 public:
  SpscSlot() = default;
  SpscSlot(const SpscSlot&) = delete;
  SpscSlot& operator=(const SpscSlot&) = delete;

  // Producer: write every field of writable() (it holds some older value),
  // then publish() it.
  [[nodiscard]] T& writable() { return buffers_[write_]; }
  void publish() {
    const std::uint8_t previous =
        middle_.exchange(static_cast<std::uint8_t>(write_ | kFresh), std::memory_order_acq_rel);
    write_ = static_cast<std::uint8_t>(previous & kIndex);
  }
  void publish(const T& value) {
    writable() = value;
    publish();
  }

  // Consumer: take() makes the newest published value readable(); false when
  // nothing was published since the last take (readable() is then unchanged).
  bool take() {
    if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) {
      return false;
    }
    const std::uint8_t previous = middle_.exchange(read_, std::memory_order_acq_rel);
    read_ = static_cast<std::uint8_t>(previous & kIndex);
    return true;
  }
  [[nodiscard]] const T& readable() const { return buffers_[read_]; }

 private:
  static constexpr std::uint8_t kIndex = 0x03;
  static constexpr std::uint8_t kFresh = 0x04;

  std::array<T, 3> buffers_{};
  std::uint8_t write_ = 0;  // the producer's buffer
  std::uint8_t read_ = 1;   // the consumer's buffer
  Atomic middle_{2U};       // the buffer between them, kFresh when not yet taken
};

}  // namespace kiwi::firmware
