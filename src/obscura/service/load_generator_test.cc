#include "obscura/service/load_generator.h"

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "obscura/util/error.h"

namespace obscura {
namespace {

TEST(LoadTest, QuantilesInterpolateBetweenOrderStatistics) {
  EXPECT_EQ(quantile({}, 0.5), 0);
  EXPECT_DOUBLE_EQ(quantile({5}, 0.99), 5);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.0), 1);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 1.0), 4);
  std::vector<double> hundred;
  for (int i = 1; i <= 101; ++i) hundred.push_back(i);
  EXPECT_DOUBLE_EQ(quantile(hundred, 0.99), 100);
}

TEST(LoadTest, CountsSuccessesAndErrorsFromEveryThread) {
  std::atomic<int> calls{0};
  LoadTestOptions options;
  options.concurrency = 3;
  options.duration_s = 0.3;
  const LoadReport report = run_load_test(options, [&](int thread) {
    return [&, thread]() -> LoadSample {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      const int call = calls++;
      if (thread == 2 && call % 2 == 0) throw Error("connection refused");
      return {call % 5 == 0 ? 503 : 200, 0.010};
    };
  });
  EXPECT_EQ(report.concurrency, 3);
  EXPECT_GE(report.seconds, 0.3);
  EXPECT_EQ(report.requests + report.errors, calls.load());
  long summed = 0;
  for (const auto& [status, count] : report.statuses) summed += count;
  EXPECT_EQ(summed, calls.load());
  EXPECT_GT(report.errors, 0);
  EXPECT_GT(report.requests, 10);
  EXPECT_DOUBLE_EQ(report.p50_ms, 10.0);
  EXPECT_NEAR(report.requests_per_second, report.requests / report.seconds, 1e-9);
  EXPECT_EQ(report.to_json()["latency_ms"]["p99"], report.p99_ms);
}

TEST(LoadTest, OptionsAreChecked) {
  LoadTestOptions options;
  options.concurrency = 0;
  EXPECT_THROW(options.check(), Error);
  options = {};
  options.duration_s = 0;
  EXPECT_THROW(options.check(), Error);
}

}  // namespace
}  // namespace obscura
