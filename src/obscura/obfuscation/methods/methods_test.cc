// Every method on real photos: sizes, value sets, determinism, grey input, and the
// properties each scheme promises.

#include <filesystem>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/methods/blur.h"
#include "obscura/obfuscation/connected_segments.h"
#include "obscura/obfuscation/label_rendering.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/obfuscation/methods/pixelize.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

cv::Mat lund_image() { return read_image(testing::shared_data_dir() / "lund/images/01.jpg"); }

bool identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

ObfuscatedImage run(const std::string& scheme, const cv::Mat& image, uint64_t seed = 0,
                    const std::string& name = "01.jpg") {
  const auto obfuscator = make_obfuscator(ObfuscationScheme::parse(scheme), testing::shared_models_dir());
  return obfuscator->apply(image, {testing::shared_models_dir(), seed, name});
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

struct Case {
  std::string scheme;
  bool two_valued;
  bool has_labels;
  bool needs_models;
};

TEST(Methods, EveryMethodKeepsSizeAndTypeOnColourAndGrey) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat colour = lund_image();
  cv::Mat grey;
  cv::cvtColor(colour, grey, cv::COLOR_BGR2GRAY);
  const std::vector<Case> cases = {
      {"original", false, false, false},
      {"blur(ksize=41)", false, false, false},
      {"blur(ksize=81)", false, false, false},
      {"pixelize(factor=10)", false, false, false},
      {"pixelize(factor=20)", false, false, false},
      {"canny", true, false, false},
      {"edges-ldc", true, false, true},
      {"segment(granularity=coarse,render=masks)", false, true, false},
      {"segment(granularity=fine,render=borders)", true, true, false},
      {"anonymize", false, false, true},
  };
  for (const Case& c : cases) {
    if (c.needs_models && testing::shared_models_dir().empty()) continue;
    const auto obfuscator = make_obfuscator(ObfuscationScheme::parse(c.scheme), testing::shared_models_dir());
    const ObfuscationContext context{testing::shared_models_dir(), 0, "01.jpg"};
    for (const cv::Mat& input : {colour, grey}) {
      const ObfuscatedImage result = obfuscator->apply(input, context);
      EXPECT_EQ(result.image.size(), input.size()) << c.scheme;
      EXPECT_EQ(result.image.type(), c.two_valued ? CV_8UC1 : CV_8UC3) << c.scheme;
      EXPECT_EQ(result.two_valued, c.two_valued) << c.scheme;
      if (c.two_valued) {
        EXPECT_TRUE(is_two_valued(result.image)) << c.scheme;
        // Black lines on white: mostly white, but not empty.
        const double black = 1.0 - cv::countNonZero(result.image) / double(result.image.total());
        EXPECT_GT(black, 0.002) << c.scheme;
        EXPECT_LT(black, 0.25) << c.scheme;
      }
      EXPECT_EQ(!result.labels.empty(), c.has_labels) << c.scheme;
      if (c.has_labels) {
        EXPECT_EQ(result.labels.size(), input.size());
        EXPECT_EQ(result.labels.type(), CV_32SC1);
      }
      // Deterministic: the same input and seed give the same output.
      EXPECT_TRUE(identical(result.image, obfuscator->apply(input, context).image)) << c.scheme;
    }
  }
  // BGRA input is accepted too; 16-bit is refused clearly.
  cv::Mat bgra;
  cv::cvtColor(colour, bgra, cv::COLOR_BGR2BGRA);
  EXPECT_TRUE(identical(run("original", bgra).image, colour));
  cv::Mat deep;
  colour.convertTo(deep, CV_16UC3);
  EXPECT_NE(error_of([&] { run("blur", deep); }).find("16-bit"), std::string::npos);
}

// Our CLAHE + fused Gaussian + Canny against the same pipeline of OpenCV calls.
TEST(Methods, CannyEqualsOpenCvsPipeline) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat image = lund_image();
  cv::Mat grey, equalized, smoothed, edges;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  cv::createCLAHE(2.0, cv::Size(8, 8))->apply(grey, equalized);
  cv::GaussianBlur(equalized, smoothed, cv::Size(3, 3), 0);
  cv::Canny(smoothed, edges, 100, 200, 3, /*L2gradient=*/false);
  const cv::Mat expected = 255 - edges;
  EXPECT_TRUE(identical(run("canny", image).image, expected));
  cv::Mat other;
  cv::Canny(smoothed, other, 60, 150, 3, false);
  EXPECT_TRUE(identical(run("canny(low=60,high=150)", image).image, 255 - other));
}

