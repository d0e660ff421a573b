#include "obscura/service/metrics.h"

#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace obscura {
namespace {

bool has_line(const std::string& text, const std::string& line) {
  return text.find("\n" + line + "\n") != std::string::npos;
}

TEST(ServiceMetrics, CountersAndCumulativeHistogramInPrometheusText) {
  ServiceMetrics metrics;
  metrics.record_request("/v1/localize", 200);
  metrics.record_request("/v1/localize", 200);
  metrics.record_request("/v1/localize", 422);
  metrics.record_error("not_in_scheme");
  metrics.record_localization(true, 0.03);   // bucket le=0.05
  metrics.record_localization(false, 0.7);   // bucket le=1
  metrics.record_localization(true, 100.0);  // only +Inf
  metrics.add_in_flight(1);
  const std::string text = metrics.prometheus_text();
  EXPECT_TRUE(has_line(text, "obscura_requests_total{endpoint=\"/v1/localize\",code=\"200\"} 2")) << text;
  EXPECT_TRUE(has_line(text, "obscura_requests_total{endpoint=\"/v1/localize\",code=\"422\"} 1"));
  EXPECT_TRUE(has_line(text, "obscura_errors_total{type=\"not_in_scheme\"} 1"));
  EXPECT_TRUE(has_line(text, "obscura_localizations_total{result=\"localized\"} 2"));
  EXPECT_TRUE(has_line(text, "obscura_localize_duration_seconds_bucket{le=\"0.025\"} 0"));
  EXPECT_TRUE(has_line(text, "obscura_localize_duration_seconds_bucket{le=\"0.05\"} 1"));
  EXPECT_TRUE(has_line(text, "obscura_localize_duration_seconds_bucket{le=\"1\"} 2"));
  EXPECT_TRUE(has_line(text, "obscura_localize_duration_seconds_bucket{le=\"60\"} 2"));
  EXPECT_TRUE(has_line(text, "obscura_localize_duration_seconds_bucket{le=\"+Inf\"} 3"));
  EXPECT_TRUE(has_line(text, "obscura_localize_duration_seconds_count 3"));
  EXPECT_TRUE(has_line(text, "obscura_in_flight_requests 1"));
  EXPECT_NE(text.find("# TYPE obscura_localize_duration_seconds histogram"), std::string::npos);
}

TEST(ServiceMetrics, ConcurrentUpdatesAreAllCounted) {
  ServiceMetrics metrics;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 1000; ++i) metrics.record_request("/healthz", 200);
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_TRUE(has_line(metrics.prometheus_text(), "obscura_requests_total{endpoint=\"/healthz\",code=\"200\"} 4000"));
}

}  // namespace
}  // namespace obscura
