#pragma once

#include <filesystem>
#include <map>
#include <unordered_set>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "obscura/detection/text_detector.h"
#include "obscura/privacy/ocr.h"

namespace obscura {

// The calibrated text attacker: it uses what an attacker holding the received image has.
// The PP-OCRv4 detector finds text lines on the image enlarged 1.5x (small lettering);
// each line is cut out along its rotated box, scaled to a few letter heights and read by
// Tesseract in single-line and single-word mode, in both polarities, as it is and
// cleaned (locally thresholded, with the clutter that reaches above or below the line
// taken away), and with the letters' lean undone where no upright reading settles.
// Readings that are not words are corrected to the one dictionary word one edit away, as
// a reader would; of a line's readings, one made of dictionary words wins over one that is
// not, a whole word over a part of it, then the most confidence summed over readings.
// Two-valued images (borders, edges) are also rendered as an attacker would render them,
// with small enclosed regions filled (letters outlined by borders become solid) and as a
// truncated distance transform (thin outlines become thick strokes); piecewise-constant colour images (segment masks) also as their
// boundaries. Tesseract's whole-image sparse reading (the old attacker) is one more
// source. Where reads of several sources overlap, one is kept (a line's before the sparse
// reading's, then the most confident), so the attacker commits to one reading per place
// rather than offering every guess.
struct TextAttackerOptions {
  // A cut-out line is scaled so that it is this many pixels tall (Tesseract reads letters
  // some 20-40 px tall best; the line box is taller than its letters).
  std::vector<int> line_heights = {40, 64};
  // Lines that no upright reading settles are read again at the largest height with the
  // letters' lean undone by these shears (painted lettering seen at an angle leans).
  std::vector<double> shears = {-0.25, 0.25};
  // Tesseract page-segmentation modes tried per line: 7 one line, 8 one word.
  std::vector<int> page_modes = {7, 8};
  // The most text lines read per rendering, highest detector score first.
  int max_lines = 48;
  // Reading a line stops once this many configurations agree on its text, each with at
  // least `agreement_confidence`.
  int agreeing_reads = 2;
  float agreement_confidence = 80;
  // Enclosed regions up to this fraction of the image are filled in the filled rendering.
  double max_filled_fraction = 0.002;
  // A word list (one word a line) the attacker corrects readings with, as a reader
  // would: a reading that is not a word becomes the one word one edit away, where there
  // is exactly one. Empty: no correction. The default is Debian wbritish's list (the drawn
  // words are British English).
  std::filesystem::path dictionary = "/usr/share/dict/british-english";
  bool renderings = true;  // the filled / distance / boundary renderings
  bool whole_image = true; // Tesseract's sparse reading of the whole image
  // Each rendering is enlarged by this before the detector, which sees up to
  // detector.max_side pixels: at the detector's usual 960 px, lettering under some 25 px
  // in a 1024 px photo is missed or split into pieces.
  double detection_scale = 1.5;
  TextDetectorOptions detector{.max_side = 1536};
  void check() const;
};

struct AttackerRead {
  RecognizedWord word;
  // "sparse" or "<rendering>/<height>px/shear<s>/psm<mode>/<upright|inverted>/<as-is|cleaned>"
  std::string source;
};

class TextAttacker {
 public:
  // Loads the PP-OCRv4 detector from models_dir; throws naming what is missing.
  TextAttacker(const std::filesystem::path& models_dir, const OcrOptions& ocr = {},
               const TextAttackerOptions& options = {});

  // 8-bit grey or BGR, as received. Thread-safe.
  std::vector<AttackerRead> read(const cv::Mat& received) const;

  const TextRecognizer& recognizer() const { return recognizer_; }

 private:
  std::vector<AttackerRead> read_lines(const cv::Mat& rendering, const std::string& name) const;
  void correct(RecognizedWord& word) const;
  // Every space-separated part of a normalized line is a dictionary word (true without one).
  bool is_words(const std::string& line) const;

  TextAttackerOptions options_;
  std::unordered_set<std::string> words_;                   // the dictionary, normalized
  std::map<size_t, std::vector<std::string>> words_by_length_;
  TextRecognizer recognizer_;
  TextDetector detector_;
};

// The renderings the attacker reads, by name: "received" always; for two-valued images
// also "filled" and "distance"; for piecewise-constant colour images "boundaries" and
// "boundaries-filled". 8-bit grey.
std::vector<std::pair<std::string, cv::Mat>> attacker_renderings(const cv::Mat& received, double max_filled_fraction);

}  // namespace obscura