TEST(Methods, FastBlurMatchesTheFullConvolution) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat image = lund_image();
  for (int ksize : {41, 81}) {
    BlurOptions fast;
    fast.ksize = ksize;
    BlurOptions exact = fast;
    exact.exact = true;
    cv::Mat difference;
    cv::absdiff(gaussian_blur(image, fast), gaussian_blur(image, exact), difference);
    EXPECT_LT(cv::mean(difference.reshape(1))[0], 0.5) << ksize;
    // Larger differences only in a few pixels (at the image border, where the reflected
    // border is resampled too).
    EXPECT_LT(cv::countNonZero(difference.reshape(1) > 2) / double(difference.total() * 3), 0.01) << ksize;
    double max_difference = 0;
    cv::minMaxLoc(difference.reshape(1), nullptr, &max_difference);
    EXPECT_LE(max_difference, 12) << ksize;
  }
  // The blur really is that strong: a step becomes a ramp about 2.5 sigma wide.
  cv::Mat step(200, 400, CV_8UC3, cv::Scalar::all(0));
  step(cv::Rect(200, 0, 200, 200)).setTo(cv::Scalar::all(255));
  BlurOptions blur81;
  const cv::Mat blurred = gaussian_blur(step, blur81);
  EXPECT_NEAR(blurred.at<cv::Vec3b>(100, 200)[0], 128, 8);
  EXPECT_NEAR(blurred.at<cv::Vec3b>(100, 187)[0], 255 * 0.16, 8);  // one sigma (12.5 px) left
}

TEST(Methods, PixelizeMakesUniformBlocks) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat image = lund_image();  // 1024x768: 10 and 20 do not divide both sides
  for (int factor : {10, 20}) {
    PixelizeOptions options;
    options.factor = factor;
    const cv::Mat out = pixelize(image, options);
    ASSERT_EQ(out.size(), image.size());
    // Distinct values along a row: one per block.
    int changes = 0;
    for (int x = 1; x < out.cols; ++x) changes += out.at<cv::Vec3b>(300, x) != out.at<cv::Vec3b>(300, x - 1);
    EXPECT_LE(changes, image.cols / factor + 1) << factor;
    EXPECT_GE(changes, image.cols / factor / 2) << factor;
  }
}

TEST(Methods, MasksWithTwoSeedsDifferInColourButShareBorders) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat image = lund_image();
  const ObfuscatedImage a = run("segment(render=masks)", image, 1);
  const ObfuscatedImage b = run("segment(render=masks)", image, 2);
  EXPECT_TRUE(identical(a.labels, b.labels));
  EXPECT_TRUE(identical(render_borders(a.labels, 1), render_borders(b.labels, 1)));
  // Colours differ almost everywhere, and each segment has one colour.
  cv::Mat same;
  cv::compare(a.image.reshape(1), b.image.reshape(1), same, cv::CMP_EQ);
  EXPECT_LT(cv::countNonZero(same) / double(same.total()), 0.05);
  const int segments = segment_count(a.labels);
  std::vector<cv::Vec3b> colour(segments);
  std::vector<bool> seen(segments, false);
  for (int y = 0; y < image.rows; y += 3) {
    for (int x = 0; x < image.cols; x += 3) {
      const int s = a.labels.at<int>(y, x);
      if (!seen[s]) {
        seen[s] = true;
        colour[s] = a.image.at<cv::Vec3b>(y, x);
      }
      ASSERT_EQ(a.image.at<cv::Vec3b>(y, x), colour[s]);
    }
  }
  // The borders rendering is exactly the outline of those segments.
  const ObfuscatedImage borders = run("segment(render=borders,thickness=1)", image, 7);
  EXPECT_TRUE(identical(borders.image, render_borders(a.labels, 1)));
}

