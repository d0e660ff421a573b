#include "obscura/service/work_queue.h"

#include <atomic>
#include <chrono>
#include <future>

#include <gtest/gtest.h>

#include "obscura/util/error.h"

namespace obscura {
namespace {

using namespace std::chrono_literals;

// Waits (bounded) until `condition` holds.
template <typename F>
bool eventually(F&& condition) {
  for (int i = 0; i < 500; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return condition();
}

TEST(BoundedWorkQueue, RefusesWhenWorkersAreBusyAndTheQueueIsFull) {
  BoundedWorkQueue queue(2, 1);
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::atomic<int> done{0};
  auto blocking = [&] {
    released.wait();
    ++done;
  };
  std::function<void()> task;
  for (int i = 0; i < 2; ++i) {
    task = blocking;
    ASSERT_TRUE(queue.try_push(task)) << i;
  }
  ASSERT_TRUE(eventually([&] { return queue.busy() == 2; }));
  task = blocking;
  EXPECT_TRUE(queue.try_push(task));  // waits in the one queue slot
  EXPECT_EQ(queue.waiting(), 1u);
  task = blocking;
  EXPECT_FALSE(queue.try_push(task));  // full
  EXPECT_TRUE(static_cast<bool>(task)) << "a refused task is left to the caller";
  release.set_value();
  ASSERT_TRUE(eventually([&] { return done == 3; }));
  task = [&] { ++done; };
  EXPECT_TRUE(queue.try_push(task));  // room again
  ASSERT_TRUE(eventually([&] { return done == 4; }));
}

TEST(BoundedWorkQueue, ShutdownFinishesAcceptedTasksThenRefuses) {
  std::atomic<int> done{0};
  BoundedWorkQueue queue(1, 4);
  for (int i = 0; i < 4; ++i) {
    std::function<void()> task = [&] {
      std::this_thread::sleep_for(20ms);
      ++done;
    };
    ASSERT_TRUE(queue.try_push(task));
  }
  queue.shutdown();
  EXPECT_EQ(done, 4);
  std::function<void()> late = [&] { ++done; };
  EXPECT_FALSE(queue.try_push(late));
  queue.shutdown();  // idempotent
}

TEST(BoundedWorkQueue, AThrowingTaskLeavesTheWorkerRunning) {
  BoundedWorkQueue queue(1, 2);
  std::atomic<bool> ran{false};
  std::function<void()> throwing = [] { throw Error("boom"); };
  std::function<void()> after = [&] { ran = true; };
  ASSERT_TRUE(queue.try_push(throwing));
  ASSERT_TRUE(queue.try_push(after));
  queue.shutdown();
  EXPECT_TRUE(ran);
}

TEST(BoundedWorkQueue, NeedsAWorker) { EXPECT_THROW(BoundedWorkQueue(0, 1), Error); }

}  // namespace
}  // namespace obscura
