#pragma once

#include <array>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>

namespace obscura {

// Counters a replica exposes on GET /metrics in the Prometheus text format (0.0.4):
// requests by endpoint and status code, errors by type, localization outcomes, a
// latency histogram of POST /v1/localize, and the requests in flight. Safe to update
// from every worker thread at once.
class ServiceMetrics {
 public:
  // Upper bounds (seconds) of the latency histogram's buckets; +Inf is implied.
  static constexpr std::array<double, 12> kLatencyBuckets = {0.01, 0.025, 0.05, 0.1, 0.25, 0.5,
                                                             1.0,  2.5,   5.0,  10.0, 30.0, 60.0};

  // `endpoint` is a route ("/v1/localize") or "other" for unknown paths, so clients
  // cannot grow the label set.
  void record_request(std::string_view endpoint, int status);
  void record_error(std::string_view type);
  void record_localization(bool localized, double seconds);
  void add_in_flight(int delta);

  std::string prometheus_text() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::pair<std::string, int>, long> requests_;
  std::map<std::string, long> errors_;
  long localized_ = 0, not_localized_ = 0;
  std::array<long, kLatencyBuckets.size()> bucket_counts_{};  // not cumulative
  long latency_count_ = 0;
  double latency_sum_ = 0;
  int in_flight_ = 0;
};

}  // namespace obscura