TEST(Methods, LabelsRendersImportedMaps) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat image = lund_image();
  const fs::path dir = testing::temp_dir("labels_method");
  // A class map: three horizontal bands (ids 3, 700, 3: the two 3s are separate
  // segments), written at half size to exercise the nearest-neighbour resize.
  cv::Mat classes(image.rows / 2, image.cols / 2, CV_16UC1, cv::Scalar(3));
  classes(cv::Rect(0, classes.rows / 3, classes.cols, classes.rows / 3)).setTo(700);
  fs::create_directories(dir / "sub");
  write_image(dir / "sub/01.png", classes, ImageFormat::png);
  const std::string scheme = "labels(dir=" + dir.string() + ",render=";
  const ObfuscatedImage semantic = run(scheme + "semantic)", image, 0, "sub/01.jpg");
  const ObfuscatedImage random = run(scheme + "random)", image, 0, "sub/01.jpg");
  const ObfuscatedImage borders = run(scheme + "borders,thickness=2)", image, 0, "sub/01.jpg");
  ASSERT_EQ(semantic.image.size(), image.size());
  EXPECT_EQ(segment_count(semantic.labels), 3);
  // Semantic: both bands of class 3 share a colour; random: they do not.
  const cv::Point top(10, 10), bottom(10, image.rows - 10), middle(10, image.rows / 2);
  EXPECT_EQ(semantic.image.at<cv::Vec3b>(top), semantic.image.at<cv::Vec3b>(bottom));
  EXPECT_NE(semantic.image.at<cv::Vec3b>(top), semantic.image.at<cv::Vec3b>(middle));
  EXPECT_NE(random.image.at<cv::Vec3b>(top), random.image.at<cv::Vec3b>(bottom));
  // Semantic colours are fixed: the same class gets the same colour under any seed.
  EXPECT_TRUE(identical(semantic.image, run(scheme + "semantic)", image, 99, "sub/01.jpg").image));
  // Borders: two lines of 2 px across the image.
  EXPECT_TRUE(is_two_valued(borders.image));
  EXPECT_EQ(image.total() - cv::countNonZero(borders.image), static_cast<size_t>(2 * 2 * image.cols));
  // Missing maps and wrong aspect ratios are clear errors.
  EXPECT_NE(error_of([&] { run(scheme + "borders)", image, 0, "other.jpg"); }).find("no label map for other.jpg"),
            std::string::npos);
  write_image(dir / "square.png", cv::Mat(100, 100, CV_8UC1, cv::Scalar(1)), ImageFormat::png);
  EXPECT_NE(error_of([&] { run(scheme + "borders)", image, 0, "square.jpg"); }).find("aspect ratio"),
            std::string::npos);
}

TEST(Methods, AnonymizeFromImportedAde20kMaps) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat image = lund_image();
  const fs::path dir = testing::temp_dir("anonymize_labels");
  // A painting (ADE20K 22) and a wall (0); the paper's class list masks the painting only.
  cv::Mat classes(image.size(), CV_8UC1, cv::Scalar(0));
  const cv::Rect painting(100, 120, 200, 150);
  classes(painting).setTo(22);
  write_image(dir / "01.png", classes, ImageFormat::png);
  const ObfuscatedImage result =
      run("anonymize(classes=paper,labels=" + dir.string() + ",detectors=0,margin=0)", image, 0, "01.jpg");
  EXPECT_EQ(cv::countNonZero(result.mask), painting.area());
  EXPECT_EQ(cv::countNonZero(result.mask(painting)), painting.area());
  EXPECT_EQ(cv::norm(result.image(painting), cv::NORM_INF), 0);  // black
  cv::Mat outside = result.mask == 0;
  cv::Mat difference;
  cv::absdiff(result.image, image, difference);
  cv::cvtColor(difference, difference, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero(difference & outside), 0);
  // With label_base=1 (ADE annotation PNGs, wall = 1) painting is 23 and 22 is water:
  // nothing is masked.
  const ObfuscatedImage shifted =
      run("anonymize(classes=painting,labels=" + dir.string() + ",detectors=0,margin=0,label_base=1)", image, 0, "01.jpg");
  EXPECT_EQ(cv::countNonZero(shifted.mask), 0);
}

}  // namespace
}  // namespace obscura
