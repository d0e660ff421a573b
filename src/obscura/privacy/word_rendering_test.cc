#include "obscura/privacy/word_rendering.h"

#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

#define REQUIRE_FONTS()                                                                        \
  do {                                                                                         \
    for (const fs::path& font : WordRenderingOptions::default_fonts())                         \
      if (!fs::exists(font)) GTEST_SKIP() << font << " not found (Debian fonts-dejavu-core)"; \
  } while (0)

TEST(WordRendering, PlacesLegibleNonOverlappingWordsInsideTheImage) {
  REQUIRE_FONTS();
  OBSCURA_REQUIRE_DATA();
  const cv::Mat image = read_image(testing::shared_data_dir() / "lund/images/01.jpg");
  WordRenderingOptions options;
  const RenderedText rendered = render_words(image, options, 3);
  ASSERT_EQ(rendered.image.size(), image.size());
  // Sky, walls and street leave room for most of the words.
  EXPECT_GE(rendered.words.size(), 8u);
  bool dark = false, light = false;
  const cv::Rect frame(0, 0, image.cols, image.rows);
  for (size_t i = 0; i < rendered.words.size(); ++i) {
    const RenderedWord& word = rendered.words[i];
    EXPECT_EQ(word.box & frame, word.box) << word.text;
    EXPECT_GE(word.height, options.min_height);
    EXPECT_LE(word.height, options.max_height);
    // Upright ink is at most as tall as the font's full height (ascender to descender).
    if (!word.on_surface) {
      EXPECT_LE(word.box.height, word.height * 1.3) << word.text;
    }
    EXPECT_NE(std::find(options.vocabulary.begin(), options.vocabulary.end(), word.text), options.vocabulary.end());
    for (size_t j = i + 1; j < rendered.words.size(); ++j) EXPECT_EQ((word.box & rendered.words[j].box).area(), 0);
    // The ink changed the pixels under the word's box, and nowhere else.
    cv::Mat difference;
    cv::absdiff(rendered.image(word.box), image(word.box), difference);
    EXPECT_GT(cv::countNonZero(difference.reshape(1) > 60), word.box.area() / 20) << word.text;
    (word.dark ? dark : light) = true;
  }
  EXPECT_TRUE(dark);
  EXPECT_TRUE(light);
  cv::Mat outside = cv::Mat::ones(image.size(), CV_8U);
  for (const RenderedWord& word : rendered.words) outside(word.box).setTo(0);
  cv::Mat difference;
  cv::absdiff(rendered.image, image, difference);
  cv::cvtColor(difference, difference, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(cv::countNonZero(difference & outside), 0);
}

TEST(WordRendering, SameSeedSameWordsOtherSeedOthers) {
  REQUIRE_FONTS();
  const cv::Mat image(400, 600, CV_8UC3, cv::Scalar(210, 215, 220));
  const RenderedText a = render_words(image, {}, 11), b = render_words(image, {}, 11), c = render_words(image, {}, 12);
  ASSERT_EQ(a.words.size(), b.words.size());
  for (size_t i = 0; i < a.words.size(); ++i) {
    EXPECT_EQ(a.words[i].text, b.words[i].text);
    EXPECT_EQ(a.words[i].box, b.words[i].box);
  }
  EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(a.image, c.image, cv::NORM_INF), 0);
  // A light plain background gets dark ink only.
  for (const RenderedWord& word : a.words) EXPECT_TRUE(word.dark);
}

// Surface words are warped (their ink box is not the upright word's), sign words are not,
// and the fraction asked for decides how many of each are drawn.
TEST(WordRendering, SurfaceWordsAreWarpedOntoTheirGround) {
  REQUIRE_FONTS();
  const cv::Mat image(900, 1200, CV_8UC3, cv::Scalar(200, 205, 210));
  WordRenderingOptions options;
  options.words = 16;
  options.surface_fraction = 1;
  options.max_foreshortening = 0.3;
  options.max_slope = 0.5;  // steep, so that the sloping baseline shows in the box
  options.max_shear = 0.3;
  const RenderedText surface = render_words(image, options, 4);
  options.surface_fraction = 0;
  const RenderedText signs = render_words(image, options, 4);
  ASSERT_GE(surface.words.size(), 10u);
  ASSERT_GE(signs.words.size(), 10u);
  int taller = 0;
  for (const RenderedWord& word : surface.words) {
    EXPECT_TRUE(word.on_surface);
    // A sloping baseline or a nearer end makes the box taller than upright letters.
    if (word.box.height > word.height * 1.3) ++taller;
  }
  for (const RenderedWord& word : signs.words) EXPECT_FALSE(word.on_surface);
  EXPECT_GE(taller, 2);
}

TEST(WordRendering, NoWordOnABackgroundWithoutContrast) {
  REQUIRE_FONTS();
  // Mid grey: neither dark nor light ink differs from it by the required contrast.
  const cv::Mat image(300, 400, CV_8UC3, cv::Scalar::all(128));
  EXPECT_TRUE(render_words(image, {}, 1).words.empty());
}

// A ground light on average can still hide letters where part of it is as dark as the
// ink; the rule looks at every square of the box, not at the mean.
TEST(WordRendering, EveryPartOfAWordContrastsWithItsGround) {
  cv::Mat ground(40, 200, CV_8UC1, cv::Scalar(220));
  EXPECT_TRUE(contrasts_everywhere(ground, 30, 80));
  ground(cv::Rect(150, 0, 25, 40)).setTo(60);  // a dark frame a letter wide, under the ink
  EXPECT_GE(std::abs(cv::mean(ground)[0] - 30), 110);  // the mean alone would allow it
  EXPECT_FALSE(contrasts_everywhere(ground, 30, 80));
  EXPECT_TRUE(contrasts_everywhere(ground, 30, 20));
  // Light ink the same: a bright patch on dark ground hides it.
  cv::Mat dark(40, 200, CV_8UC1, cv::Scalar(30));
  EXPECT_TRUE(contrasts_everywhere(dark, 220, 80));
  dark(cv::Rect(0, 0, 25, 40)).setTo(200);
  EXPECT_FALSE(contrasts_everywhere(dark, 220, 80));
}

TEST(WordRendering, RejectsBadOptions) {
  const cv::Mat image(100, 100, CV_8UC3, cv::Scalar::all(255));
  WordRenderingOptions options;
  options.fonts = {"/nonexistent/font.ttf"};
  try {
    render_words(image, options, 0);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fonts-dejavu-core"), std::string::npos) << e.what();
  }
  options = {};
  options.min_height = 90;
  EXPECT_THROW(render_words(image, options, 0), Error);
  options = {};
  options.vocabulary = {"two words"};
  EXPECT_THROW(render_words(image, options, 0), Error);
  options = {};
  options.surface_fraction = 1.5;
  EXPECT_THROW(render_words(image, options, 0), Error);
  options = {};
  options.max_shear = -0.1;
  EXPECT_THROW(render_words(image, options, 0), Error);
  options = {};
  options.min_local_contrast = options.min_contrast + 1;
  EXPECT_THROW(render_words(image, options, 0), Error);
}

}  // namespace
}  // namespace obscura
