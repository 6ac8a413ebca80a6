// The host board's HAL pieces that need no CAN bus: file-backed flash,
// simulated and timerfd tick sources, the clocks, the watchdog, the driver lines.
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "kiwi/board/file_flash.hpp"
#include "kiwi/board/host_clock.hpp"
#include "kiwi/board/host_lines.hpp"
#include "kiwi/board/host_tick.hpp"
#include "kiwi/board/lockstep_timing.hpp"
#include "kiwi/board/watched_timeout.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

namespace {

std::string temporary_path(const char* stem) {
  const char* directory = std::getenv("TMPDIR");
  std::string path = std::string(directory != nullptr ? directory : "/tmp") + "/" + stem + "XXXXXX";
  std::vector<char> buffer(path.begin(), path.end());
  buffer.push_back('\0');
  const int fd = ::mkstemp(buffer.data());
  ::close(fd);
  ::unlink(buffer.data());
  return buffer.data();
}

class CountingHandler final : public kiwi::hal::TickHandler {
 public:
  void on_tick() override { ++ticks; }
  int ticks = 0;
};

class ClockReadingHandler final : public kiwi::hal::TickHandler {
 public:
  explicit ClockReadingHandler(const kiwi::hal::MonotonicClock& clock) : clock_(clock) {}
  void on_tick() override { seen_us.push_back(clock_.now_us()); }
  std::vector<std::uint64_t> seen_us;

 private:
  const kiwi::hal::MonotonicClock& clock_;
};

}  // namespace

TEST_GROUP(FileFlashPages) {
  std::string path = temporary_path("kiwi-flash-");
  kiwi::board::FileFlashPages flash{256};

  void setup() override {
    CHECK_TEXT(flash.open(path.c_str()), flash.error());
  }
  void teardown() override {
    std::remove(path.c_str());
  }

  std::array<std::uint8_t, 4> read4(std::size_t page, std::size_t offset) {
    std::array<std::uint8_t, 4> bytes{};
    CHECK(flash.read(page, offset, bytes.data(), bytes.size()));
    return bytes;
  }
};

TEST(FileFlashPages, ANewFileIsErased) {
  UNSIGNED_LONGS_EQUAL(256, flash.page_size());
  const auto bytes = read4(1, 252);
  for (auto byte : bytes) {
    UNSIGNED_LONGS_EQUAL(0xFF, byte);
  }
}

TEST(FileFlashPages, WrittenBytesSurviveReopening) {
  const std::uint8_t record[] = {0x12, 0x34, 0x56, 0x78};
  CHECK(flash.write(1, 10, record, sizeof record));
  kiwi::board::FileFlashPages reopened{256};
  CHECK(reopened.open(path.c_str()));
  std::array<std::uint8_t, 4> bytes{};
  CHECK(reopened.read(1, 10, bytes.data(), bytes.size()));
  MEMCMP_EQUAL(record, bytes.data(), sizeof record);
  UNSIGNED_LONGS_EQUAL(0xFF, read4(0, 10)[0]);  // the other page is untouched
}

TEST(FileFlashPages, WritesCanOnlyClearBitsUntilErased) {
  const std::uint8_t first[] = {0xF0};
  const std::uint8_t clears_more[] = {0x30};
  const std::uint8_t sets_a_bit[] = {0x31};
  CHECK(flash.write(0, 0, first, 1));
  CHECK(flash.write(0, 0, clears_more, 1));
  CHECK_FALSE(flash.write(0, 0, sets_a_bit, 1));
  UNSIGNED_LONGS_EQUAL(0x30, read4(0, 0)[0]);
  CHECK(flash.erase(0));
  UNSIGNED_LONGS_EQUAL(0xFF, read4(0, 0)[0]);
  CHECK(flash.write(0, 0, sets_a_bit, 1));
}

TEST(FileFlashPages, AccessesOutsideThePagesFail) {
  std::uint8_t byte = 0;
  CHECK_FALSE(flash.read(2, 0, &byte, 1));
  CHECK_FALSE(flash.read(0, 256, &byte, 1));
  CHECK_FALSE(flash.write(1, 255, &byte, 2));
  CHECK_FALSE(flash.erase(2));
}

