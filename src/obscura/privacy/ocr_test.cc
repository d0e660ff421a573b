#include "obscura/privacy/ocr.h"

#include <gtest/gtest.h>

#include "obscura/privacy/edit_distance.h"
#include "obscura/privacy/word_rendering.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

// Tesseract reads words drawn on a plain page exactly and where they were drawn.
TEST(Ocr, ReadsRenderedWordsWhereTheyAre) {
  WordRenderingOptions options;
  if (!std::filesystem::exists(options.fonts[0])) GTEST_SKIP() << "fonts-dejavu-core not installed";
  options.words = 4;
  options.min_height = 30;
  options.max_height = 40;
  options.surface_fraction = 0;
  const cv::Mat page(300, 800, CV_8UC3, cv::Scalar::all(235));
  const RenderedText rendered = render_words(page, options, 5);
  ASSERT_GE(rendered.words.size(), 3u);
  const TextRecognizer ocr;
  const std::vector<RecognizedWord> read = ocr.read(rendered.image);
  for (const RenderedWord& word : rendered.words) {
    bool found = false;
    for (const RecognizedWord& candidate : read) {
      if ((candidate.box & word.box).area() > candidate.box.area() / 2 && normalize_word(candidate.text) == word.text) {
        found = true;
        EXPECT_GT(candidate.confidence, 50);
      }
    }
    EXPECT_TRUE(found) << word.text << " at " << word.box;
  }
}

TEST(Ocr, ReadsNothingOnABlankPage) {
  const TextRecognizer ocr;
  const cv::Mat blank(200, 300, CV_8UC1, cv::Scalar::all(255));
  for (const RecognizedWord& word : ocr.read(blank)) EXPECT_TRUE(normalize_word(word.text).empty()) << word.text;
}

TEST(Ocr, RejectsBadInputAndOptions) {
  OcrOptions options;
  options.tessdata_dir = "/nonexistent/tessdata";
  EXPECT_THROW(TextRecognizer{options}, Error);
  options = {};
  options.upscale = 0.5;
  EXPECT_THROW(TextRecognizer{options}, Error);
  const TextRecognizer ocr;
  EXPECT_THROW(ocr.read(cv::Mat()), Error);
  EXPECT_THROW(ocr.read(cv::Mat(10, 10, CV_32F, cv::Scalar(0))), Error);
  const cv::Mat page(40, 40, CV_8UC1, cv::Scalar::all(255));
  EXPECT_THROW(ocr.read(page, 99, 1.0), Error);
  EXPECT_THROW(ocr.read(page, 7, 0.5), Error);
}

}  // namespace
}  // namespace obscura
