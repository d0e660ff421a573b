#include "obscura/privacy/text_attacker.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <tuple>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "obscura/features/binary_rendering.h"
#include "obscura/io/image_codec.h"
#include "obscura/privacy/edit_distance.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

cv::Mat to_grey(const cv::Mat& image) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    fail("text attacker: expected an 8-bit grey or BGR image");
  }
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

// Segment masks: nearly every pixel has the colour of its right neighbour.
bool is_piecewise_constant(const cv::Mat& image) {
  if (image.cols < 2) return false;
  const cv::Rect left(0, 0, image.cols - 1, image.rows), right(1, 0, image.cols - 1, image.rows);
  cv::Mat differs;
  if (image.channels() == 3) {
    cv::Mat diff;
    cv::absdiff(image(left), image(right), diff);
    cv::Mat flat = diff.reshape(1, static_cast<int>(diff.total()));
    cv::reduce(flat, differs, 1, cv::REDUCE_MAX);
  } else {
    cv::absdiff(image(left), image(right), differs);
  }
  return cv::countNonZero(differs) < 0.1 * static_cast<double>(left.area());
}

// Ink black on white, with every enclosed non-ink region of at most max_area pixels
// made ink: a letter whose outline is a segment border becomes a solid letter again.
cv::Mat filled(const cv::Mat& two_valued, double max_area) {
  const cv::Mat dark = two_valued < 128;
  const bool ink_is_dark = 2 * cv::countNonZero(dark) <= static_cast<int>(two_valued.total());
  const cv::Mat not_ink = ink_is_dark ? ~dark : dark;
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(not_ink, labels, stats, centroids, 4, CV_32S);
  std::vector<uint8_t> fill(count, 0);
  for (int k = 1; k < count; ++k) {
    const int x = stats.at<int>(k, cv::CC_STAT_LEFT), y = stats.at<int>(k, cv::CC_STAT_TOP);
    const int w = stats.at<int>(k, cv::CC_STAT_WIDTH), h = stats.at<int>(k, cv::CC_STAT_HEIGHT);
    const bool touches_edge = x == 0 || y == 0 || x + w == two_valued.cols || y + h == two_valued.rows;
    fill[k] = !touches_edge && stats.at<int>(k, cv::CC_STAT_AREA) <= max_area;
  }
  cv::Mat out(two_valued.size(), CV_8UC1);
  for (int y = 0; y < out.rows; ++y) {
    const int* label = labels.ptr<int>(y);
    uint8_t* row = out.ptr<uint8_t>(y);
    for (int x = 0; x < out.cols; ++x) row[x] = (label[x] == 0 || fill[label[x]]) ? 0 : 255;
  }
  return out;
}

struct LineFrame {
  cv::Mat to_crop;  // 2x3 affine: image -> cut-out line
  cv::Size size;
};