TEST(FileFlashPages, AnUnopenableFileSaysWhich) {
  kiwi::board::FileFlashPages broken{256};
  CHECK_FALSE(broken.open("/nonexistent-directory/flash.bin"));
  const std::string error = broken.error();
  CHECK_TEXT(error.find("/nonexistent-directory/flash.bin") != std::string::npos, error.c_str());
}

TEST_GROUP(SimulatedTime){};

TEST(SimulatedTime, EachAdvanceMovesOnePeriodThenTicks) {
  kiwi::board::SimulatedTime time{5000};
  ClockReadingHandler handler{time};
  time.start(1000, handler);
  UNSIGNED_LONGS_EQUAL(1000, time.period_us());
  time.advance();
  time.advance();
  time.advance();
  CHECK_EQUAL(3U, handler.seen_us.size());
  UNSIGNED_LONGS_EQUAL(6000, handler.seen_us[0]);
  UNSIGNED_LONGS_EQUAL(8000, handler.seen_us[2]);
}

TEST(SimulatedTime, StoppedTimeStillMovesButDoesNotTick) {
  kiwi::board::SimulatedTime time;
  CountingHandler handler;
  time.start(250, handler);
  time.stop();
  CHECK_FALSE(time.running());
  time.advance();
  LONGS_EQUAL(0, handler.ticks);
  UNSIGNED_LONGS_EQUAL(250, time.now_us());
}

TEST_GROUP(TimerfdTickSource) {
  kiwi::board::TimerfdTickSource tick;
  CountingHandler handler;
};

TEST(TimerfdTickSource, WaitingServiceRunsOneTickPerPeriod) {
  tick.start(1000, handler);
  for (int i = 0; i < 5; ++i) {
    CHECK(tick.service(true));
  }
  LONGS_EQUAL(5, handler.ticks);
  UNSIGNED_LONGS_EQUAL(5, tick.ticks());
}

