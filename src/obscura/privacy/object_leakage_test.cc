#include "obscura/privacy/object_leakage.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

const fs::path kPersonPhoto = "/usr/share/darknet/data/person.jpg";

Detection box(const std::string& category, cv::Rect2f rect) {
  Detection d;
  d.label = category;
  d.box = rect;
  return d;
}

TEST(ObjectLeakage, CategoriesGroupDetectorLabels) {
  EXPECT_EQ(privacy_category("person"), "person");
  EXPECT_EQ(privacy_category("truck"), "vehicle");
  EXPECT_EQ(privacy_category("bicycle"), "vehicle");
  EXPECT_EQ(privacy_category("cell_phone"), "screen");
  EXPECT_EQ(privacy_category("face"), "face");
  EXPECT_EQ(privacy_category("dog"), "");
}

TEST(ObjectLeakage, RecallMatchesOneToOneWithinCategoryByIoU) {
  const std::vector<Detection> original = {box("person", {0, 0, 100, 200}), box("person", {300, 0, 100, 200}),
                                           box("vehicle", {0, 300, 200, 100}), box("face", {500, 500, 40, 40})};
  const std::vector<Detection> obfuscated = {
      box("person", {5, 5, 100, 200}),    // IoU ~0.9 with the first person
      box("person", {8, 0, 100, 200}),    // also overlaps the first: one-to-one leaves it unmatched
      box("vehicle", {300, 0, 100, 200}), // at the second person's place, but another category
      box("vehicle", {100, 300, 200, 100}),  // IoU 1/3 with the vehicle: too little
  };
  const ObjectLeakage leakage = measure_object_leakage(original, obfuscated, 0.5);
  ASSERT_EQ(leakage.size(), privacy_categories().size());
  EXPECT_EQ(leakage.at("person").original, 2);
  EXPECT_EQ(leakage.at("person").recalled, 1);
  EXPECT_EQ(leakage.at("person").obfuscated, 2);
  EXPECT_DOUBLE_EQ(leakage.at("person").recall(), 0.5);
  EXPECT_EQ(leakage.at("vehicle").original, 1);
  EXPECT_EQ(leakage.at("vehicle").recalled, 0);
  EXPECT_EQ(leakage.at("vehicle").obfuscated, 2);
  EXPECT_EQ(leakage.at("face").recalled, 0);
  EXPECT_EQ(leakage.at("screen").original, 0);
  EXPECT_EQ(measure_object_leakage(original, obfuscated, 0.3).at("vehicle").recalled, 1);
  EXPECT_THROW(measure_object_leakage(original, obfuscated, 0), Error);
}

// The acceptance: anonymization leaves NanoDet no person to find in a real photo.
TEST(ObjectLeakage, AnonymizeRemovesEveryPersonFromARealPhoto) {
  OBSCURA_REQUIRE_MODELS();
  if (!fs::exists(kPersonPhoto)) GTEST_SKIP() << kPersonPhoto << " not found (Debian package darknet)";
  const cv::Mat photo = read_image(kPersonPhoto);
  const PrivateObjectDetector detector(testing::shared_models_dir());
  const std::vector<Detection> before = detector.detect(photo);
  const auto anonymize = make_obfuscator(ObfuscationScheme::parse("anonymize"), testing::shared_models_dir());
  const cv::Mat anonymized = anonymize->apply(photo, {testing::shared_models_dir(), 0, "person.jpg"}).image;
  const std::vector<Detection> after = detector.detect(anonymized);
  const ObjectLeakage leakage = measure_object_leakage(before, after);
  EXPECT_GE(leakage.at("person").original, 1);
  EXPECT_EQ(leakage.at("person").recalled, 0);
  EXPECT_EQ(leakage.at("person").obfuscated, 0);
  // Blur keeps the person findable: the measurement is not blind.
  const auto blur = make_obfuscator(ObfuscationScheme::parse("blur(ksize=41)"), testing::shared_models_dir());
  const cv::Mat blurred = blur->apply(photo, {testing::shared_models_dir(), 0, "person.jpg"}).image;
  EXPECT_GE(measure_object_leakage(before, detector.detect(blurred)).at("person").recalled, 1);
}

}  // namespace
}  // namespace obscura