// The detected quadrilateral as an upright line: its long side runs left to right, and
// letters leaning by `shear` (horizontal shift per unit of height) are set upright.
LineFrame line_frame(const std::vector<cv::Point2f>& quad, int height, double shear) {
  cv::Point2f centre(0, 0);
  for (const cv::Point2f& p : quad) centre += p * 0.25f;
  cv::Point2f a = quad[1] - quad[0], b = quad[2] - quad[1];
  const double la = std::hypot(a.x, a.y), lb = std::hypot(b.x, b.y);
  cv::Point2f along = lb >= la ? b : a;
  double length = std::max(la, lb), thickness = std::min(la, lb);
  if (along.x < 0 || (along.x == 0 && along.y < 0)) along = -along;
  const cv::Point2f u = along * static_cast<float>(1.0 / std::max(1e-6, std::hypot(static_cast<double>(along.x), static_cast<double>(along.y))));
  const cv::Point2f v(-u.y, u.x);  // downwards when u points right
  // A little room around the letters: Tesseract misreads glyphs that touch the edge.
  thickness = std::max(thickness, 4.0) * 1.2;
  length += 0.2 * thickness;
  const cv::Point2f tl = centre - u * static_cast<float>(length / 2) - v * static_cast<float>(thickness / 2);
  const cv::Point2f tr = tl + u * static_cast<float>(length);
  const cv::Point2f bl = tl + v * static_cast<float>(thickness);
  const double scale = height / thickness;
  LineFrame frame;
  frame.size = cv::Size(std::max(8, static_cast<int>(std::lround(length * scale))), height);
  const cv::Point2f from[3] = {tl, tr, bl};
  const cv::Point2f to[3] = {{0, 0}, {static_cast<float>(frame.size.width), 0}, {0, static_cast<float>(height)}};
  frame.to_crop = cv::getAffineTransform(from, to);
  if (shear != 0) {
    // x' = x + shear * y + shift: leaning letters stand upright, all inside the crop.
    const double shift = shear < 0 ? -shear * height : 0.0;
    const cv::Mat unlean = (cv::Mat_<double>(3, 3) << 1, shear, shift, 0, 1, 0, 0, 0, 1);
    cv::Mat affine = cv::Mat::eye(3, 3, CV_64F);
    frame.to_crop.copyTo(affine.rowRange(0, 2));
    frame.to_crop = cv::Mat(unlean * affine).rowRange(0, 2).clone();
    frame.size.width += static_cast<int>(std::ceil(std::abs(shear) * height));
  }
  return frame;
}

// The line as a reader sees it: ink (dark, after the polarity is chosen) split from its
// ground by a threshold that follows the ground (a Gaussian-weighted local mean over a
// window as tall as the line, less 15 grey levels: surfaces are uneven, so one threshold
// for the whole line splits the ground rather than ink from ground), and every ink blob
// touching the cut-out's top or bottom
// taken away. The cut-out has room above and below the letters, so what reaches its top
// or bottom is the clutter beside the line (a window frame, a plant, paving), which
// Tesseract would read as letters. Blobs touching only its ends stay: the detector's box
// may end tight at the first or last letter.
cv::Mat without_clutter(const cv::Mat& line) {
  cv::Mat ink;
  cv::adaptiveThreshold(line, ink, 255, cv::ADAPTIVE_THRESH_GAUSSIAN_C, cv::THRESH_BINARY_INV, line.rows | 1, 15);
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(ink, labels, stats, centroids, 8, CV_32S);
  std::vector<uint8_t> keep(count, 0);
  for (int k = 1; k < count; ++k) {
    const int y = stats.at<int>(k, cv::CC_STAT_TOP), h = stats.at<int>(k, cv::CC_STAT_HEIGHT);
    keep[k] = y > 0 && y + h < line.rows;
  }
  cv::Mat out(line.size(), CV_8UC1);
  for (int y = 0; y < out.rows; ++y) {
    const int* label = labels.ptr<int>(y);
    uint8_t* row = out.ptr<uint8_t>(y);
    for (int x = 0; x < out.cols; ++x) row[x] = keep[label[x]] ? 0 : 255;
  }
  return out;
}

cv::Rect box_in_image(const cv::Rect& box, const cv::Mat& from_crop) {
  std::vector<cv::Point2f> corners = {{float(box.x), float(box.y)},
                                      {float(box.x + box.width), float(box.y)},
                                      {float(box.x), float(box.y + box.height)},
                                      {float(box.x + box.width), float(box.y + box.height)}};
  cv::transform(corners, corners, from_crop);
  return cv::boundingRect(corners);
}

double overlap_of_smaller(const cv::Rect& a, const cv::Rect& b) {
  const double smaller = std::min(a.area(), b.area());
  return smaller > 0 ? (a & b).area() / smaller : 0.0;
}

std::string joined_line(const std::vector<RecognizedWord>& words, float* mean_confidence) {
  std::string text;
  double confidence = 0;
  int n = 0;
  for (const RecognizedWord& word : words) {
    const std::string normal = normalize_word(word.text);
    if (normal.empty()) continue;
    if (!text.empty()) text += ' ';
    text += normal;
    confidence += word.confidence;
    ++n;
  }
  *mean_confidence = n ? static_cast<float>(confidence / n) : 0.0f;
  return text;
}

}  // namespace

