#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace obscura {

// Known words drawn onto real images, so that an OCR attacker's success can be scored
// against ground truth.
struct WordRenderingOptions {
  int words = 12;        // words tried per image (fewer are placed where they do not fit)
  int min_height = 16;   // font height range in pixels; each word draws its own
  int max_height = 80;
  std::vector<std::string> vocabulary = default_vocabulary();
  std::vector<std::filesystem::path> fonts = default_fonts();
  int attempts_per_word = 100;  // random positions tried before a word is given up
  // Words go where a reader of the original could read them, as on a sign: a background
  // of little texture (grey-level standard deviation at most this) and ink differing
  // from its mean by at least `min_contrast` grey levels.
  double max_background_deviation = 32;
  double min_contrast = 110;
  // The same everywhere under the word, not only on average: each square of its box (half
  // the box tall) has a mean grey at least this far from the ink,
  // so that no letter sits on ground as dark (or light) as its ink.
  double min_local_contrast = 80;
  // Words drawn on the photo's own surfaces, as painted lettering on a facade: this
  // fraction of the words is warped by a random homography (perspective foreshortening:
  // the nearer end up to `max_foreshortening` taller than the farther, which keeps the
  // drawn height so no letter is under min_height; a baseline slope up to `max_slope`, letters
  // leaning by a shear up to `max_shear`) and painted over textured ground (deviation up
  // to `max_surface_deviation`), keeping `surface_texture` of the ground's variation
  // under the ink. The rest are drawn upright on plain ground, as on a sign.
  double surface_fraction = 0.5;
  double max_foreshortening = 0.3;
  double max_slope = 0.15;
  double max_shear = 0.3;
  double max_surface_deviation = 48;
  double surface_texture = 0.5;

  // Throws naming the field; a missing font names the Debian package that ships it.
  void check() const;

  // Ordinary English words of 4 to 9 letters: what signs, name plates and papers show.
  static std::vector<std::string> default_vocabulary();
  // DejaVu sans, serif, mono, condensed and bold (Debian fonts-dejavu-core).
  static std::vector<std::filesystem::path> default_fonts();
};

struct RenderedWord {
  std::string text;
  cv::Rect box;      // the word's ink in image pixels
  int height = 0;    // the font height it was drawn at
  bool dark = false; // dark ink on a light background, or light on dark
  std::string font;  // file name of the font
  bool on_surface = false;  // warped onto a surface rather than drawn upright on a sign
};

struct RenderedText {
  cv::Mat image;  // CV_8UC3
  std::vector<RenderedWord> words;
};

// Every part of a word stands out from the ground right around it: each square of the
// word's box (grey `ground`), half the box tall (about a letter's width), has a mean grey at
// least `min_contrast` from the ink. A ground may be uneven (a roof edge, a window frame
// inside the box); where part of it is as dark (or light) as the ink, those letters are
// invisible to any reader, and a word drawn there measures nothing.
bool contrasts_everywhere(const cv::Mat& ground, double ink, double min_contrast);

// Draws words at random positions (never overlapping one another, fully inside the
// image, on legible backgrounds), random sizes and fonts. Each word's ink is dark where
// the background under it is light and light where it is dark, so both polarities occur.
// The same seed gives the same words, places and fonts.
RenderedText render_words(const cv::Mat& image, const WordRenderingOptions& options, uint64_t seed);

}  // namespace obscura
