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

// On a real photo with words drawn in, the calibrated attacker reads most of them in the
// original (upright and on surfaces alike) and not one in segment borders with the text
// filter, however it renders them: issue 17's bar of 90 % (over Lund it reads 90-92 % at
// seeds 0-2, docs/privacy.md).
TEST(PrivacyReport, CalibratedAttackerReadsTheOriginalAndNothingFromFilteredBorders) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  PrivacyReportOptions options;
  options.models_dir = testing::shared_models_dir();
  options.schemes = {ObfuscationScheme::parse("original"),
                     ObfuscationScheme::parse("segment(granularity=fine,render=borders,text-filter=1)")};
  // At full size (1024 px), seed 0.
  options.example_images = 1;
  const PrivacyReport report = measure_privacy(lund_images({"07.jpg"}), options);
  const PrivacyMeasurement original = report.total(0), filtered = report.total(1);
  ASSERT_GE(original.text.rendered, 8);
  EXPECT_GE(original.text_calibrated.exact_fraction(), 0.9)
      << original.text_calibrated.exact << " of " << original.text_calibrated.rendered;
  EXPECT_GE(original.text_calibrated.surface_rendered, 2);
  EXPECT_GE(original.text_calibrated.exact, original.text.exact);
  EXPECT_GE(original.text.within_one, original.text.exact);
  EXPECT_EQ(filtered.text.rendered, original.text.rendered);
  EXPECT_EQ(filtered.text_calibrated.exact, 0);
  EXPECT_EQ(filtered.text.exact, 0);
  EXPECT_EQ(original.attack, "none");
  EXPECT_GT(original.ssim_attack, 0.95);
  EXPECT_LT(filtered.ssim_attack, 0.5);
  // Borders are stored one bit per pixel and compress below that.
  EXPECT_LT(filtered.bits_per_pixel, 1.0);
  EXPECT_GT(original.bits_per_pixel, filtered.bits_per_pixel);
  // The example keeps what the attacker read in each output, at the shown scale.
  ASSERT_EQ(report.examples.size(), 1u);
  const PrivacyExample& example = report.examples[0];
  EXPECT_EQ(example.reads.size(), 2u);
  EXPECT_EQ(example.leakage[0].exact, original.text_calibrated.exact);
  int right = 0;
  for (const AttackerRead& read : example.reads[0]) right += reads_rendered_word(read.word, example.words);
  EXPECT_EQ(right, original.text_calibrated.exact);
  const std::string html = report.to_html();
  EXPECT_NE(html.find("data:image/jpeg;base64,"), std::string::npos);
  EXPECT_NE(html.find("#0c0"), std::string::npos);  // a right read, drawn green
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
