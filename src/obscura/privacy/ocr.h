#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "obscura/detection/net_pool.h"

namespace tesseract {
class TessBaseAPI;
}

namespace obscura {

struct RecognizedWord {
  std::string text;  // UTF-8 as Tesseract read it
  cv::Rect box;      // image pixels
  float confidence = 0;  // 0..100
};

struct OcrOptions {
  // Folder holding eng.traineddata; empty: Tesseract's own default ($TESSDATA_PREFIX or
  // the Debian package tesseract-ocr-eng's folder).
  std::filesystem::path tessdata_dir;
  std::string language = "eng";
  // Words below this confidence are dropped (0 keeps everything Tesseract reports).
  float min_confidence = 0;
  // Images are enlarged by this factor before recognition: Tesseract reads best with
  // letters some 20 px tall, and the smallest rendered words are 16 px.
  double upscale = 2.0;
  void check() const;
};

// The OCR attacker: Tesseract (Debian libtesseract) in sparse-text mode, which looks for
// words anywhere in the image in no particular order, as on signs in a photo.
// read() is thread-safe (one Tesseract instance per concurrent call).
class TextRecognizer {
 public:
  // Throws naming the folder and the Debian package when the language data is missing.
  explicit TextRecognizer(const OcrOptions& options = {});
  ~TextRecognizer();

  // 8-bit grey or BGR, in sparse-text mode enlarged by options.upscale.
  std::vector<RecognizedWord> read(const cv::Mat& image) const;
  // The same in a given Tesseract page-segmentation mode (tesseract::PageSegMode: 6 a
  // block, 7 one line, 8 one word, 11 sparse text) and enlargement (1..8).
  std::vector<RecognizedWord> read(const cv::Mat& image, int page_mode, double upscale) const;

 private:
  OcrOptions options_;
  NetPool<std::unique_ptr<tesseract::TessBaseAPI>> engines_;
};

}  // namespace obscura
