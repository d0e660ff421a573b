#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace obscura {

struct LoadTestOptions {
  int concurrency = 1;   // clients sending back to back
  double duration_s = 10;
  // A flood beyond the server's queue: 503 is an expected answer to any request.
  bool overload_expected = false;
  void check() const;
};

// The outcome of one request: its HTTP status (0 when no answer came) and latency, and
// what kind of request it was and the status it should have had.
struct LoadSample {
  int status = 0;
  double seconds = 0;
  std::string kind = "valid";
  int expected_status = 200;
};

struct LoadReport {
  int concurrency = 0;
  double seconds = 0;   // wall time of the run
  long requests = 0;    // valid requests answered 200
  long errors = 0;      // requests answered other than expected, or not at all
  std::map<int, long> statuses;  // every status seen (0: no answer)
  std::map<std::string, std::map<int, long>> statuses_by_kind;
  double requests_per_second = 0;  // of the valid 200s
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, mean_ms = 0, max_ms = 0;  // of the valid 200s

  nlohmann::json to_json() const;
};

// The q-quantile (0..1) of `values` by linear interpolation between order statistics;
// 0 for none.
double quantile(std::vector<double> values, double q);

// Runs options.concurrency threads, each calling `make_sender(thread)` once for its own
// request function and then calling it back to back until the duration is over.
// Requests started before the end are waited for and counted.
LoadReport run_load_test(const LoadTestOptions& options,
                         const std::function<std::function<LoadSample()>(int thread)>& make_sender);

}  // namespace obscura
