#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <thread>
#include <vector>

namespace obscura {

// Closes answered connections gracefully off the worker threads. Closing a socket whose
// client is still sending (a refused oversized body, a 503 sent before the request was
// read) makes the kernel reset the connection, and the reset can destroy the answer
// before the client reads it. So the write side is shut first and what the client
// still sends is read and dropped, until it closes or `linger` passes; then the socket
// is closed. At most `capacity` sockets linger at once; beyond that they close at once.
class LingeringCloser {
 public:
  LingeringCloser(std::chrono::milliseconds linger, size_t capacity);
  ~LingeringCloser();  // closes every socket still lingering
  LingeringCloser(const LingeringCloser&) = delete;
  LingeringCloser& operator=(const LingeringCloser&) = delete;

  // Takes ownership of `socket` (already answered).
  void close(int socket);
  size_t lingering() const;

 private:
  struct Entry {
    int socket;
    std::chrono::steady_clock::time_point until;
  };
  void run();

  const std::chrono::milliseconds linger_;
  const size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<Entry> entries_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace obscura
