#include "obscura/retrieval/imported_retrieval.h"

#include <gtest/gtest.h>

#include "obscura/features/hloc_h5.h"
#include "obscura/testing/testing.h"

namespace obscura {
namespace {

TEST(ImportedRetrieval, ShortlistsByNormalisedDotProductSkippingTheQueryAndUnknownNames) {
  const auto file = testing::temp_dir("imported_retrieval") / "global.h5";
  write_hloc_global_descriptors(file, {{"q.jpg", Eigen::Vector3f(1, 0, 0)},
                                       {"near.jpg", Eigen::Vector3f(10, 1, 0)},   // long but close in angle
                                       {"mid.jpg", Eigen::Vector3f(1, 1, 0)},
                                       {"far.jpg", Eigen::Vector3f(0, 0, 1)}});
  const ImportedRetrieval retrieval(file);
  EXPECT_EQ(retrieval.shortlist("q.jpg", {"far.jpg", "mid.jpg", "q.jpg", "near.jpg", "unknown.jpg"}, 2),
            (std::vector<std::string>{"near.jpg", "mid.jpg"}));
  EXPECT_NE(testing::error_of([&] { retrieval.shortlist("other.jpg", {"near.jpg"}, 2); })
                .find("no global descriptor for query other.jpg"),
            std::string::npos);
}

}  // namespace
}  // namespace obscura
