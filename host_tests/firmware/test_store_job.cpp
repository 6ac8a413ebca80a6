// The store job: a flash write queued by the CAN poll, run by the main loop
// and answered by the next CAN poll, one at a time.
#include <cstdint>

#include "fake_hal.hpp"
#include "kiwi/firmware/store_job.hpp"

// CppUTest last: it redefines new.
#include "CppUTest/TestHarness.h"

namespace {

class CountingWriter final : public kiwi::firmware::StoreWriter {
 public:
  bool write() override {
    ++writes;
    return succeeds;
  }
  void written(bool succeeded, kiwi::firmware::FrameSender&) override {
    ++answers;
    answered_success = succeeded;
  }
  bool succeeds = true;
  int writes = 0;
  int answers = 0;
  bool answered_success = false;
};

}  // namespace

TEST_GROUP(StoreJob) {
  kiwi::fakes::FakeCan can;
  kiwi::firmware::BadInputCounters bad_input;
  kiwi::firmware::FrameSender out{can, bad_input};
  kiwi::firmware::StoreJob job;
  CountingWriter writer;
};

TEST(StoreJob, NothingRunsOrAnswersUntilQueued) {
  job.run();
  job.answer(out);
  CHECK_FALSE(job.pending());
  LONGS_EQUAL(0, writer.writes);
  LONGS_EQUAL(0, writer.answers);
}

TEST(StoreJob, QueuedItIsWrittenByTheMainLoopAndAnsweredByTheNextPoll) {
  CHECK(job.queue(writer));
  CHECK(job.pending());
  job.answer(out);  // a poll before the main loop ran: nothing to answer yet
  LONGS_EQUAL(0, writer.answers);
  job.run();
  LONGS_EQUAL(1, writer.writes);
  LONGS_EQUAL(0, writer.answers);
  CHECK(job.pending());  // written, not yet answered
  job.answer(out);
  LONGS_EQUAL(1, writer.answers);
  CHECK(writer.answered_success);
  CHECK_FALSE(job.pending());
}

TEST(StoreJob, AFailedWriteIsAnsweredAsFailed) {
  writer.succeeds = false;
  job.queue(writer);
  job.run();
  job.answer(out);
  CHECK_FALSE(writer.answered_success);
}

TEST(StoreJob, OneAtATime) {
  CountingWriter second;
  CHECK(job.queue(writer));
  CHECK_FALSE(job.queue(second));
  job.run();
  CHECK_FALSE(job.queue(second));  // written but not answered
  job.answer(out);
  CHECK(job.queue(second));
  job.run();
  LONGS_EQUAL(1, writer.writes);
  LONGS_EQUAL(1, second.writes);
}

TEST(StoreJob, TheMainLoopWritesAJobOnce) {
  job.queue(writer);
  job.run();
  job.run();
  LONGS_EQUAL(1, writer.writes);
}
