#include "obscura/privacy/word_rendering.h"

#include <algorithm>
#include <cmath>

#include <opencv2/freetype.hpp>
#include <opencv2/imgproc.hpp>

#include "obscura/obfuscation/methods/method.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

const fs::path kDejaVuDir = "/usr/share/fonts/truetype/dejavu";

// A word drawn alone: its anti-aliased coverage (CV_8UC1, 255 = full ink), cropped to
// the ink. FreeType's placement of the origin varies with the glyphs, so the ink is
// found by drawing on a canvas with room on every side rather than from metrics.
cv::Mat draw_word_coverage(cv::freetype::FreeType2& font, const std::string& text, int height) {
  int baseline = 0;
  const cv::Size size = font.getTextSize(text, height, -1, &baseline);
  cv::Mat canvas = cv::Mat::zeros(size.height + 4 * height, size.width + 2 * height, CV_8UC3);
  font.putText(canvas, text, cv::Point(height, 2 * height), height, cv::Scalar::all(255), -1, cv::LINE_AA, false);
  cv::Mat coverage;
  cv::cvtColor(canvas, coverage, cv::COLOR_BGR2GRAY);
  const cv::Rect ink = cv::boundingRect(coverage);
  return ink.area() > 0 ? coverage(ink).clone() : cv::Mat();
}

// The word's coverage warped as lettering on a plane seen at an angle: one end nearer
// (taller) than the other, the baseline sloping, the letters leaning.
cv::Mat warp_onto_surface(const cv::Mat& coverage, const WordRenderingOptions& options, Random& random) {
  const float w = static_cast<float>(coverage.cols), h = static_cast<float>(coverage.rows);
  // The nearer end is up to max_foreshortening taller; the farther end keeps the drawn
  // height, so no letter is smaller than a sign's smallest (min_height).
  const double f = random.uniform(-options.max_foreshortening, options.max_foreshortening);
  const float left_end = static_cast<float>(f < 0 ? 1 - f : 1), right_end = static_cast<float>(f >= 0 ? 1 + f : 1);
  const float slope = static_cast<float>(random.uniform(-options.max_slope, options.max_slope));
  const float shear = static_cast<float>(random.uniform(-options.max_shear, options.max_shear));
  const auto place = [&](float x, float y, float end_height) {
    const float dy = (y - h / 2) * end_height;  // from the baseline's middle
    return cv::Point2f(x - shear * dy, h / 2 + dy + slope * x);
  };
  const cv::Point2f from[4] = {{0, 0}, {w, 0}, {w, h}, {0, h}};
  cv::Point2f to[4] = {place(0, 0, left_end), place(w, 0, right_end), place(w, h, right_end), place(0, h, left_end)};
  const cv::Rect bounds = cv::boundingRect(std::vector<cv::Point2f>(to, to + 4));
  for (cv::Point2f& p : to) p -= cv::Point2f(static_cast<float>(bounds.x), static_cast<float>(bounds.y));
  cv::Mat warped;
  cv::warpPerspective(coverage, warped, cv::getPerspectiveTransform(from, to), bounds.size(), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
  const cv::Rect ink = cv::boundingRect(warped);
  return ink.area() > 0 ? warped(ink).clone() : cv::Mat();
}

bool overlaps_any(const cv::Rect& box, const std::vector<RenderedWord>& placed) {
  for (const RenderedWord& word : placed) {
    // Keep a gap of a quarter of the taller word, so that OCR sees separate words.
    const int gap = std::max(box.height, word.box.height) / 4;
    const cv::Rect grown(word.box.x - gap, word.box.y - gap, word.box.width + 2 * gap, word.box.height + 2 * gap);
    if ((grown & box).area() > 0) return true;
  }
  return false;
}

}  // namespace

bool contrasts_everywhere(const cv::Mat& ground, double ink, double min_contrast) {
  const int cell_width = std::max(4, ground.rows / 2), cell_height = std::max(2, (ground.rows + 1) / 2);
  for (int y = 0; y < ground.rows; y += cell_height) {
    for (int x = 0; x < ground.cols; x += cell_width) {
      const cv::Rect cell(x, y, std::min(cell_width, ground.cols - x), std::min(cell_height, ground.rows - y));
      if (std::abs(cv::mean(ground(cell))[0] - ink) < min_contrast) return false;
    }
  }
  return true;
}

std::vector<std::string> WordRenderingOptions::default_vocabulary() {
  return {"harbour", "station", "private", "market",  "garden",  "bakery",  "museum",  "library",
          "theatre", "street",  "avenue",  "bridge",  "castle",  "church",  "office",  "hotel",
          "pharmacy", "school", "river",   "corner",  "window",  "number",  "letter",  "secret",
          "address", "journal", "morning", "evening", "summer",  "winter",  "yellow",  "orange",
          "purple",  "silver",  "golden",  "forest",  "valley",  "meadow",  "island",  "village",
          "kitchen", "doctor",  "lawyer",  "teacher", "pilot",   "farmer",  "painter", "singer"};
}

std::vector<fs::path> WordRenderingOptions::default_fonts() {
  return {kDejaVuDir / "DejaVuSans.ttf", kDejaVuDir / "DejaVuSans-Bold.ttf", kDejaVuDir / "DejaVuSerif.ttf",
          kDejaVuDir / "DejaVuSansMono.ttf", kDejaVuDir / "DejaVuSansCondensed.ttf"};
}

