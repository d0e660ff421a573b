#pragma once

#include <string>
#include <string_view>

namespace obscura {

// Levenshtein distance between two byte strings: the fewest insertions, deletions and
// substitutions of single characters that turn `a` into `b`. The words OCR is scored on
// are ASCII, so bytes are characters.
int edit_distance(std::string_view a, std::string_view b);

// The form words are compared in: letters and digits only, lower case. OCR attaches
// punctuation and mixes case freely, neither of which hides a word from a reader.
std::string normalize_word(std::string_view word);

}  // namespace obscura
