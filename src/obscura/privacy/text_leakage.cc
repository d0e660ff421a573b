#include "obscura/privacy/text_leakage.h"

#include <algorithm>

#include "obscura/privacy/edit_distance.h"

namespace obscura {

TextLeakage& TextLeakage::operator+=(const TextLeakage& other) {
  rendered += other.rendered;
  exact += other.exact;
  within_one += other.within_one;
  return *this;
}

TextLeakage measure_text_leakage(const std::vector<RenderedWord>& rendered,
                                 const std::vector<RecognizedWord>& recognized) {
  TextLeakage leakage;
  leakage.rendered = static_cast<int>(rendered.size());
  for (const RenderedWord& word : rendered) {
    const int grow = word.box.height / 4;
    const cv::Rect area(word.box.x - grow, word.box.y - grow, word.box.width + 2 * grow, word.box.height + 2 * grow);
    const std::string truth = normalize_word(word.text);
    int best = -1;
    for (const RecognizedWord& read : recognized) {
      const cv::Point centre(read.box.x + read.box.width / 2, read.box.y + read.box.height / 2);
      if (!area.contains(centre)) continue;
      const int distance = edit_distance(truth, normalize_word(read.text));
      if (best < 0 || distance < best) best = distance;
    }
    if (best == 0) ++leakage.exact;
    if (best >= 0 && best <= 1) ++leakage.within_one;
  }
  return leakage;
}

}  // namespace obscura
