// Tiled detection: the tile grid's geometry, merging on a synthetic detector with known
// truth, and a real face too small for YuNet at the whole-image scale.

#include "obscura/detection/tiled_detection.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "obscura/detection/face_detector.h"
#include "obscura/testing/scenes.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

TEST(DetectionTiles, CoverTheImageWithTheRequestedOverlap) {
  TilingOptions options;
  options.tile_size = 1280;
  for (const cv::Size size : {cv::Size(4000, 3000), cv::Size(3200, 1281), cv::Size(1300, 5000), cv::Size(1281, 900)}) {
    const std::vector<cv::Rect> tiles = detection_tiles(size, options);
    ASSERT_FALSE(tiles.empty()) << size;
    cv::Mat covered(size, CV_8UC1, cv::Scalar(0));
    for (const cv::Rect& tile : tiles) {
      EXPECT_EQ(tile & cv::Rect(cv::Point(), size), tile) << "inside the image";
      EXPECT_EQ(tile.width, std::min(1280, size.width));
      EXPECT_EQ(tile.height, std::min(1280, size.height));
      covered(tile).setTo(255);
      // Horizontal neighbours share at least a quarter of the side.
      for (const cv::Rect& other : tiles) {
        if (other.y == tile.y && other.x > tile.x && other.x - tile.x < tile.width) {
          EXPECT_GE(tile.x + tile.width - other.x, 0.25 * 1280 - 1) << size;
        }
      }
    }
    EXPECT_EQ(cv::countNonZero(covered), size.area()) << size;
  }
  EXPECT_EQ(detection_tiles(cv::Size(4000, 3000), TilingOptions{}).size(), 0u) << "off by default";
  EXPECT_EQ(detection_tiles(cv::Size(1280, 1000), options).size(), 0u) << "image no larger than a tile";
  options.tile_size = 10;
  EXPECT_THROW(detection_tiles(cv::Size(100, 100), options), Error);
}

// A stand-in detector with a fixed 64x64 input: it sees bright blobs of the downscaled
// image, and only those at least 3x3 there.
std::vector<Detection> blob_detector(const cv::Mat& image) {
  const double scale = 64.0 / std::max(image.cols, image.rows);
  cv::Mat small, binary;
  cv::resize(image, small, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::threshold(small, binary, 128, 255, cv::THRESH_BINARY);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(binary, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  std::vector<Detection> found;
  for (const auto& contour : contours) {
    const cv::Rect box = cv::boundingRect(contour);
    if (box.width < 3 || box.height < 3) continue;
    Detection detection;
    detection.label = "blob";
    detection.score = static_cast<float>(box.area());
    detection.box = cv::Rect2f(static_cast<float>(box.x / scale), static_cast<float>(box.y / scale),
                               static_cast<float>(box.width / scale), static_cast<float>(box.height / scale));
    found.push_back(detection);
  }
  return found;
}

TEST(DetectTiled, FindsSmallObjectsAndMergesLargeOnes) {
  cv::Mat image(2000, 3000, CV_8UC1, cv::Scalar(0));
  const cv::Rect small(2100, 1500, 60, 60);    // 1.3 px at the whole-image scale, 6 px in a 640 tile
  const cv::Rect large(500, 300, 1400, 1200);  // crosses tile borders
  image(small).setTo(255);
  image(large).setTo(255);

  const std::vector<Detection> whole = blob_detector(image);
  ASSERT_EQ(whole.size(), 1u) << "the small blob is invisible to the whole-image pass";

  TilingOptions options;
  options.tile_size = 640;
  const std::vector<Detection> tiled = detect_tiled(image, blob_detector, options);
  int on_small = 0, on_large = 0;
  for (const Detection& detection : tiled) {
    const float covered_small = (detection.box & cv::Rect2f(small)).area() / small.area();
    if (covered_small > 0.8f) ++on_small;
    if ((detection.box & cv::Rect2f(large)).area() > 0) ++on_large;
    // Every detection lies on one of the blobs, in image coordinates.
    EXPECT_TRUE(covered_small > 0.5f || (detection.box & cv::Rect2f(large)).area() > 0.5f * detection.box.area());
  }
  EXPECT_EQ(on_small, 1) << "found once, not once per overlapping tile";
  EXPECT_EQ(on_large, 1) << "tile fragments inside the whole-image box are merged into it";
}

TEST(DetectTiled, FindsAFaceTooSmallForTheWholeImagePass) {
  OBSCURA_REQUIRE_MODELS();
  const testing::SmallFaceScene scene = testing::small_face_scene();
  if (scene.image.empty()) GTEST_SKIP() << "needs ../shared/data and /usr/share/darknet/data/person.jpg";
  const FaceDetector detector(testing::shared_models_dir());
  const auto detect = [&](const cv::Mat& image) { return detector.detect(image); };
  const auto hits_face = [&](const std::vector<Detection>& detections) {
    int hits = 0;
    for (const Detection& d : detections) hits += (d.box & scene.face).area() > 0.4f * scene.face.area();
    return hits;
  };
  EXPECT_EQ(hits_face(detector.detect(scene.image)), 0) << "at 640/4000 the face is 7 px";
  TilingOptions options;
  options.tile_size = 1280;
  EXPECT_EQ(hits_face(detect_tiled(scene.image, detect, options)), 1)
      << "found, and once although several tiles hold it";
}

}  // namespace
}  // namespace obscura