void WordRenderingOptions::check() const {
  if (words < 1 || words > 1000) fail("word rendering: words {} must be 1..1000", words);
  if (min_height < 8 || min_height > max_height || max_height > 1000) {
    fail("word rendering: heights {}..{} must satisfy 8 <= min_height <= max_height <= 1000", min_height, max_height);
  }
  if (attempts_per_word < 1) fail("word rendering: attempts_per_word must be >= 1");
  if (!(max_background_deviation > 0)) fail("word rendering: max_background_deviation must be positive");
  if (!(min_contrast >= 0 && min_contrast <= 200)) fail("word rendering: min_contrast {} must be 0..200", min_contrast);
  if (!(min_local_contrast >= 0 && min_local_contrast <= min_contrast)) {
    fail("word rendering: min_local_contrast {} must be 0..min_contrast ({})", min_local_contrast, min_contrast);
  }
  if (!(surface_fraction >= 0 && surface_fraction <= 1)) fail("word rendering: surface_fraction {} must be 0..1", surface_fraction);
  if (!(max_foreshortening >= 0 && max_foreshortening <= 1)) {
    fail("word rendering: max_foreshortening {} must be 0..1", max_foreshortening);
  }
  if (!(max_slope >= 0 && max_slope <= 1)) fail("word rendering: max_slope {} must be 0..1", max_slope);
  if (!(max_shear >= 0 && max_shear <= 1)) fail("word rendering: max_shear {} must be 0..1", max_shear);
  if (!(max_surface_deviation > 0)) fail("word rendering: max_surface_deviation must be positive");
  if (!(surface_texture >= 0 && surface_texture <= 1)) fail("word rendering: surface_texture {} must be 0..1", surface_texture);
  if (vocabulary.empty()) fail("word rendering: vocabulary is empty");
  for (const std::string& word : vocabulary) {
    if (word.empty() || word.find_first_of(" \t\n") != std::string::npos) {
      fail("word rendering: vocabulary entry '{}' must be one non-empty word", word);
    }
  }
  if (fonts.empty()) fail("word rendering: no fonts given");
  for (const fs::path& font : fonts) {
    if (!fs::is_regular_file(font)) {
      fail("word rendering: font {} not found (the default fonts come with the Debian package fonts-dejavu-core)",
           font.string());
    }
  }
}

RenderedText render_words(const cv::Mat& input, const WordRenderingOptions& options, uint64_t seed) {
  options.check();
  RenderedText result;
  result.image = to_bgr(input).clone();
  std::vector<cv::Ptr<cv::freetype::FreeType2>> fonts;
  for (const fs::path& file : options.fonts) {
    fonts.push_back(cv::freetype::createFreeType2());
    fonts.back()->loadFontData(file.string(), 0);
  }
  cv::Mat grey;
  cv::cvtColor(result.image, grey, cv::COLOR_BGR2GRAY);
  Random random(seed);
  for (int w = 0; w < options.words; ++w) {
    const std::string& text = options.vocabulary[random.uniform_index(static_cast<uint32_t>(options.vocabulary.size()))];
    const uint32_t font_index = random.uniform_index(static_cast<uint32_t>(fonts.size()));
    const int height = options.min_height +
                       static_cast<int>(random.uniform_index(static_cast<uint32_t>(options.max_height - options.min_height + 1)));
    const bool on_surface = random.uniform() < options.surface_fraction;
    cv::Mat coverage = draw_word_coverage(*fonts[font_index], text, height);
    if (on_surface && !coverage.empty()) coverage = warp_onto_surface(coverage, options, random);
    if (coverage.empty() || coverage.cols >= result.image.cols || coverage.rows >= result.image.rows) continue;
    for (int attempt = 0; attempt < options.attempts_per_word; ++attempt) {
      const cv::Rect box(static_cast<int>(random.uniform_index(static_cast<uint32_t>(result.image.cols - coverage.cols))),
                         static_cast<int>(random.uniform_index(static_cast<uint32_t>(result.image.rows - coverage.rows))),
                         coverage.cols, coverage.rows);
      if (overlaps_any(box, result.words)) continue;
      cv::Scalar mean, deviation;
      cv::meanStdDev(grey(box), mean, deviation);
      if (deviation[0] > (on_surface ? options.max_surface_deviation : options.max_background_deviation)) continue;
      const bool dark = mean[0] >= 128;
      // Not pure black or white, so that the ink is not trivially separable by value.
      const double ink = dark ? 20 + 30 * random.uniform() : 205 + 30 * random.uniform();
      if (std::abs(ink - mean[0]) < options.min_contrast) continue;
      if (!contrasts_everywhere(grey(box), ink, options.min_local_contrast)) continue;
      // Paint on a surface lets the ground's texture show through a little.
      const double texture = on_surface ? options.surface_texture : 0.0;
      cv::Mat region = result.image(box);
      const cv::Mat ground = grey(box);
      for (int y = 0; y < box.height; ++y) {
        for (int x = 0; x < box.width; ++x) {
          const double alpha = coverage.at<uint8_t>(y, x) / 255.0;
          if (alpha == 0) continue;
          const double painted = ink + texture * (ground.at<uint8_t>(y, x) - mean[0]);
          cv::Vec3b& pixel = region.at<cv::Vec3b>(y, x);
          for (int c = 0; c < 3; ++c) pixel[c] = cv::saturate_cast<uint8_t>(alpha * painted + (1 - alpha) * pixel[c]);
        }
      }
      result.words.push_back({text, box, height, dark, options.fonts[font_index].filename().string(), on_surface});
      break;
    }
  }
  return result;
}

}  // namespace obscura
