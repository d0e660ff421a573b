#include "obscura/service/lingering_closer.h"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace obscura {
namespace {

constexpr int kPollMs = 50;

// Reads and drops what is buffered; true while the client keeps the connection open.
bool drain(int socket) {
  char sink[16 << 10];
  for (int reads = 0; reads < 64; ++reads) {
    const ssize_t n = ::recv(socket, sink, sizeof(sink), MSG_DONTWAIT);
    if (n > 0) continue;
    return n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR);
  }
  return true;
}

}  // namespace

LingeringCloser::LingeringCloser(std::chrono::milliseconds linger, size_t capacity)
    : linger_(linger), capacity_(capacity), thread_([this] { run(); }) {}

LingeringCloser::~LingeringCloser() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  thread_.join();
  for (const Entry& entry : entries_) ::close(entry.socket);
}

void LingeringCloser::close(int socket) {
  ::shutdown(socket, SHUT_WR);
  {
    const std::lock_guard lock(mutex_);
    if (!stopping_ && entries_.size() < capacity_) {
      entries_.push_back({socket, std::chrono::steady_clock::now() + linger_});
      wake_.notify_one();
      return;
    }
  }
  ::close(socket);
}

size_t LingeringCloser::lingering() const {
  const std::lock_guard lock(mutex_);
  return entries_.size();
}

void LingeringCloser::run() {
  std::vector<pollfd> polled;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !entries_.empty(); });
      if (stopping_) return;
      polled.clear();
      for (const Entry& entry : entries_) polled.push_back({entry.socket, POLLIN, 0});
    }
    ::poll(polled.data(), polled.size(), kPollMs);
    const auto now = std::chrono::steady_clock::now();
    const std::lock_guard lock(mutex_);
    // Entries only grow at the back while unlocked, so the first polled.size() match.
    size_t kept = 0;
    for (size_t i = 0; i < entries_.size(); ++i) {
      const Entry entry = entries_[i];
      const bool was_polled = i < polled.size();
      const bool open = !was_polled || polled[i].revents == 0 || drain(entry.socket);
      if (open && now < entry.until) {
        entries_[kept++] = entry;
      } else {
        ::close(entry.socket);
      }
    }
    entries_.resize(kept);
  }
}

}  // namespace obscura
