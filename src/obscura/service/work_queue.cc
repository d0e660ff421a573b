#include "obscura/service/work_queue.h"

#include "obscura/util/error.h"

namespace obscura {

BoundedWorkQueue::BoundedWorkQueue(int workers, size_t capacity) : capacity_(capacity) {
  if (workers < 1) fail("--threads must be at least 1, got {}", workers);
  for (int i = 0; i < workers; ++i) threads_.emplace_back([this] { work(); });
}

BoundedWorkQueue::~BoundedWorkQueue() { shutdown(); }

bool BoundedWorkQueue::try_push(std::function<void()>& task) {
  {
    const std::lock_guard lock(mutex_);
    if (stopping_) return false;
    // A task waits only when no worker is free to take it at once.
    const size_t free_workers = threads_.size() - static_cast<size_t>(busy_);
    if (tasks_.size() >= free_workers + capacity_) return false;
    tasks_.push_back(std::move(task));
  }
  wake_.notify_one();
  return true;
}

void BoundedWorkQueue::shutdown() {
  {
    const std::lock_guard lock(mutex_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
  }
  wake_.notify_all();
  for (std::thread& thread : threads_) {
    if (thread.joinable()) thread.join();
  }
  const std::lock_guard lock(mutex_);
  threads_.clear();
}

size_t BoundedWorkQueue::waiting() const {
  const std::lock_guard lock(mutex_);
  return tasks_.size();
}

int BoundedWorkQueue::busy() const {
  const std::lock_guard lock(mutex_);
  return busy_;
}

void BoundedWorkQueue::work() {
  for (;;) {
    std::function<void()> task;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !tasks_.empty(); });
      if (tasks_.empty()) return;  // stopping and drained
      task = std::move(tasks_.front());
      tasks_.pop_front();
      ++busy_;
    }
    try {
      task();
    } catch (...) {
      // A failing task must not take its worker down with it; tasks report their own errors.
    }
    const std::lock_guard lock(mutex_);
    --busy_;
  }
}

}  // namespace obscura