void TextAttackerOptions::check() const {
  if (line_heights.empty()) fail("text attacker: line_heights is empty");
  for (int h : line_heights) {
    if (h < 16 || h > 256) fail("text attacker: line height {} must be 16..256", h);
  }
  for (double shear : shears) {
    if (!(shear >= -1 && shear <= 1)) fail("text attacker: shear {} must be in [-1, 1]", shear);
  }
  if (page_modes.empty()) fail("text attacker: page_modes is empty");
  if (!(detection_scale >= 0.25 && detection_scale <= 4)) {
    fail("text attacker: detection_scale {} must be 0.25..4", detection_scale);
  }
  if (max_lines < 1) fail("text attacker: max_lines {} must be >= 1", max_lines);
  if (agreeing_reads < 1) fail("text attacker: agreeing_reads {} must be >= 1", agreeing_reads);
  if (!(agreement_confidence >= 0 && agreement_confidence <= 100)) {
    fail("text attacker: agreement_confidence {} must be 0..100", agreement_confidence);
  }
  if (!(max_filled_fraction >= 0 && max_filled_fraction < 1)) {
    fail("text attacker: max_filled_fraction {} must be in [0, 1)", max_filled_fraction);
  }
  if (!dictionary.empty() && !std::filesystem::is_regular_file(dictionary)) {
    fail("text attacker: word list {} not found (Debian package wbritish, or set no dictionary)", dictionary.string());
  }
  detector.check();
}

std::vector<std::pair<std::string, cv::Mat>> attacker_renderings(const cv::Mat& received, double max_filled_fraction) {
  const cv::Mat grey = to_grey(received);
  std::vector<std::pair<std::string, cv::Mat>> renderings = {{"received", grey}};
  const double max_area = max_filled_fraction * static_cast<double>(grey.total());
  // Strokes some 0.5 % of the image side thick: as wide as small letters' strokes.
  const BinaryRenderingOptions distance{BinaryRendering::kDistance, 0.005};
  if (is_two_valued(grey)) {
    renderings.emplace_back("filled", filled(grey, max_area));
    renderings.emplace_back("distance", render_for_extraction(grey, distance));
  } else if (is_piecewise_constant(received)) {
    // Saturating at one pixel: black on the boundaries, white elsewhere.
    const cv::Mat boundaries = render_for_extraction(grey, {BinaryRendering::kBoundaries, 1.0 / 8192});
    renderings.emplace_back("boundaries", boundaries);
    renderings.emplace_back("boundaries-filled", filled(boundaries, max_area));
  }
  return renderings;
}

TextAttacker::TextAttacker(const std::filesystem::path& models_dir, const OcrOptions& ocr,
                           const TextAttackerOptions& options)
    : options_(options), recognizer_(ocr), detector_(models_dir, options.detector) {
  options_.check();
  if (!options_.dictionary.empty()) {
    std::ifstream in(options_.dictionary);
    std::string line;
    while (std::getline(in, line)) {
      // Possessives and names are in the list too; a reader knows the plain words.
      if (line.find('\'') != std::string::npos) continue;
      std::string word = normalize_word(line);
      // Two-letter entries (oe, ee, ow) are what clutter reads as; no line is taken for one.
      if (word.size() < 3 || !words_.insert(word).second) continue;
      words_by_length_[word.size()].push_back(std::move(word));
    }
    if (words_.empty()) fail("text attacker: word list {} holds no words", options_.dictionary.string());
  }
}

void TextAttacker::correct(RecognizedWord& word) const {
  if (words_.empty()) return;
  const std::string read = normalize_word(word.text);
  if (read.size() < 3 || words_.count(read)) return;
  const std::string* only = nullptr;
  for (size_t length = read.size() - 1; length <= read.size() + 1; ++length) {
    const auto group = words_by_length_.find(length);
    if (group == words_by_length_.end()) continue;
    for (const std::string& candidate : group->second) {
      if (edit_distance(read, candidate) != 1) continue;
      if (only) return;  // two words one edit away: the reader cannot tell
      only = &candidate;
    }
  }
  if (only) word.text = *only;
}

