#include "obscura/privacy/text_attacker.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "obscura/privacy/text_leakage.h"
#include "obscura/privacy/word_rendering.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

const cv::Mat* find(const std::vector<std::pair<std::string, cv::Mat>>& renderings, const std::string& name) {
  for (const auto& [n, image] : renderings) {
    if (n == name) return &image;
  }
  return nullptr;
}

// A letter outlined by a border (a closed ring of ink) comes back solid in the filled
// rendering; the open ground around it, which reaches the image edge, stays ground.
TEST(TextAttacker, FilledRenderingMakesOutlinedShapesSolid) {
  cv::Mat borders(200, 300, CV_8UC1, cv::Scalar(0));
  cv::rectangle(borders, cv::Rect(100, 60, 30, 50), cv::Scalar(255), 1);
  const auto renderings = attacker_renderings(borders, 0.05);  // 3000 px; the inside is 1344
  const cv::Mat* filled = find(renderings, "filled");
  ASSERT_NE(filled, nullptr);
  ASSERT_NE(find(renderings, "distance"), nullptr);
  // Ink (here white on black) is drawn black on white.
  EXPECT_EQ(filled->at<uint8_t>(85, 115), 0);   // inside the outline
  EXPECT_EQ(filled->at<uint8_t>(60, 100), 0);   // the outline
  EXPECT_EQ(filled->at<uint8_t>(20, 20), 255);  // open ground
  // An enclosed region larger than the limit is not filled.
  const auto small_limit = attacker_renderings(borders, 0.0001);
  const cv::Mat* kept = find(small_limit, "filled");
  EXPECT_EQ(kept->at<uint8_t>(85, 115), 255);
}

TEST(TextAttacker, RenderingsFollowWhatWasReceived) {
  // Random-colour segments: their boundaries are rendered too.
  cv::Mat masks(120, 160, CV_8UC3, cv::Scalar(30, 200, 90));
  masks(cv::Rect(40, 30, 50, 40)).setTo(cv::Scalar(180, 20, 140));
  const auto from_masks = attacker_renderings(masks, 0.2);
  ASSERT_NE(find(from_masks, "boundaries"), nullptr);
  EXPECT_EQ(find(from_masks, "boundaries")->at<uint8_t>(50, 39), 0);
  EXPECT_EQ(find(from_masks, "boundaries")->at<uint8_t>(10, 10), 255);
  EXPECT_EQ(find(from_masks, "boundaries-filled")->at<uint8_t>(50, 60), 0);
  // A photo is read as it is.
  cv::Mat photo(120, 160, CV_8UC3);
  cv::randu(photo, cv::Scalar::all(0), cv::Scalar::all(255));
  const auto from_photo = attacker_renderings(photo, 0.01);
  ASSERT_EQ(from_photo.size(), 1u);
  EXPECT_EQ(from_photo[0].first, "received");
}

// Light words on dark ground and words warped onto a surface defeat Tesseract's sparse
// reading of the whole page more often than they defeat the calibrated attacker.
TEST(TextAttacker, ReadsWarpedAndLightWordsTheOldReadingMisses) {
  OBSCURA_REQUIRE_MODELS();
  WordRenderingOptions options;
  if (!std::filesystem::exists(options.fonts[0])) GTEST_SKIP() << "fonts-dejavu-core not installed";
  options.words = 10;
  options.surface_fraction = 0.5;
  cv::Mat page(480, 640, CV_8UC3, cv::Scalar::all(40));
  page(cv::Rect(0, 0, 320, 480)).setTo(cv::Scalar::all(225));
  const RenderedText rendered = render_words(page, options, 9);
  ASSERT_GE(rendered.words.size(), 6u);
  const TextAttacker attacker(testing::shared_models_dir());
  std::vector<RecognizedWord> calibrated;
  for (const AttackerRead& read : attacker.read(rendered.image)) calibrated.push_back(read.word);
  const TextLeakage strong = measure_text_leakage(rendered.words, calibrated);
  const TextLeakage old = measure_text_leakage(rendered.words, attacker.recognizer().read(rendered.image));
  EXPECT_GE(strong.exact_fraction(), 0.9) << strong.exact << " of " << strong.rendered;
  EXPECT_GE(strong.exact, old.exact);
  // Nothing drawn, nothing read.
  const cv::Mat blank(240, 320, CV_8UC3, cv::Scalar::all(230));
  EXPECT_TRUE(attacker.read(blank).empty());
}

TEST(TextAttacker, RejectsBadOptions) {
  TextAttackerOptions options;
  options.line_heights = {};
  EXPECT_THROW(options.check(), Error);
  options = {};
  options.line_heights = {8};
  EXPECT_THROW(options.check(), Error);
  options = {};
  options.page_modes = {};
  EXPECT_THROW(options.check(), Error);
  options = {};
  options.max_lines = 0;
  EXPECT_THROW(options.check(), Error);
  options = {};
  options.agreement_confidence = 120;
  EXPECT_THROW(options.check(), Error);
  options = {};
  options.detection_scale = 0;
  EXPECT_THROW(options.check(), Error);
  EXPECT_THROW(attacker_renderings(cv::Mat(), 0.01), Error);
}

}  // namespace
}  // namespace obscura
