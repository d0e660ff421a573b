#pragma once

#include <vector>

#include "obscura/privacy/ocr.h"
#include "obscura/privacy/word_rendering.h"

namespace obscura {

// How many of the words drawn onto an image an OCR attacker read back.
struct TextLeakage {
  int rendered = 0;
  int exact = 0;       // read exactly (after normalize_word)
  int within_one = 0;  // read within edit distance 1 (exact reads included)
  // The same for the words drawn on surfaces (WordRenderingOptions::surface_fraction),
  // which the counts above include; the rest were drawn as signs.
  int surface_rendered = 0;
  int surface_exact = 0;
  int surface_within_one = 0;

  double exact_fraction() const { return rendered ? static_cast<double>(exact) / rendered : 0.0; }
  double within_one_fraction() const { return rendered ? static_cast<double>(within_one) / rendered : 0.0; }
  TextLeakage& operator+=(const TextLeakage& other);
};

// A rendered word counts as read when some recognized word whose box centre lies inside
// the rendered word's box (grown by a quarter of its height) equals it, or is within one
// edit. Position matters, so a word read elsewhere in the photo does not count.
TextLeakage measure_text_leakage(const std::vector<RenderedWord>& rendered,
                                 const std::vector<RecognizedWord>& recognized);

// Whether a recognized word is exactly one of the rendered words, by the same rule.
bool reads_rendered_word(const RecognizedWord& read, const std::vector<RenderedWord>& rendered);

}  // namespace obscura
