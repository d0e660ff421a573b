#include "obscura/privacy/text_leakage.h"

#include <algorithm>

#include "obscura/privacy/edit_distance.h"

namespace obscura {

TextLeakage& TextLeakage::operator+=(const TextLeakage& other) {
  rendered += other.rendered;
  exact += other.exact;
  within_one += other.within_one;
  surface_rendered += other.surface_rendered;
  surface_exact += other.surface_exact;
  surface_within_one += other.surface_within_one;
  return *this;
}

namespace {

cv::Rect reading_area(const RenderedWord& word) {
  const int grow = word.box.height / 4;
  return {word.box.x - grow, word.box.y - grow, word.box.width + 2 * grow, word.box.height + 2 * grow};
}

cv::Point centre_of(const cv::Rect& box) { return {box.x + box.width / 2, box.y + box.height / 2}; }

}  // namespace

TextLeakage measure_text_leakage(const std::vector<RenderedWord>& rendered,
                                 const std::vector<RecognizedWord>& recognized) {
  TextLeakage leakage;
  leakage.rendered = static_cast<int>(rendered.size());
  for (const RenderedWord& word : rendered) {
    const cv::Rect area = reading_area(word);
    const std::string truth = normalize_word(word.text);
    int best = -1;
    for (const RecognizedWord& read : recognized) {
      if (!area.contains(centre_of(read.box))) continue;
      const int distance = edit_distance(truth, normalize_word(read.text));
      if (best < 0 || distance < best) best = distance;
    }
    if (best == 0) ++leakage.exact;
    if (best >= 0 && best <= 1) ++leakage.within_one;
    if (word.on_surface) {
      ++leakage.surface_rendered;
      if (best == 0) ++leakage.surface_exact;
      if (best >= 0 && best <= 1) ++leakage.surface_within_one;
    }
  }
  return leakage;
}

bool reads_rendered_word(const RecognizedWord& read, const std::vector<RenderedWord>& rendered) {
  const std::string text = normalize_word(read.text);
  return std::any_of(rendered.begin(), rendered.end(), [&](const RenderedWord& word) {
    return reading_area(word).contains(centre_of(read.box)) && normalize_word(word.text) == text;
  });
}

}  // namespace obscura
