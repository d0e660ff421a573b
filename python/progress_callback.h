#pragma once

#include <cstddef>
#include <functional>
#include <mutex>
#include <optional>

#include <pybind11/pybind11.h>

namespace obscura::python {

// A Python progress callback, progress(done, total), made safe for the library to call
// from worker threads while the GIL is released: each call takes the GIL, and the first
// exception the callback raises is kept (later calls are skipped) and raised by
// rethrow() once the library call has returned, instead of unwinding through it.
class ProgressForwarder {
 public:
  explicit ProgressForwarder(pybind11::object callback) : callback_(std::move(callback)) {}

  std::function<void(size_t, size_t)> function() {
    if (callback_.is_none()) return {};
    return [this](size_t done, size_t total) {
      std::lock_guard lock(mutex_);
      if (error_) return;
      pybind11::gil_scoped_acquire gil;
      try {
        callback_(done, total);
      } catch (pybind11::error_already_set& e) {
        error_ = std::move(e);
      }
    };
  }

  // Call with the GIL held.
  void rethrow() {
    if (error_) throw *error_;
  }

 private:
  pybind11::object callback_;
  std::mutex mutex_;
  std::optional<pybind11::error_already_set> error_;
};

}  // namespace obscura::python
