#include "obscura/service/metrics.h"

#include <fmt/format.h>

namespace obscura {

void ServiceMetrics::record_request(std::string_view endpoint, int status) {
  const std::lock_guard lock(mutex_);
  ++requests_[{std::string(endpoint), status}];
}

void ServiceMetrics::record_error(std::string_view type) {
  const std::lock_guard lock(mutex_);
  ++errors_[std::string(type)];
}

void ServiceMetrics::record_localization(bool localized, double seconds) {
  const std::lock_guard lock(mutex_);
  ++(localized ? localized_ : not_localized_);
  for (size_t i = 0; i < kLatencyBuckets.size(); ++i) {
    if (seconds <= kLatencyBuckets[i]) {
      ++bucket_counts_[i];
      break;
    }
  }
  ++latency_count_;
  latency_sum_ += seconds;
}

void ServiceMetrics::add_in_flight(int delta) {
  const std::lock_guard lock(mutex_);
  in_flight_ += delta;
}

std::string ServiceMetrics::prometheus_text() const {
  const std::lock_guard lock(mutex_);
  std::string text;
  auto out = std::back_inserter(text);
  fmt::format_to(out, "# HELP obscura_requests_total HTTP requests answered, by endpoint and status code.\n"
                      "# TYPE obscura_requests_total counter\n");
  for (const auto& [key, count] : requests_) {
    fmt::format_to(out, "obscura_requests_total{{endpoint=\"{}\",code=\"{}\"}} {}\n", key.first, key.second, count);
  }
  fmt::format_to(out, "# HELP obscura_errors_total Refused or failed requests, by error type.\n"
                      "# TYPE obscura_errors_total counter\n");
  for (const auto& [type, count] : errors_) fmt::format_to(out, "obscura_errors_total{{type=\"{}\"}} {}\n", type, count);
  fmt::format_to(out,
                 "# HELP obscura_localizations_total Queries localized or not (answered 200).\n"
                 "# TYPE obscura_localizations_total counter\n"
                 "obscura_localizations_total{{result=\"localized\"}} {}\n"
                 "obscura_localizations_total{{result=\"not_localized\"}} {}\n",
                 localized_, not_localized_);
  fmt::format_to(out, "# HELP obscura_localize_duration_seconds Time in POST /v1/localize from the received body to "
                      "the pose (no network time).\n# TYPE obscura_localize_duration_seconds histogram\n");
  long cumulative = 0;
  for (size_t i = 0; i < kLatencyBuckets.size(); ++i) {
    cumulative += bucket_counts_[i];
    fmt::format_to(out, "obscura_localize_duration_seconds_bucket{{le=\"{}\"}} {}\n", kLatencyBuckets[i], cumulative);
  }
  fmt::format_to(out,
                 "obscura_localize_duration_seconds_bucket{{le=\"+Inf\"}} {}\n"
                 "obscura_localize_duration_seconds_sum {}\n"
                 "obscura_localize_duration_seconds_count {}\n"
                 "# HELP obscura_in_flight_requests Localize requests being processed now.\n"
                 "# TYPE obscura_in_flight_requests gauge\n"
                 "obscura_in_flight_requests {}\n",
                 latency_count_, latency_sum_, latency_count_, in_flight_);
  return text;
}

}  // namespace obscura
