// The single-producer/single-consumer slot under every interleaving of a
// producer and a consumer: the producer's steps (each field written, the
// publishing exchange) run at every point of the consumer's (before each of
// its accesses to the exchange word, through an Atomic that runs them there,
// and between the fields it reads). Every value the consumer reads must be
// one whole published value, never older than one it read before, and the
// newest one once the producer is done.
#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "kiwi/firmware/spsc_slot.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

namespace {

// A value whose halves tell a torn read: both are the publication's number.
struct Value {
  std::uint32_t first = 0;
  std::uint32_t second = 0;
};

// The exchange word; before each access by the consumer it runs what the
// schedule puts there (the producer's accesses run nothing).
struct InterleavingAtomic {
  static constexpr bool is_always_lock_free = true;
  static std::function<void()>* before_consumer_access;
  static bool producer_running;

  explicit InterleavingAtomic(std::uint8_t initial) : value(initial) {}
  std::uint8_t load(std::memory_order /*order*/) {
    point();
    return value;
  }
  std::uint8_t exchange(std::uint8_t next, std::memory_order /*order*/) {
    point();
    const std::uint8_t previous = value;
    value = next;
    return previous;
  }
  static void point() {
    if (!producer_running && before_consumer_access != nullptr) {
      (*before_consumer_access)();
    }
  }
  std::uint8_t value;
};
std::function<void()>* InterleavingAtomic::before_consumer_access = nullptr;
bool InterleavingAtomic::producer_running = false;

using Slot = kiwi::firmware::SpscSlot<Value, InterleavingAtomic>;

constexpr std::uint32_t kPublications = 2;
constexpr int kStepsPerPublication = 3;  // first field, second field, publish
constexpr int kProducerSteps = static_cast<int>(kPublications) * kStepsPerPublication;
constexpr int kReads = 3;
constexpr int kPointsPerRead = 4;  // before the load, the exchange, the first and the second field
constexpr int kPoints = kReads * kPointsPerRead + 1;

struct Producer {
  Slot& slot;
  int done = 0;
  std::uint32_t published = 0;  // publications complete

  void step() {
    InterleavingAtomic::producer_running = true;
    const std::uint32_t number = static_cast<std::uint32_t>(done / kStepsPerPublication) + 1U;
    switch (done % kStepsPerPublication) {
      case 0:
        slot.writable().first = number;
        break;
      case 1:
        slot.writable().second = number;
        break;
      default:
        slot.publish();
        published = number;
        break;
    }
    ++done;
    InterleavingAtomic::producer_running = false;
  }
  void finish() {
    while (done < kProducerSteps) {
      step();
    }
  }
};

// Runs one schedule: steps[k] producer steps at the consumer's k-th point.
// Returns the failures it saw (empty: the schedule passed).
std::vector<const char*> run_schedule(const std::array<int, kPoints>& steps) {
  Slot slot;
  Producer producer{slot};
  std::vector<const char*> failures;
  int point = 0;
  auto run_point = [&]() {
    for (int n = 0; point < kPoints && n < steps[static_cast<std::size_t>(point)]; ++n) {
      if (producer.done < kProducerSteps) {
        producer.step();
      }
    }
    ++point;
  };
  std::function<void()> hook = run_point;
  InterleavingAtomic::before_consumer_access = &hook;

  std::uint32_t last_read = 0;
  for (int read = 0; read < kReads; ++read) {
    const std::uint32_t published_before = producer.published;
    const bool fresh = slot.take();
    if (!fresh && published_before > last_read) {
      failures.push_back("take() missed a publication complete before it began");
    }
    run_point();
    const std::uint32_t first = slot.readable().first;
    run_point();
    const std::uint32_t second = slot.readable().second;
    if (first != second) {
      failures.push_back("a torn value: its fields are from different publications");
    }
    if (first < last_read) {
      failures.push_back("a value older than one read before");
    }
    if (fresh && first == last_read) {
      failures.push_back("take() returned true without a newer value");
    }
    if (!fresh && first != last_read) {
      failures.push_back("readable() changed without take() returning true");
    }
    if (first > producer.published) {
      failures.push_back("a value not yet published");
    }
    last_read = first;
  }
  InterleavingAtomic::before_consumer_access = nullptr;
  producer.finish();
  if (!slot.take() && last_read != kPublications) {
    failures.push_back("take() found nothing after the producer published a newer value");
  }
  if (slot.readable().first != kPublications || slot.readable().second != kPublications) {
    failures.push_back("the newest value is not readable once the producer is done");
  }
  return failures;
}

// Every way to spread the producer's steps over the consumer's points.
void every_schedule(std::array<int, kPoints>& steps, int point, int left, int& schedules,
                    std::vector<const char*>& failures) {
  if (point == kPoints - 1) {
    steps[static_cast<std::size_t>(point)] = left;
    ++schedules;
    for (const char* failure : run_schedule(steps)) {
      failures.push_back(failure);
    }
    return;
  }
  for (int n = 0; n <= left; ++n) {
    steps[static_cast<std::size_t>(point)] = n;
    every_schedule(steps, point + 1, left - n, schedules, failures);
  }
}

}  // namespace

TEST_GROUP(SpscSlot){};

TEST(SpscSlot, NothingToTakeBeforeThePublication) {
  kiwi::firmware::SpscSlot<Value> slot;
  CHECK_FALSE(slot.take());
  LONGS_EQUAL(0, slot.readable().first);
}

TEST(SpscSlot, TheNewestPublicationIsTakenOnce) {
  kiwi::firmware::SpscSlot<Value> slot;
  for (std::uint32_t n = 1; n <= 3; ++n) {
    slot.publish({n, n});
  }
  CHECK_TRUE(slot.take());
  LONGS_EQUAL(3, slot.readable().first);
  CHECK_FALSE(slot.take());
  LONGS_EQUAL(3, slot.readable().second);
}

TEST(SpscSlot, EveryInterleavingReadsWholeValuesInOrder) {
  std::array<int, kPoints> steps{};
  int schedules = 0;
  std::vector<const char*> failures;
  every_schedule(steps, 0, kProducerSteps, schedules, failures);
  // Compositions of 6 steps into 13 points: C(18, 12).
  LONGS_EQUAL(18564, schedules);
  if (!failures.empty()) {
    FAIL(failures.front());
  }
}

TEST(SpscSlot, AConsumerThatNeverTakesLeavesTheProducerFree) {
  kiwi::firmware::SpscSlot<Value> slot;
  for (std::uint32_t n = 1; n <= 1000; ++n) {
    slot.writable() = {n, n};
    slot.publish();
  }
  CHECK_TRUE(slot.take());
  LONGS_EQUAL(1000, slot.readable().first);
}
