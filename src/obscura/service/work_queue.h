#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace obscura {

// A fixed pool of worker threads fed by a queue of bounded length. try_push() never
// blocks: when every worker is busy and `capacity` tasks already wait, it refuses, so
// the caller can answer "overloaded" at once instead of letting work pile up.
class BoundedWorkQueue {
 public:
  BoundedWorkQueue(int workers, size_t capacity);
  ~BoundedWorkQueue();  // shutdown()
  BoundedWorkQueue(const BoundedWorkQueue&) = delete;
  BoundedWorkQueue& operator=(const BoundedWorkQueue&) = delete;

  // False when the queue is full or shut down; `task` is then not run (nor moved from).
  bool try_push(std::function<void()>& task);
  // Runs every task already accepted, then joins the workers. Idempotent.
  void shutdown();

  int workers() const { return static_cast<int>(threads_.size()); }
  size_t capacity() const { return capacity_; }
  size_t waiting() const;  // accepted tasks no worker has started
  int busy() const;        // tasks running now

 private:
  void work();

  const size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> tasks_;
  int busy_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace obscura