TEST(TimerfdTickSource, ALateServiceRunsOnceAndCountsTheMissedTicks) {
  tick.start(1000, handler);
  ::usleep(10'000);  // at least ten periods pass
  CHECK(tick.service(false));
  LONGS_EQUAL(1, handler.ticks);
  CHECK(tick.missed_ticks() >= 9);
}

TEST(TimerfdTickSource, NothingRunsWhenStopped) {
  tick.start(1000, handler);
  tick.stop();
  CHECK_FALSE(tick.service(false));
  LONGS_EQUAL(0, handler.ticks);
}

// kiwi-fw's lock-step loop sleeps at most 100 ms per pass; 500 ms of watched
// time without a sample means the plant is gone.
TEST_GROUP(WatchedTimeout) {
  static constexpr std::uint64_t kMs = 1'000'000;
  static constexpr std::uint64_t kTimeoutNs = 500 * kMs;
  static constexpr std::uint64_t kLongestSleepNs = 150 * kMs;
  kiwi::board::WatchedTimeout watch{kTimeoutNs, kLongestSleepNs, 0};

  bool expired_after_passes_every_100_ms(std::uint64_t from_ns, int passes) {
    bool expired = false;
    for (int pass = 1; pass <= passes; ++pass) {
      expired = watch.expired(from_ns + static_cast<std::uint64_t>(pass) * 100 * kMs);
    }
    return expired;
  }
};

TEST(WatchedTimeout, NothingRunsOutBeforeTheFirstRestart) {
  CHECK_FALSE(expired_after_passes_every_100_ms(0, 50));
}

TEST(WatchedTimeout, HalfASecondAwakeWithoutASampleIsAGonePlant) {
  watch.restart(0);
  CHECK_FALSE(expired_after_passes_every_100_ms(0, 4));
  CHECK_TRUE(watch.expired(500 * kMs));
}

TEST(WatchedTimeout, AStallOfTheWholeMachineCountsOnlyAsTheLongestSleep) {
  watch.restart(0);
  CHECK_FALSE(watch.expired(1'200 * kMs));  // nobody ran for 1.2 s
  CHECK_FALSE(expired_after_passes_every_100_ms(1'200 * kMs, 3));
  CHECK_TRUE(watch.expired(1'600 * kMs));
}

TEST(WatchedTimeout, ARestartStartsTheCountAgain) {
  watch.restart(0);
  CHECK_FALSE(expired_after_passes_every_100_ms(0, 4));
  watch.restart(450 * kMs);
  CHECK_FALSE(expired_after_passes_every_100_ms(450 * kMs, 4));
}

TEST(WatchedTimeout, ATimeoutOfZeroWaitsForEver) {
  kiwi::board::WatchedTimeout patient{0, kLongestSleepNs, 0};
  patient.restart(0);
  CHECK_FALSE(patient.expired(60'000 * kMs));
}

// Both ends of the lock-step link with their default timeouts: the sample or
// answer lost at 0 is sent again by the plant while the drive still waits,
// even when the machine stalls right after the loss.
TEST(WatchedTimeout, ALostLockStepFrameIsSentAgainBeforeTheDriveTakesThePlantForGone) {
  using namespace kiwi::board::lockstep;
  kiwi::board::WatchedTimeout plant_retransmit{kPlantRetransmitMs * kMs, kLongestCountedGapMs * kMs, 0};
  kiwi::board::WatchedTimeout drive_sample{kDriveSampleTimeoutMs * kMs, kLongestCountedGapMs * kMs, 0};
  plant_retransmit.restart(0);
  drive_sample.restart(0);
  std::uint64_t now_ns = 2'000 * kMs;  // a stall of the whole machine
  CHECK_FALSE(plant_retransmit.expired(now_ns));
  CHECK_FALSE(drive_sample.expired(now_ns));
  bool sent_again = false;
  while (!sent_again) {
    now_ns += kLongestSleepMs * kMs;
    sent_again = plant_retransmit.expired(now_ns);
    CHECK_FALSE(drive_sample.expired(now_ns));
  }
}

// The tick-cost clock of kiwi-fw --plant sim: time the process spends
// descheduled (a busy desktop) is not the tick's cost, so it is no overrun.
TEST_GROUP(HostThreadCpuClock) {
  static constexpr std::uint32_t kDescheduledNs = 20'000'000;
  static constexpr std::uint32_t kTickPeriodNs = 1'000'000;

  static std::uint32_t cycles_across_a_sleep(const kiwi::hal::MonotonicClock& clock) {
    const std::uint32_t start = clock.cycle_count();
    ::usleep(kDescheduledNs / 1000U);
    return clock.cycle_count() - start;
  }
};

TEST(HostThreadCpuClock, TimeSpentDescheduledIsNotCounted) {
  const kiwi::board::HostThreadCpuClock cpu_clock;
  CHECK(cycles_across_a_sleep(cpu_clock) < kTickPeriodNs);
}

TEST(HostThreadCpuClock, TheWallClockWouldCountItAsAnOverrun) {
  const kiwi::board::HostClock wall_clock;
  CHECK(cycles_across_a_sleep(wall_clock) >= kDescheduledNs);
}

TEST(HostThreadCpuClock, NowIsWallTime) {
  const kiwi::board::HostThreadCpuClock cpu_clock;
  const std::uint64_t before_us = cpu_clock.now_us();
  ::usleep(kDescheduledNs / 1000U);
  CHECK(cpu_clock.now_us() - before_us >= kDescheduledNs / 1000U);
}

// The same clock's arithmetic, with readings chosen by the test: under
// user-mode Linux the thread's CPU time moves in 10 ms steps.
TEST_GROUP(TickCostCounter) {
  static constexpr std::uint64_t kStartNs = 5'000'000'000;
  static constexpr std::uint64_t kCoarseCpuStepNs = 10'000'000;
  static constexpr std::uint64_t kTickWorkNs = 50'000;
  kiwi::board::TickCostCounter counter;

  std::uint32_t cost_of(std::uint64_t cpu_step_ns, std::uint64_t wall_step_ns) {
    const std::uint32_t start = counter.advance(kStartNs, kStartNs);
    return counter.advance(kStartNs + cpu_step_ns, kStartNs + wall_step_ns) - start;
  }
};

TEST(TickCostCounter, AFineCpuClockGivesTheCpuTime) {
  LONGS_EQUAL(kTickWorkNs, cost_of(kTickWorkNs, kTickWorkNs + 3'000));
}

TEST(TickCostCounter, TimeDescheduledCostsNothing) {
  LONGS_EQUAL(kTickWorkNs, cost_of(kTickWorkNs, 20'000'000));
}

TEST(TickCostCounter, ACoarseCpuStepIsBoundedByTheWallTime) {
  LONGS_EQUAL(kTickWorkNs, cost_of(kCoarseCpuStepNs, kTickWorkNs));
}

TEST(TickCostCounter, TheFirstReadingStartsTheCount) {
  LONGS_EQUAL(0, counter.advance(kStartNs, 2 * kStartNs));
}

TEST(TickCostCounter, CostsAddUpAcrossReadings) {
  counter.advance(kStartNs, kStartNs);
  counter.advance(kStartNs + kTickWorkNs, kStartNs + kTickWorkNs);
  LONGS_EQUAL(2 * kTickWorkNs, counter.advance(kStartNs + kCoarseCpuStepNs, kStartNs + 2 * kTickWorkNs));
}

TEST_GROUP(HostWatchdog) {
  static constexpr std::uint32_t kTimeoutMs = 50;
  static constexpr int kKicks = 20;
  std::string marker = temporary_path("kiwi-watchdog-");
  void teardown() override {
    std::remove(marker.c_str());
  }

  static std::uint64_t process_cpu_ns() {
    timespec now{};
    ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
    return static_cast<std::uint64_t>(now.tv_sec) * 1'000'000'000U + static_cast<std::uint64_t>(now.tv_nsec);
  }
  // Work as a stuck main loop does: burns CPU time.
  static void spin_for_cpu_ms(std::uint64_t milliseconds) {
    const std::uint64_t until = process_cpu_ns() + milliseconds * 1'000'000U;
    while (process_cpu_ns() < until) {
    }
  }
  // The exit status of a child that starts the watchdog and runs `body`.
  template <typename Body>
  int status_of_child(Body body) {
    const pid_t child = ::fork();
    if (child == 0) {
      kiwi::board::HostWatchdog watchdog{marker.c_str()};
      watchdog.start(kTimeoutMs);
      body(watchdog);
      ::_exit(0);
    }
    int status = 0;
    ::waitpid(child, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
};

TEST(HostWatchdog, ASpinningProcessThatDoesNotKickEndsAndTheNextStartKnows) {
  LONGS_EQUAL(kiwi::board::HostWatchdog::kExitStatus,
              status_of_child([](kiwi::board::HostWatchdog&) { spin_for_cpu_ms(20 * kTimeoutMs); }));
  kiwi::board::HostWatchdog after_reset{marker.c_str()};
  CHECK(after_reset.caused_last_reset());
  kiwi::board::HostWatchdog after_clean_start{marker.c_str()};
  CHECK_FALSE(after_clean_start.caused_last_reset());
}

TEST(HostWatchdog, KickingKeepsAWorkingProcessAlive) {
  LONGS_EQUAL(0, status_of_child([](kiwi::board::HostWatchdog& watchdog) {
                for (int i = 0; i < kKicks; ++i) {
                  spin_for_cpu_ms(kTimeoutMs / 5);
                  watchdog.kick();
                }
              }));
  kiwi::board::HostWatchdog next{marker.c_str()};
  CHECK_FALSE(next.caused_last_reset());
}

TEST(HostWatchdog, TimeSpentDescheduledOrAsleepIsNotCounted) {
  LONGS_EQUAL(0, status_of_child([](kiwi::board::HostWatchdog&) { ::usleep(10 * kTimeoutMs * 1000); }));
}

TEST_GROUP(HostDriverLines){};

TEST(HostDriverLines, EnableAndFaultAreIndependentState) {
  kiwi::board::HostDriverLines lines;
  CHECK_FALSE(lines.enabled());
  lines.set_enable(true);
  CHECK(lines.enabled());
  CHECK_FALSE(lines.fault_asserted());
  lines.inject_fault(true);
  CHECK(lines.fault_asserted());
}
