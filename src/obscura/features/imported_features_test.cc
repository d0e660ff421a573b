#include "obscura/features/imported_features.h"

#include <gtest/gtest.h>

#include "obscura/features/hloc_h5.h"
#include "obscura/features/hloc_pairs.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

Features features_of(int n, int dim, cv::Size size) {
  Features features;
  for (int i = 0; i < n; ++i) features.keypoints.push_back({10.5f + i, 20.5f, 0, 0, 1});
  features.descriptors = cv::Mat::ones(n, dim, CV_32F);
  features.image_size = size;
  return features;
}

TEST(ImportedFeatures, SignatureNamesTheFileAndDescriptorsAndQueriesAreCheckedAgainstIt) {
  const fs::path dir = testing::temp_dir("imported_features");
  write_hloc_features(dir / "feats-superpoint-n4096.h5",
                      {{"db/a.jpg", features_of(3, 256, {640, 480})}, {"q.jpg", features_of(2, 256, {640, 480})},
                       {"odd.jpg", features_of(2, 128, {640, 480})}});
  const ImportedFeatures imported(dir / "feats-superpoint-n4096.h5");
  EXPECT_EQ(imported.signature(), "hloc:feats-superpoint-n4096:256xfloat32");  // from db/a.jpg, first by name
  EXPECT_TRUE(imported.has("db/a.jpg"));
  const Features a = imported.of("db/a.jpg", cv::Size(640, 480));
  EXPECT_EQ(a.extractor, imported.signature());
  EXPECT_EQ(a.keypoints[0].x, 10.5f);
  EXPECT_NE(testing::error_of([&] { imported.of("db/a.jpg", cv::Size(1280, 960)); })
                .find("db/a.jpg/image_size: 640x480, but the image is 1280x960"),
            std::string::npos);
  EXPECT_NE(testing::error_of([&] { imported.of("odd.jpg"); }).find("descriptors are 128xfloat32"), std::string::npos);
  EXPECT_NE(testing::error_of([&] { imported.of("absent.jpg"); }).find("no features for image absent.jpg"),
            std::string::npos);
  EXPECT_EQ(hloc_file_option("hloc:x/f.h5", "--features"), fs::path("x/f.h5"));
  EXPECT_FALSE(hloc_file_option("sift", "--features"));
  EXPECT_NE(testing::error_of([] { hloc_file_option("hloc:", "--retrieval"); }).find("--retrieval hloc:FILE"),
            std::string::npos);
}

TEST(HlocPairs, ReadsEachQuerysPartnersInOrderAndNamesABadLine) {
  const fs::path dir = testing::temp_dir("hloc_pairs");
  write_hloc_pairs(dir / "pairs.txt", {{"q1.jpg", "db/b.jpg"}, {"q1.jpg", "db/a.jpg"}, {"q2.jpg", "db/a.jpg"}});
  write_file_atomic(dir / "more.txt", read_file(dir / "pairs.txt") + "# comment\n\nq1.jpg db/b.jpg\n");
  const HlocPairs pairs = read_hloc_pairs(dir / "more.txt");
  EXPECT_EQ(pairs.at("q1.jpg"), (std::vector<std::string>{"db/b.jpg", "db/a.jpg"}));
  EXPECT_EQ(pairs.at("q2.jpg"), (std::vector<std::string>{"db/a.jpg"}));
  write_file_atomic(dir / "bad.txt", "q1.jpg a.jpg\nq1.jpg\n");
  EXPECT_NE(testing::error_of([&] { read_hloc_pairs(dir / "bad.txt"); }).find("bad.txt:2: expected two image names"),
            std::string::npos);
}

}  // namespace
}  // namespace obscura
