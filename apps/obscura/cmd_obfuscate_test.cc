// The `obscura obfuscate` command end to end: batches with broken inputs, names, formats.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_test_support.h"
#include "obscura/io/image_codec.h"
#include "obscura/map/map_builder.h"
#include "obscura/map/map_database.h"
#include "obscura/obfuscation/batch_obfuscation.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  std::string out;
  std::string err;
};

CliRun run_cli(const std::string& arguments, const fs::path& dir) {
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string command = testing::cli_path().string() + " " + arguments + " > " + out.string() + " 2> " + err.string();
  CliRun run;
  const int status = std::system(command.c_str());
  run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = read_file(out);
  run.err = read_file(err);
  return run;
}

TEST(ObfuscateCli, BrokenInputsFailAloneAndTheBatchCompletes) {
  OBSCURA_REQUIRE_DATA();
  const fs::path dir = testing::temp_dir("obfuscate_cli");
  const fs::path inputs = dir / "inputs";
  fs::create_directories(inputs / "sub");
  const std::string photo = read_file(testing::shared_data_dir() / "lund/images/01.jpg");
  write_file_atomic(inputs / "good.jpg", photo);
  write_file_atomic(inputs / "sub/good2.jpg", photo);
  write_file_atomic(inputs / "truncated.jpg", photo.substr(0, photo.size() / 3));
  std::string corrupt = photo;
  corrupt[corrupt.size() / 2] = static_cast<char>(0xFF);
  corrupt[corrupt.size() / 2 + 1] = static_cast<char>(0xD0);
  write_file_atomic(inputs / "corrupt.jpg", corrupt);
  write_file_atomic(inputs / "empty.png", "");
  write_file_atomic(inputs / "notes.jpg", "these are notes, not pixels\n");
  const fs::path out = dir / "out";
  const CliRun run = run_cli("obfuscate --method segment --set granularity=coarse --jobs 2 " + inputs.string() +
                              " --out " + out.string(),
                          dir);
  EXPECT_EQ(run.code, 1) << run.err;
  // One line per failure, naming the file and the problem, then the one-line reason.
  EXPECT_NE(run.err.find("truncated.jpg: truncated or corrupt JPEG"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("corrupt.jpg: truncated or corrupt JPEG"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("empty.png: empty file"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("notes.jpg: not an image"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("obscura: 4 of 6 images failed"), std::string::npos) << run.err;
  // Nothing from libjpeg or OpenCV leaks to stderr: every line is one of ours.
  std::istringstream lines(run.err);
  for (std::string line; std::getline(lines, line);) {
    EXPECT_TRUE(line.rfind("  failed: ", 0) == 0 || line.rfind("obscura: ", 0) == 0 || line.rfind("obfuscate: ", 0) == 0)
        << line;
  }
  // The good images are written under their relative names, as bilevel PNGs.
  EXPECT_TRUE(is_two_valued(read_image(out / "good.png")));
  EXPECT_EQ(read_image(out / "sub/good2.png").size(), cv::Size(1024, 768));
  EXPECT_FALSE(fs::exists(out / "truncated.png"));
  const nlohmann::json summary = nlohmann::json::parse(run.out);
  EXPECT_EQ(summary["images"], 6);
  EXPECT_EQ(summary["written"], 2);
  EXPECT_EQ(summary["failed"].size(), 4u);
  EXPECT_GT(summary["mean_bytes"].get<double>(), 1000);
  EXPECT_EQ(summary["formats"]["bilevel-png"], 2);
  EXPECT_EQ(summary["hidden"]["images"], 0) << "no text filter, nothing hidden";
  EXPECT_EQ(summary["hidden"]["largest_share"], 0.0);
  // The scheme is recorded in full.
  const nlohmann::json record = nlohmann::json::parse(read_file(out / "obfuscation.json"));
  EXPECT_EQ(record["scheme"]["method"], "segment");
  EXPECT_EQ(record["scheme"]["params"]["granularity"], "coarse");
  EXPECT_EQ(record["scheme"]["params"]["render"], "borders");
}

// Issue 18, defect 10: "a.jpg" and "a.png" would both be written to "a.png" (and were
// counted as two written): refused before any work, naming both inputs.
TEST(ObfuscateCli, InputsWithOneOutputNameFailBeforeAnyWork) {
  const fs::path dir = testing::temp_dir("obfuscate_cli_collision");
  const cv::Mat grey(32, 32, CV_8UC1, cv::Scalar(128));
  fs::create_directories(dir / "in");
  write_image(dir / "in/a.jpg", grey, ImageFormat::jpg);
  write_image(dir / "in/a.png", grey, ImageFormat::png);
  const fs::path out = dir / "out";
  const CliRun run = run_cli("-q obfuscate -m blur " + (dir / "in").string() + " -o " + out.string(), dir);
  EXPECT_EQ(run.code, 1) << run.out;
  EXPECT_NE(run.err.find((dir / "in/a.jpg").string()), std::string::npos) << run.err;
  EXPECT_NE(run.err.find((dir / "in/a.png").string()), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("would both be written to " + (out / "a").string()), std::string::npos) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_FALSE(fs::exists(out));
}

// Issue 18, defect 11: a file given as the output folder said "internal error".
TEST(ObfuscateCli, AFileAsOutputFolderFailsWithAReason) {
  const fs::path dir = testing::temp_dir("obfuscate_cli_out_file");
  write_image(dir / "a.png", cv::Mat(32, 32, CV_8UC1, cv::Scalar(128)), ImageFormat::png);
  write_file_atomic(dir / "file.txt", "not a folder\n");
  for (const std::string& flag : {"-o " + (dir / "file.txt").string(),
                                 "-o " + (dir / "out").string() + " --labels-out " + (dir / "file.txt").string()}) {
    const CliRun run = run_cli("-q obfuscate -m blur " + (dir / "a.png").string() + " " + flag, dir);
    EXPECT_EQ(run.code, 1) << flag;
    EXPECT_EQ(run.err.find("internal error"), std::string::npos) << run.err;
    EXPECT_NE(run.err.find((dir / "file.txt").string() + ": exists and is not a folder"), std::string::npos) << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_EQ(read_file(dir / "file.txt"), "not a folder\n");
  }
  const CliRun nested = run_cli("-q obfuscate -m blur " + (dir / "a.png").string() + " -o " +
                                (dir / "file.txt/out").string(), dir);
  EXPECT_EQ(nested.code, 1);
  EXPECT_EQ(nested.err.find("internal error"), std::string::npos) << nested.err;
  EXPECT_NE(nested.err.find("cannot create the folder"), std::string::npos) << nested.err;
}

// The summary says what the text filter took for text, so that a user sees its cost on a
// scene before building a map of it (docs/accuracy.md: on fountain-P11 it fills a carved
// panel in every view).
TEST(ObfuscateCli, TheSummarySaysHowMuchTheTextFilterHid) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  const fs::path dir = testing::temp_dir("obfuscate_cli_hidden");
  const cv::Mat street = read_image(testing::shared_data_dir() / "lund/images/01.jpg");
  cv::Mat sign = street.clone();
  cv::putText(sign, "PRIVATE 1234", {150, 400}, cv::FONT_HERSHEY_DUPLEX, 2.5, {20, 20, 20}, 5, cv::LINE_AA);
  fs::create_directories(dir / "in");
  write_image(dir / "in" / "street.png", street, ImageFormat::png);
  write_image(dir / "in" / "sign.png", sign, ImageFormat::png);
  const CliRun run = run_cli("--models-dir " + testing::shared_models_dir().string() +
                                 " obfuscate --method segment --set text-filter=1 " + (dir / "in").string() +
                                 " --out " + (dir / "out").string(),
                             dir);
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json hidden = nlohmann::json::parse(run.out)["hidden"];
  EXPECT_EQ(hidden["images"], 1) << hidden.dump();
  const double share = hidden["largest_share"].get<double>();
  EXPECT_GT(share, 0.005);
  EXPECT_LT(share, 0.2);
  EXPECT_NEAR(hidden["mean_share"].get<double>(), share / 2, 1e-9);
  EXPECT_NE(run.err.find("obfuscate: content hidden in 1 of 2 images"), std::string::npos) << run.err;
}

// One image_seed: `obscura obfuscate --seed S` gives every image the pixels a map built
// with seed S stores (random segment colours depend on the seed).
TEST(ObfuscateCli, SeedGivesTheImagesOfAMapBuiltWithThatSeed) {
  OBSCURA_REQUIRE_DATA();
  const testing::SmallFountain& scene = testing::small_fountain();
  const fs::path dir = testing::temp_dir("obfuscate_cli_seed");
  const std::string scheme = "segment(granularity=coarse,render=masks)";
  MapBuildOptions options;
  options.images_dir = scene.images_dir;
  options.model_dir = scene.model_dir;
  options.obfuscation = ObfuscationScheme::parse(scheme);
  options.retrieval.method = RetrievalMethod::kNone;
  options.exclude = scene.queries;
  options.seed = 5;
  build_map(options, dir / "map.obscura");
  MapDatabase map = MapDatabase::open(dir / "map.obscura");
  const std::vector<MapReference> references = map.read_references(/*with_images=*/true);
  ASSERT_EQ(references.size(), scene.references.size());

  for (const uint64_t seed : {5, 6}) {
    const fs::path out = dir / ("seed" + std::to_string(seed));
    const CliRun run = run_cli("-q obfuscate -m segment --set granularity=coarse --set render=masks --seed " +
                                   std::to_string(seed) + " " + scene.images_dir.string() + " -o " + out.string(),
                               dir);
    ASSERT_EQ(run.code, 0) << run.err;
    for (const MapReference& reference : references) {
      const cv::Mat stored = decode_image(reference.image, {}, reference.name);
      const cv::Mat written = read_image(obfuscated_output_path(out, reference.name, ImageFormat::png));
      ASSERT_EQ(written.size(), stored.size()) << reference.name;
      const double difference = cv::norm(written, stored, cv::NORM_L1);
      if (seed == 5) {
        EXPECT_EQ(difference, 0) << reference.name;
      } else {
        EXPECT_GT(difference, 0) << reference.name << ": another seed, other colours";
      }
    }
  }
}

TEST(ObfuscateCli, FormatsListAndErrors) {
  OBSCURA_REQUIRE_DATA();
  const fs::path dir = testing::temp_dir("obfuscate_cli_formats");
  const std::string image = (testing::shared_data_dir() / "lund/images/01.jpg").string();
  const CliRun pbm = run_cli("-q obfuscate -m canny --format pbm-zst " + image + " -o " + (dir / "pbm").string(), dir);
  EXPECT_EQ(pbm.code, 0) << pbm.err;
  EXPECT_TRUE(is_two_valued(read_image(dir / "pbm/01.pbm.zst")));
  // A photo-like output cannot be bilevel: the image fails with the reason.
  const CliRun bad = run_cli("-q obfuscate -m blur --format bilevel-png " + image + " -o " + (dir / "bad").string(), dir);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("two-valued"), std::string::npos) << bad.err;
  // Unknown methods and parameters fail before any image is read.
  const CliRun unknown = run_cli("obfuscate -m blur --set size=3 " + image + " -o " + (dir / "x").string(), dir);
  EXPECT_EQ(unknown.code, 1);
  EXPECT_NE(unknown.err.find("unknown parameter(s) size"), std::string::npos) << unknown.err;
  EXPECT_FALSE(fs::exists(dir / "x"));
  const CliRun list = run_cli("obfuscate --list --json", dir);
  EXPECT_EQ(list.code, 0);
  const nlohmann::json methods = nlohmann::json::parse(list.out);
  EXPECT_EQ(methods.size(), 8u);
  EXPECT_EQ(methods[5]["name"], "segment");
  EXPECT_EQ(methods[5]["privacy"], "whole-image");
}

}  // namespace
}  // namespace obscura