bool TextAttacker::is_words(const std::string& line) const {
  if (words_.empty()) return true;
  size_t begin = 0;
  while (begin < line.size()) {
    const size_t space = std::min(line.find(' ', begin), line.size());
    if (!words_.count(line.substr(begin, space - begin))) return false;
    begin = space + 1;
  }
  return true;
}

std::vector<AttackerRead> TextAttacker::read_lines(const cv::Mat& rendering, const std::string& name) const {
  cv::Mat bgr;
  cv::cvtColor(rendering, bgr, cv::COLOR_GRAY2BGR);
  if (options_.detection_scale != 1) {
    cv::resize(bgr, bgr, cv::Size(), options_.detection_scale, options_.detection_scale, cv::INTER_CUBIC);
  }
  std::vector<Detection> lines = detector_.detect(bgr);
  const float to_rendering = static_cast<float>(1 / options_.detection_scale);
  for (Detection& line : lines) {
    for (cv::Point2f& p : line.points) p *= to_rendering;
    line.box = cv::Rect2f(line.box.tl() * to_rendering, line.box.br() * to_rendering);
  }
  if (lines.size() > static_cast<size_t>(options_.max_lines)) lines.resize(options_.max_lines);
  std::vector<AttackerRead> reads;
  for (const Detection& line : lines) {
    if (line.points.size() != 4) continue;
    struct Candidate {
      double confidence_sum = 0;
      int agreeing = 0;
      float best = -1;
      bool words = false;  // every word of it is in the dictionary
      std::vector<AttackerRead> reads;
    };
    std::map<std::string, Candidate> candidates;
    bool settled = false;
    bool dark_first = true;
    // Upright at every height first; leaning letters are tried only on lines still unsettled.
    std::vector<std::pair<int, double>> variants;
    for (int height : options_.line_heights) variants.emplace_back(height, 0.0);
    for (double shear : options_.shears) variants.emplace_back(options_.line_heights.back(), shear);
    for (size_t h = 0; h < variants.size() && !settled; ++h) {
      const LineFrame frame = line_frame(line.points, variants[h].first, variants[h].second);
      cv::Mat crop;
      cv::warpAffine(rendering, crop, frame.to_crop, frame.size, cv::INTER_CUBIC, cv::BORDER_REPLICATE);
      if (h == 0) {
        // Light ink on a dark ground shows as a dark rim around a brighter middle.
        const int rim = std::max(1, frame.size.height / 8);
        cv::Mat inner = crop(cv::Rect(rim, rim, std::max(1, crop.cols - 2 * rim), std::max(1, crop.rows - 2 * rim)));
        const double whole = cv::mean(crop)[0], middle = cv::mean(inner)[0];
        const double rim_mean = (whole * crop.total() - middle * inner.total()) / std::max<double>(1, crop.total() - inner.total());
        dark_first = rim_mean >= middle;
      }
      const int pad = frame.size.height / 3;
      cv::Mat from_crop;
      cv::invertAffineTransform(frame.to_crop, from_crop);
      for (int polarity = 0; polarity < 2 && !settled; ++polarity) {
        const bool invert = (polarity == 0) != dark_first;
        const cv::Mat shown = invert ? cv::Mat(255 - crop) : crop;
        const std::pair<const char*, cv::Mat> looks[] = {{"as-is", shown}, {"cleaned", without_clutter(shown)}};
        for (size_t look = 0; look < std::size(looks) && !settled; ++look) {
          const cv::Mat& seen = looks[look].second;
          const cv::Scalar ground = cv::mean(seen.row(0)) * 0.5 + cv::mean(seen.row(seen.rows - 1)) * 0.5;
          cv::Mat padded;
          cv::copyMakeBorder(seen, padded, pad, pad, pad, pad, cv::BORDER_CONSTANT, ground);
          for (int mode : options_.page_modes) {
            std::vector<RecognizedWord> words = recognizer_.read(padded, mode, 1.0);
            for (RecognizedWord& word : words) correct(word);
            float confidence = 0;
            const std::string text = joined_line(words, &confidence);
            if (text.empty()) continue;
            Candidate& candidate = candidates[text];
            candidate.words = is_words(text);
            candidate.confidence_sum += confidence;
            if (confidence >= options_.agreement_confidence) ++candidate.agreeing;
            if (confidence > candidate.best) {
              candidate.best = confidence;
              candidate.reads.clear();
              const std::string source =
                  fmt::format("{}/{}px/shear{}/psm{}/{}/{}", name, variants[h].first, variants[h].second, mode,
                              invert ? "inverted" : "upright", looks[look].first);
              for (const RecognizedWord& word : words) {
                if (normalize_word(word.text).empty()) continue;
                const cv::Rect in_crop(word.box.x - pad, word.box.y - pad, word.box.width, word.box.height);
                candidate.reads.push_back({{word.text, box_in_image(in_crop, from_crop), word.confidence}, source});
              }
            }
            if (candidate.words && candidate.agreeing >= options_.agreeing_reads) {
              settled = true;
              break;
            }
          }
        }
      }
    }
    // A reading made of words before one that is not (a reader knows the language); of
    // those, one not contained in a longer such reading (a part of the line missed: a
    // letter the box cut off, or lost to clutter); then the most confidence summed over
    // configurations: agreement counts.
    const auto part_of_longer = [&](const std::string& text) {
      return std::any_of(candidates.begin(), candidates.end(), [&](const auto& other) {
        return other.second.words && other.first.size() > text.size() && other.first.find(text) != std::string::npos;
      });
    };
    const Candidate* chosen = nullptr;
    std::tuple<bool, bool, double> best_rank;
    for (const auto& [text, candidate] : candidates) {
      const std::tuple<bool, bool, double> rank(candidate.words, !part_of_longer(text), candidate.confidence_sum);
      if (!chosen || rank > best_rank) {
        chosen = &candidate;
        best_rank = rank;
      }
    }
    if (chosen) reads.insert(reads.end(), chosen->reads.begin(), chosen->reads.end());
  }
  return reads;
}

