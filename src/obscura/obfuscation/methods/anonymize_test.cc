// Selective anonymization and the text filter against the detectors themselves: every
// region they report is filled, and they find nothing afterwards.

#include <filesystem>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "obscura/detection/face_detector.h"
#include "obscura/detection/object_detector.h"
#include "obscura/detection/text_detector.h"
#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/testing/scenes.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

const fs::path kPersonPhoto = "/usr/share/darknet/data/person.jpg";

ObfuscatedImage run(const std::string& scheme, const cv::Mat& image, const std::string& name = "image.jpg") {
  const auto obfuscator = make_obfuscator(ObfuscationScheme::parse(scheme), testing::shared_models_dir());
  return obfuscator->apply(image, {testing::shared_models_dir(), 0, name});
}

// Two lines of text rendered onto a real photo (a fountain facade). `boxes` receives
// their extents, `ink` (when given) the pixels the letters changed clearly.
cv::Mat photo_with_text(std::vector<cv::Rect>* boxes, cv::Mat* ink = nullptr) {
  const cv::Mat original = read_image(testing::shared_data_dir() / "strecha/fountain-P11/images/0005.jpg");
  cv::Mat image = original.clone();
  const auto put = [&](const std::string& text, cv::Point origin, double scale, int thickness, cv::Scalar colour) {
    int baseline = 0;
    const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_DUPLEX, scale, thickness, &baseline);
    cv::putText(image, text, origin, cv::FONT_HERSHEY_DUPLEX, scale, colour, thickness, cv::LINE_AA);
    boxes->emplace_back(origin.x, origin.y - size.height, size.width, size.height + baseline);
  };
  put("PRIVATE 1234", cv::Point(200, 900), 3.0, 6, cv::Scalar(20, 20, 20));
  put("Obscura", cv::Point(900, 300), 2.0, 4, cv::Scalar(250, 250, 250));
  if (ink) {
    cv::Mat difference;
    cv::absdiff(image, original, difference);
    cv::cvtColor(difference, difference, cv::COLOR_BGR2GRAY);
    *ink = difference > 40;
  }
  return image;
}

double overlap(const cv::Rect2f& a, const cv::Rect& b) {
  const cv::Rect2f bf(b);
  const float intersection = (a & bf).area();
  return intersection / std::min(a.area(), bf.area());
}

bool any_text_over(const std::vector<Detection>& detections, const std::vector<cv::Rect>& boxes) {
  for (const Detection& d : detections)
    for (const cv::Rect& box : boxes)
      if (overlap(d.box, box) > 0.3) return true;
  return false;
}

// Every pixel inside each detection is black in `image` and marked in `mask`.
void expect_filled(const std::vector<Detection>& detections, const ObfuscatedImage& result) {
  const cv::Mat regions = detection_mask(detections, result.image.size());
  cv::Mat grey;
  cv::cvtColor(result.image, grey, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero(grey & regions), 0);
  EXPECT_EQ(cv::countNonZero(regions & ~result.mask), 0);
}

TEST(Anonymize, FillsEveryDetectedPersonAnimalAndFace) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  if (!fs::exists(kPersonPhoto)) GTEST_SKIP() << kPersonPhoto << " not found (Debian package darknet)";
  const cv::Mat image = read_image(kPersonPhoto);
  const ObjectDetector objects(testing::shared_models_dir());
  const FaceDetector faces(testing::shared_models_dir());
  std::vector<Detection> before = objects.detect(image);
  const std::vector<Detection> face_boxes = faces.detect(image);
  before.insert(before.end(), face_boxes.begin(), face_boxes.end());
  std::set<std::string> labels;
  for (const Detection& d : before) labels.insert(d.label);
  ASSERT_TRUE(labels.count("person") && labels.count("dog") && labels.count("horse") && labels.count("face"));

  const ObfuscatedImage result = run("anonymize(fill=single)", image, "person.jpg");
  expect_filled(before, result);
  // Nothing of the anonymized classes is found afterwards.
  for (const Detection& d : objects.detect(result.image)) {
    EXPECT_TRUE(d.label != "person" && d.label != "dog" && d.label != "horse" && d.label != "sheep")
        << d.label << " " << d.score;
  }
  EXPECT_TRUE(faces.detect(result.image).empty());
  // Most of the photo is untouched.
  EXPECT_LT(cv::countNonZero(result.mask) / double(image.total()), 0.5);

  // Inpainting changes only masked pixels, and what it puts there is not black.
  const ObfuscatedImage inpainted = run("anonymize(fill=inpaint)", image, "person.jpg");
  EXPECT_TRUE(cv::countNonZero(inpainted.mask != result.mask) == 0);
  cv::Mat difference;
  cv::absdiff(inpainted.image, image, difference);
  cv::cvtColor(difference, difference, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero(difference & ~inpainted.mask), 0);
  cv::Mat grey;
  cv::cvtColor(inpainted.image, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::mean(grey, inpainted.mask)[0], 60);

  // GrabCut silhouettes stay inside the (grown) boxes and cover less than them.
  const ObfuscatedImage refined = run("anonymize(shape=refined,classes=person,dog,horse)", image, "person.jpg");
  EXPECT_GT(cv::countNonZero(refined.mask), 0);
  EXPECT_EQ(cv::countNonZero(refined.mask & ~result.mask), 0);
  EXPECT_LT(cv::countNonZero(refined.mask), 0.9 * cv::countNonZero(result.mask));
}

