// The composition: what begin() and start() set up on the board.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "app_test_names.hpp"
#include "eigen_checks.hpp"

TEST_GROUP(DriveApplication) {
  AppHarness<> h;
};

TEST(DriveApplication, BeginMakesTheOutputsSafeAndProgramsTheFilters) {
  CHECK(h.app().state() == DriveState::switch_on_disabled);
  check_outputs_off(h, BridgeMode::coast);
  LONGS_EQUAL(4, h.fake.can.filters().size());
  CHECK_TRUE(h.app().parameters_from_defaults());
  LONGS_EQUAL(1, h.app().node_id());
}

TEST(DriveApplication, StartRunsTheTickSource) {
  h.app().start();
  CHECK_TRUE(h.fake.tick.running());
  LONGS_EQUAL(1000, h.fake.tick.period_us());
  h.fake.tick.fire();
  LONGS_EQUAL(1, h.app().tick().tick_count());
}

TEST(DriveApplication, WatchdogIsStartedAndKickedEveryTick) {
  auto config = kiwi::test::test_config();
  config.watchdog_timeout_ms = 20;
  AppHarness<> with_watchdog(config);
  LONGS_EQUAL(20, with_watchdog.fake.watchdog.timeout_ms());
  with_watchdog.tick(7);
  LONGS_EQUAL(7, with_watchdog.fake.watchdog.kicks());
}
