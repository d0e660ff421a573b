#include "obscura/privacy/edit_distance.h"

#include <gtest/gtest.h>

namespace obscura {
namespace {

TEST(EditDistance, CountsSingleCharacterEdits) {
  EXPECT_EQ(edit_distance("", ""), 0);
  EXPECT_EQ(edit_distance("harbour", "harbour"), 0);
  EXPECT_EQ(edit_distance("", "abc"), 3);
  EXPECT_EQ(edit_distance("abc", ""), 3);
  EXPECT_EQ(edit_distance("harbour", "harbor"), 1);   // deletion
  EXPECT_EQ(edit_distance("garden", "gardens"), 1);   // insertion
  EXPECT_EQ(edit_distance("market", "marked"), 1);    // substitution
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3);
  EXPECT_EQ(edit_distance("flaw", "lawn"), 2);
}

TEST(EditDistance, IsSymmetric) {
  const char* words[] = {"station", "statue", "nation", "s", ""};
  for (const char* a : words)
    for (const char* b : words) EXPECT_EQ(edit_distance(a, b), edit_distance(b, a)) << a << " / " << b;
}

TEST(NormalizeWord, KeepsLettersAndDigitsInLowerCase) {
  EXPECT_EQ(normalize_word("Harbour,"), "harbour");
  EXPECT_EQ(normalize_word("\"PRIVATE\""), "private");
  EXPECT_EQ(normalize_word("A-12"), "a12");
  EXPECT_EQ(normalize_word("..."), "");
}

}  // namespace
}  // namespace obscura