std::vector<AttackerRead> TextAttacker::read(const cv::Mat& received) const {
  std::vector<AttackerRead> all;
  if (options_.whole_image) {
    for (RecognizedWord& word : recognizer_.read(received)) {
      if (!normalize_word(word.text).empty()) all.push_back({std::move(word), "sparse"});
    }
  }
  std::vector<std::pair<std::string, cv::Mat>> renderings = {{"received", to_grey(received)}};
  if (options_.renderings) renderings = attacker_renderings(received, options_.max_filled_fraction);
  for (const auto& [name, rendering] : renderings) {
    std::vector<AttackerRead> reads = read_lines(rendering, name);
    all.insert(all.end(), std::make_move_iterator(reads.begin()), std::make_move_iterator(reads.end()));
  }
  // One reading per place: of those that overlap, a reading of a detected line before
  // the sparse reading (which sees the line among the clutter around it), then the most
  // confident.
  std::stable_sort(all.begin(), all.end(), [](const AttackerRead& a, const AttackerRead& b) {
    const bool a_line = a.source != "sparse", b_line = b.source != "sparse";
    if (a_line != b_line) return a_line;
    return a.word.confidence > b.word.confidence;
  });
  std::vector<AttackerRead> kept;
  for (AttackerRead& read : all) {
    correct(read.word);
    const bool covered = std::any_of(kept.begin(), kept.end(), [&](const AttackerRead& k) {
      return overlap_of_smaller(k.word.box, read.word.box) > 0.5;
    });
    if (!covered) kept.push_back(std::move(read));
  }
  return kept;
}

}  // namespace obscura