TEST(Anonymize, FillsRenderedTextAndLeavesNoneDetectable) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  std::vector<cv::Rect> boxes;
  cv::Mat ink;
  const cv::Mat image = photo_with_text(&boxes, &ink);
  const TextDetector text(testing::shared_models_dir());
  const std::vector<Detection> before = text.detect(image);
  ASSERT_TRUE(any_text_over(before, boxes));
  const ObfuscatedImage result = run("anonymize(classes=text)", image);
  expect_filled(before, result);
  // Every letter pixel is covered.
  EXPECT_GT(cv::countNonZero(ink), 5000);
  EXPECT_EQ(cv::countNonZero(ink & ~result.mask), 0);
  EXPECT_TRUE(text.detect(result.image).empty());
}

TEST(Anonymize, TilesFindFacesTooSmallForTheWholeImage) {
  OBSCURA_REQUIRE_MODELS();
  const testing::SmallFaceScene scene = testing::small_face_scene();
  if (scene.image.empty()) GTEST_SKIP() << "needs ../shared/data and /usr/share/darknet/data/person.jpg";
  const cv::Rect face = cv::Rect(scene.face) & cv::Rect(0, 0, scene.image.cols, scene.image.rows);
  const ObfuscatedImage whole = run("anonymize(classes=face)", scene.image);
  EXPECT_LT(cv::countNonZero(whole.mask(face)), face.area() / 4) << "the whole-image pass misses the face";
  const ObfuscatedImage tiled = run("anonymize(classes=face,tile=1280)", scene.image);
  EXPECT_EQ(cv::countNonZero(tiled.mask(face)), face.area());
  cv::Mat changed;
  cv::absdiff(tiled.image, scene.image, changed);
  cv::cvtColor(changed, changed, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero(changed & ~tiled.mask), 0) << "nothing changes outside the regions";
  EXPECT_GT(cv::countNonZero(changed(face)), face.area() / 2) << "the face is filled";
  EXPECT_THROW(run("anonymize(tile=8)", scene.image), Error);
}

TEST(TextFilter, SegmentsKeepNoDetectableText) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  std::vector<cv::Rect> boxes;
  cv::Mat ink;
  const cv::Mat image = photo_with_text(&boxes, &ink);
  const TextDetector text(testing::shared_models_dir());
  for (const std::string render : {"borders", "masks"}) {
    const ObfuscatedImage filtered = run("segment(render=" + render + ",text-filter=1)", image);
    cv::Mat input = filtered.image;
    if (input.channels() == 1) cv::cvtColor(input, input, cv::COLOR_GRAY2BGR);
    EXPECT_FALSE(any_text_over(text.detect(input), boxes)) << render;
    // All letter pixels of a line lie in one segment: no letter is a segment of its own.
    for (const cv::Rect& box : boxes) {
      double low = 0, high = 0;
      cv::minMaxLoc(filtered.labels(box), &low, &high, nullptr, nullptr, ink(box));
      EXPECT_EQ(low, high) << render;
    }
    // The mask says where the filter filled: every letter, and a small part of the image.
    ASSERT_EQ(filtered.mask.size(), image.size()) << render;
    EXPECT_EQ(cv::countNonZero(ink & ~filtered.mask), 0) << render;
    EXPECT_LT(cv::countNonZero(filtered.mask), 0.2 * image.total()) << render;
  }
  EXPECT_TRUE(run("segment(render=borders)", image).mask.empty()) << "no filter, nothing hidden";
}

TEST(TextFilter, LabelMapsKeepNoLetterShapes) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  std::vector<cv::Rect> boxes;
  cv::Mat ink;
  const cv::Mat image = photo_with_text(&boxes, &ink);
  // A label map with the letters as their own label, as a segmenter might give.
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  cv::Mat classes(image.size(), CV_8UC1, cv::Scalar(1));
  for (const cv::Rect& box : boxes) {
    cv::Mat letters = (grey(box) < 60) | (grey(box) > 240);
    classes(box).setTo(2, letters);
  }
  const fs::path dir = testing::temp_dir("text_filter_labels");
  write_image(dir / "text.png", classes, ImageFormat::png);
  const ObfuscatedImage plain = run("labels(dir=" + dir.string() + ")", image, "text.jpg");
  const ObfuscatedImage filtered = run("labels(dir=" + dir.string() + ",text-filter=1)", image, "text.jpg");
  for (const cv::Rect& box : boxes) {
    EXPECT_GT(box.area() - cv::countNonZero(plain.image(box)), 100);  // letters outlined
  }
  // Filtered: no border pixel anywhere on the letters.
  EXPECT_EQ(cv::countNonZero(ink & (filtered.image == 0)), 0);
  EXPECT_TRUE(plain.mask.empty());
  ASSERT_FALSE(filtered.mask.empty());
  EXPECT_EQ(cv::countNonZero(ink & ~filtered.mask), 0);
}

}  // namespace
}  // namespace obscura
