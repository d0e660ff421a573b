#include "obscura/privacy/ocr.h"

#include <cmath>

#include <opencv2/imgproc.hpp>
#include <tesseract/baseapi.h>
#include <tesseract/resultiterator.h>

#include "obscura/util/error.h"

namespace obscura {
namespace {

std::unique_ptr<tesseract::TessBaseAPI> start_engine(const OcrOptions& options) {
  auto engine = std::make_unique<tesseract::TessBaseAPI>();
  const std::string dir = options.tessdata_dir.string();
  // Tesseract reports a failed start on stderr; the error below names what to install.
  engine->SetVariable("debug_file", "/dev/null");
  if (engine->Init(dir.empty() ? nullptr : dir.c_str(), options.language.c_str(), tesseract::OEM_LSTM_ONLY) != 0) {
    fail("OCR: cannot load Tesseract language '{}' from {} (install the Debian package tesseract-ocr-{})",
         options.language, dir.empty() ? "Tesseract's default tessdata folder" : dir, options.language);
  }
  engine->SetVariable("debug_file", "/dev/null");
  return engine;
}

}  // namespace

void OcrOptions::check() const {
  if (language.empty()) fail("OCR: language is empty");
  if (!(min_confidence >= 0 && min_confidence <= 100)) fail("OCR: min_confidence {} must be 0..100", min_confidence);
  if (!(upscale >= 1 && upscale <= 4)) fail("OCR: upscale {} must be 1..4", upscale);
  if (!tessdata_dir.empty() && !std::filesystem::is_directory(tessdata_dir)) {
    fail("OCR: tessdata folder {} does not exist", tessdata_dir.string());
  }
}

TextRecognizer::TextRecognizer(const OcrOptions& options)
    : options_(options), engines_([options] { return start_engine(options); }) {
  options_.check();
  // Start one engine now, so that missing language data fails here, not mid-batch.
  engines_.acquire();
}

TextRecognizer::~TextRecognizer() = default;

std::vector<RecognizedWord> TextRecognizer::read(const cv::Mat& image) const {
  return read(image, tesseract::PSM_SPARSE_TEXT, options_.upscale);
}

std::vector<RecognizedWord> TextRecognizer::read(const cv::Mat& image, int page_mode, double scale) const {
  if (page_mode < tesseract::PSM_OSD_ONLY || page_mode >= tesseract::PSM_COUNT) fail("OCR: page mode {} is not a Tesseract mode", page_mode);
  if (!(scale >= 1 && scale <= 8)) fail("OCR: upscale {} must be 1..8", scale);
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    fail("OCR: expected an 8-bit grey or BGR image");
  }
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image;
  }
  if (scale > 1) cv::resize(grey, grey, cv::Size(), scale, scale, cv::INTER_CUBIC);
  if (!grey.isContinuous()) grey = grey.clone();

  const auto lease = engines_.acquire();
  tesseract::TessBaseAPI& engine = **lease;
  engine.SetPageSegMode(static_cast<tesseract::PageSegMode>(page_mode));
  engine.SetImage(grey.data, grey.cols, grey.rows, 1, static_cast<int>(grey.step));
  // Photos carry no meaningful resolution; 300 dpi is what Tesseract is tuned for.
  engine.SetSourceResolution(300);
  std::vector<RecognizedWord> words;
  if (engine.Recognize(nullptr) != 0) {
    engine.Clear();
    fail("OCR: Tesseract failed to recognize the image");
  }
  std::unique_ptr<tesseract::ResultIterator> it(engine.GetIterator());
  if (it) {
    do {
      std::unique_ptr<char[]> text(it->GetUTF8Text(tesseract::RIL_WORD));
      if (!text) continue;
      const float confidence = it->Confidence(tesseract::RIL_WORD);
      if (confidence < options_.min_confidence) continue;
      int left = 0, top = 0, right = 0, bottom = 0;
      it->BoundingBox(tesseract::RIL_WORD, &left, &top, &right, &bottom);
      const cv::Rect box(static_cast<int>(std::floor(left / scale)), static_cast<int>(std::floor(top / scale)),
                         static_cast<int>(std::ceil((right - left) / scale)),
                         static_cast<int>(std::ceil((bottom - top) / scale)));
      words.push_back({text.get(), box, confidence});
    } while (it->Next(tesseract::RIL_WORD));
  }
  engine.Clear();
  return words;
}

}  // namespace obscura
