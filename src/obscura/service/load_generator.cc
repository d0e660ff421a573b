#include "obscura/service/load_generator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <numeric>
#include <thread>

#include "obscura/util/error.h"

namespace obscura {

void LoadTestOptions::check() const {
  if (concurrency < 1 || concurrency > 1024) fail("--concurrency {}: expected 1..1024", concurrency);
  if (!(duration_s > 0)) fail("--duration {}: expected a positive number of seconds", duration_s);
}

nlohmann::json LoadReport::to_json() const {
  nlohmann::json status_counts = nlohmann::json::object();
  for (const auto& [status, count] : statuses) status_counts[std::to_string(status)] = count;
  nlohmann::json by_kind = nlohmann::json::object();
  for (const auto& [kind, counts] : statuses_by_kind) {
    for (const auto& [status, count] : counts) by_kind[kind][std::to_string(status)] = count;
  }
  return {{"concurrency", concurrency},
          {"seconds", seconds},
          {"requests", requests},
          {"errors", errors},
          {"statuses", status_counts},
          {"statuses_by_kind", by_kind},
          {"requests_per_second", requests_per_second},
          {"latency_ms", {{"p50", p50_ms}, {"p90", p90_ms}, {"p99", p99_ms}, {"mean", mean_ms}, {"max", max_ms}}}};
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const double position = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(position));
  const size_t above = std::min(below + 1, values.size() - 1);
  return values[below] + (position - static_cast<double>(below)) * (values[above] - values[below]);
}

LoadReport run_load_test(const LoadTestOptions& options,
                         const std::function<std::function<LoadSample()>(int thread)>& make_sender) {
  options.check();
  std::vector<std::vector<LoadSample>> samples(options.concurrency);
  std::vector<std::function<LoadSample()>> senders;
  for (int t = 0; t < options.concurrency; ++t) senders.push_back(make_sender(t));

  const auto start = std::chrono::steady_clock::now();
  const auto end = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                               std::chrono::duration<double>(options.duration_s));
  std::vector<std::thread> threads;
  for (int t = 0; t < options.concurrency; ++t) {
    threads.emplace_back([&, t] {
      while (std::chrono::steady_clock::now() < end) {
        try {
          samples[t].push_back(senders[t]());
        } catch (const std::exception&) {
          samples[t].push_back({});
        }
      }
    });
  }
  for (std::thread& thread : threads) thread.join();

  LoadReport report;
  report.concurrency = options.concurrency;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::vector<double> latencies_ms;
  for (const std::vector<LoadSample>& thread_samples : samples) {
    for (const LoadSample& sample : thread_samples) {
      ++report.statuses[sample.status];
      ++report.statuses_by_kind[sample.kind][sample.status];
      const bool expected =
          sample.status == sample.expected_status || (options.overload_expected && sample.status == 503);
      if (!expected) ++report.errors;
      if (sample.kind == "valid" && sample.status == 200) latencies_ms.push_back(sample.seconds * 1000.0);
    }
  }
  report.requests = static_cast<long>(latencies_ms.size());
  report.requests_per_second = report.seconds > 0 ? report.requests / report.seconds : 0;
  report.p50_ms = quantile(latencies_ms, 0.5);
  report.p90_ms = quantile(latencies_ms, 0.9);
  report.p99_ms = quantile(latencies_ms, 0.99);
  if (!latencies_ms.empty()) {
    report.mean_ms = std::accumulate(latencies_ms.begin(), latencies_ms.end(), 0.0) / latencies_ms.size();
    report.max_ms = *std::max_element(latencies_ms.begin(), latencies_ms.end());
  }
  return report;
}

}  // namespace obscura
