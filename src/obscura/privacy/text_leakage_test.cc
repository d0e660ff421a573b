#include "obscura/privacy/text_leakage.h"

#include <gtest/gtest.h>

namespace obscura {
namespace {

RenderedWord drawn(const std::string& text, cv::Rect box) { return {text, box, box.height, true, "DejaVuSans.ttf"}; }
RecognizedWord read(const std::string& text, cv::Rect box) { return {text, box, 90}; }

TEST(TextLeakage, CountsExactAndNearReadsAtTheWordsPlace) {
  const std::vector<RenderedWord> rendered = {drawn("harbour", {100, 100, 200, 40}), drawn("market", {100, 300, 150, 40}),
                                              drawn("station", {400, 100, 200, 40}), drawn("garden", {400, 300, 150, 40})};
  const std::vector<RecognizedWord> recognized = {
      read("Harbour.", {102, 98, 196, 44}),  // exact after normalization
      read("rnarket", {100, 300, 150, 40}),  // two edits: not read
      read("statlon", {405, 102, 190, 38}),  // one edit
      read("garden", {700, 600, 150, 40}),   // right word, wrong place: not read
  };
  const TextLeakage leakage = measure_text_leakage(rendered, recognized);
  EXPECT_EQ(leakage.rendered, 4);
  EXPECT_EQ(leakage.exact, 1);
  EXPECT_EQ(leakage.within_one, 2);
  EXPECT_DOUBLE_EQ(leakage.exact_fraction(), 0.25);
  EXPECT_DOUBLE_EQ(leakage.within_one_fraction(), 0.5);
}

TEST(TextLeakage, TheBestOfSeveralReadsCounts) {
  const std::vector<RenderedWord> rendered = {drawn("museum", {0, 0, 300, 60})};
  const TextLeakage leakage =
      measure_text_leakage(rendered, {read("mus", {0, 0, 100, 60}), read("museum", {100, 0, 200, 60})});
  EXPECT_EQ(leakage.exact, 1);
  EXPECT_EQ(leakage.within_one, 1);
  EXPECT_EQ(measure_text_leakage(rendered, {}).within_one, 0);
  EXPECT_DOUBLE_EQ(measure_text_leakage({}, {}).exact_fraction(), 0.0);
}

TEST(TextLeakage, SurfaceWordsAreCountedApart) {
  RenderedWord on_wall = drawn("castle", {0, 0, 200, 50});
  on_wall.on_surface = true;
  const std::vector<RenderedWord> rendered = {on_wall, drawn("bridge", {0, 200, 200, 50})};
  const TextLeakage leakage = measure_text_leakage(rendered, {read("castle", {0, 0, 200, 50}), read("bridqe", {0, 200, 200, 50})});
  EXPECT_EQ(leakage.exact, 1);
  EXPECT_EQ(leakage.within_one, 2);
  EXPECT_EQ(leakage.surface_rendered, 1);
  EXPECT_EQ(leakage.surface_exact, 1);
  EXPECT_EQ(leakage.surface_within_one, 1);
  EXPECT_TRUE(reads_rendered_word(read("Castle!", {10, 5, 180, 40}), rendered));
  EXPECT_FALSE(reads_rendered_word(read("bridqe", {0, 200, 200, 50}), rendered));
  EXPECT_FALSE(reads_rendered_word(read("castle", {0, 200, 200, 50}), rendered));
}

TEST(TextLeakage, Accumulates) {
  TextLeakage total{4, 2, 3};
  total += TextLeakage{6, 1, 1};
  EXPECT_EQ(total.rendered, 10);
  EXPECT_EQ(total.exact, 3);
  EXPECT_EQ(total.within_one, 4);
}

}  // namespace
}  // namespace obscura
