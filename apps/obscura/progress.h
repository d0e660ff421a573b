#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace obscura::cli {

// A one-line progress display on stderr: items done / total, rate and ETA. Silent when
// stderr is not a terminal or when `quiet` is set, so piped output stays clean.
class Progress {
 public:
  Progress(std::string label, size_t total, bool quiet);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void update(size_t done);
  void set_total(size_t total) { total_ = total; }
  void finish();
  // For library callbacks that report (done, total): draws and ends the line at the last item.
  void report(size_t done, size_t total) {
    set_total(total);
    update(done);
    if (done == total) finish();
  }
  bool active() const { return active_; }

 private:
  std::string label_;
  size_t total_;
  bool active_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace obscura::cli
