#include "obscura/privacy/privacy_report.h"

#include <filesystem>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "obscura/obfuscation/obfuscator.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

std::vector<PrivacyInput> lund_images(const std::vector<std::string>& names) {
  std::vector<PrivacyInput> inputs;
  for (const std::string& name : names) inputs.push_back({testing::shared_data_dir() / "lund/images" / name, name});
  return inputs;
}

// The acceptance: on real photos with words drawn in, OCR reads most words of
// the original and none of segment borders with the text filter.
TEST(PrivacyReport, OriginalLeaksMostWordsSegmentWithTextFilterNone) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  PrivacyReportOptions options;
  options.models_dir = testing::shared_models_dir();
  options.schemes = {ObfuscationScheme::parse("original"),
                     ObfuscationScheme::parse("segment(granularity=fine,render=borders,text-filter=1)")};
  options.jobs = 2;
  const PrivacyReport report = measure_privacy(lund_images({"01.jpg", "05.jpg"}), options);
  const PrivacyMeasurement original = report.total(0), filtered = report.total(1);
  ASSERT_GE(original.text.rendered, 16);
  EXPECT_GT(original.text.exact_fraction(), 0.5);
  EXPECT_GE(original.text.within_one, original.text.exact);
  EXPECT_EQ(filtered.text.rendered, original.text.rendered);
  EXPECT_EQ(filtered.text.exact, 0);
  EXPECT_EQ(filtered.text.within_one, 0);
  // The person the detector finds in the input it finds again in the stored (JPEG)
  // original, and nowhere in the borders.
  ASSERT_GE(original.objects.at("person").original, 1);
  EXPECT_EQ(original.objects.at("person").recalled, original.objects.at("person").original);
  EXPECT_EQ(filtered.objects.at("person").obfuscated, 0);
  EXPECT_EQ(original.attack, "none");
  EXPECT_GT(original.ssim_attack, 0.95);
  EXPECT_LT(filtered.ssim_attack, 0.5);
  // Borders are stored one bit per pixel and compress below that.
  EXPECT_LT(filtered.bits_per_pixel, 1.0);
  EXPECT_GT(original.bits_per_pixel, filtered.bits_per_pixel);
}

TEST(PrivacyReport, DefaultSchemesCoverEveryMethod) {
  std::set<std::string> covered;
  for (const ObfuscationScheme& scheme : default_privacy_schemes("/tmp/labels")) {
    covered.insert(scheme.method);
    EXPECT_NO_THROW(resolve_scheme(scheme)) << scheme.to_string();
  }
  for (const MethodInfo& method : list_methods()) EXPECT_TRUE(covered.count(method.name)) << method.name;
}

TEST(PrivacyReport, RejectsBadOptions) {
  PrivacyReportOptions options;
  EXPECT_THROW(options.check(), Error);  // no schemes
  options.schemes = {ObfuscationScheme::parse("original")};
  options.min_iou = 0;
  EXPECT_THROW(options.check(), Error);
  options.min_iou = 0.5;
  options.max_side = 10;
  EXPECT_THROW(options.check(), Error);
  options.max_side = 0;
  options.jobs = 0;
  EXPECT_THROW(options.check(), Error);
  options.jobs = 1;
  EXPECT_THROW(measure_privacy({}, options), Error);
  // A name that climbs out of the label folder is refused before any file is written.
  for (const char* name : {"../a.jpg", "/tmp/a.jpg", ""}) {
    try {
      measure_privacy({{"/tmp/a.jpg", name}}, options);
      ADD_FAILURE() << "accepted the image name '" << name << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("relative path"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace obscura
