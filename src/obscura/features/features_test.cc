#include <algorithm>
#include <cmath>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "obscura/features/epipolar_error.h"
#include "obscura/features/extractor.h"
#include "obscura/features/keypoint_selection.h"
#include "obscura/features/opencv_extractor.h"
#include "obscura/features/matcher.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

void expect_error(const std::function<void()>& call, const std::string& part) {
  try {
    call();
    ADD_FAILURE() << "expected an error mentioning '" << part << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

// Smoothed noise: blob-like texture every detector finds plenty of keypoints in.
cv::Mat texture(int width, int height, uint64_t seed) {
  Random rng(seed);
  cv::Mat noise(height, width, CV_32F);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) noise.at<float>(y, x) = static_cast<float>(rng.uniform());
  }
  // Blobs at several scales, so that detectors find structure in every octave.
  cv::Mat sum = cv::Mat::zeros(noise.size(), CV_32F);
  for (double sigma : {2.0, 4.0, 8.0}) {
    cv::Mat blurred;
    cv::GaussianBlur(noise, blurred, cv::Size(0, 0), sigma);
    cv::normalize(blurred, blurred, -1, 1, cv::NORM_MINMAX);
    sum += blurred;
  }
  cv::normalize(sum, noise, 0, 255, cv::NORM_MINMAX);
  cv::Mat image;
  noise.convertTo(image, CV_8U);
  return image;
}

TEST(Matches, AsPixelsKeepTheirOrderAndTheirKeypointsPositions) {
  Features query, reference;
  query.keypoints = {{1.5f, 2.5f}, {10, 20}};
  reference.keypoints = {{100, 200}, {3, 4}, {7.25f, 8}};
  const auto pixels = matched_pixels(query, reference, {{1, 2, 0.9f}, {0, 1, 0.5f}});
  ASSERT_EQ(pixels.size(), 2u);
  EXPECT_EQ(pixels[0].first, Eigen::Vector2d(10, 20));
  EXPECT_EQ(pixels[0].second, Eigen::Vector2d(7.25, 8));
  EXPECT_EQ(pixels[1].first, Eigen::Vector2d(1.5, 2.5));
  EXPECT_EQ(pixels[1].second, Eigen::Vector2d(3, 4));
  EXPECT_TRUE(matched_pixels(query, reference, {}).empty());
}

TEST(KeypointSelection, KeepsTheStrongestAndSpreadsThemOnRequest) {
  std::vector<Keypoint> keypoints;
  // 100 strong keypoints crowd the top-left corner, 100 weaker ones cover the image.
  for (int i = 0; i < 100; ++i) keypoints.push_back({5.0f + i % 10, 5.0f + i / 10, 1, 0, 100.0f + i});
  for (int i = 0; i < 100; ++i) keypoints.push_back({50.0f + 90 * (i % 10), 50.0f + 90 * (i / 10), 1, 0, 1.0f + i});
  const cv::Size size(1000, 1000);

  const std::vector<int> top = select_keypoints(keypoints, 50, false, 10, size);
  ASSERT_EQ(top.size(), 50u);
  EXPECT_EQ(top.front(), 99);  // the highest score first
  for (int index : top) EXPECT_LT(index, 100);

  const std::vector<int> even = select_keypoints(keypoints, 50, true, 10, size);
  ASSERT_EQ(even.size(), 50u);
  std::set<int> cells;
  for (int index : even) {
    cells.insert(static_cast<int>(keypoints[index].x / 100) + 10 * static_cast<int>(keypoints[index].y / 100));
  }
  EXPECT_GE(cells.size(), 49u);  // one per cell, the crowded cell's best included
  EXPECT_TRUE(std::is_sorted(even.begin(), even.end(), [&](int a, int b) {
    return keypoints[a].score > keypoints[b].score;
  }));
  EXPECT_EQ(select_keypoints(keypoints, 0, true, 10, size).size(), keypoints.size());
}

TEST(Extractors, KeypointsUseTheColmapPixelConventionAtEveryScale) {
  // A Gaussian blob centred on OpenCV pixel (150, 100): COLMAP position (150.5, 100.5).
  cv::Mat image(300, 400, CV_8U, cv::Scalar(0));
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const double r2 = (x - 150.0) * (x - 150.0) + (y - 100.0) * (y - 100.0);
      image.at<uint8_t>(y, x) = static_cast<uint8_t>(std::lround(250 * std::exp(-r2 / (2 * 8.0 * 8.0))));
    }
  }
  for (const char* max_size : {"0", "200"}) {
    Params params;
    params.set("max_size", max_size);
    const Features f = make_extractor("sift", params, "")->extract(image);
    ASSERT_FALSE(f.keypoints.empty()) << max_size;
    double best = 1e9;
    for (const Keypoint& kp : f.keypoints) best = std::min(best, std::hypot(kp.x - 150.5, kp.y - 100.5));
    EXPECT_LT(best, 0.1) << "max_size " << max_size;
    EXPECT_EQ(f.image_size, image.size());
  }
}

// An image and its exact half-size copy (area averaging keeps pixel centres aligned):
// correct matches satisfy x_half = x_full / 2 with no systematic offset.
void expect_half_size_maps_by_one_half(const cv::Mat& full, const std::string& name, double tolerance) {
  cv::Mat half;
  cv::resize(full, half, cv::Size(full.cols / 2, full.rows / 2), 0, 0, cv::INTER_AREA);
  Params params;
  if (name != "xfeat") params.set("max_size", "0");
  const auto extractor = make_extractor(name, params, testing::shared_models_dir());
  const Features a = extractor->extract(full);
  const Features b = extractor->extract(half);
  double sum_x = 0, sum_y = 0;
  int n = 0;
  for (const Match& m : match_features(a, b, MatcherOptions::for_extractor(name))) {
    const double ex = b.keypoints[m.reference].x - a.keypoints[m.query].x / 2;
    const double ey = b.keypoints[m.reference].y - a.keypoints[m.query].y / 2;
    if (std::hypot(ex, ey) > 2) continue;  // a wrong match
    sum_x += ex;
    sum_y += ey;
    ++n;
  }
  ASSERT_GE(n, 50) << name;
  EXPECT_LT(std::abs(sum_x / n), tolerance) << name << " mean x offset " << sum_x / n;
  EXPECT_LT(std::abs(sum_y / n), tolerance) << name << " mean y offset " << sum_y / n;
}

TEST(Extractors, ClassicalHalfSizeCopyMapsByExactlyOneHalf) {
  const cv::Mat full = texture(800, 600, 11);
  expect_half_size_maps_by_one_half(full, "sift", 0.05);
  expect_half_size_maps_by_one_half(full, "akaze", 0.05);
  // FAST corners carry a detector bias of their own (in level pixels), which does not
  // cancel between pyramid levels of different scale.
  expect_half_size_maps_by_one_half(full, "orb", 0.3);
}

TEST(Extractors, XFeatHalfSizeCopyMapsByExactlyOneHalf) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  const cv::Mat image = cv::imread(
      (testing::shared_data_dir() / "strecha" / "fountain-P11" / "images" / "0005.jpg").string(),
      cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty());
  expect_half_size_maps_by_one_half(image(cv::Rect(200, 100, 1024, 768)).clone(), "xfeat", 0.2);
}

// A shifted copy of an image: every correct match moves by the shift.
void expect_matches_follow_shift(const std::string& name, const std::filesystem::path& models,
                                 double min_fraction) {
  const cv::Mat base = texture(720, 560, 7);
  const int dx = 24, dy = 16;  // multiples of XFeat's 8-pixel cells
  const cv::Mat a = base(cv::Rect(dx, dy, 640, 480)).clone();
  const cv::Mat b = base(cv::Rect(0, 0, 640, 480)).clone();
  const auto extractor = make_extractor(name, Params(), models);
  const Features fa = extractor->extract(a);
  const Features fb = extractor->extract(b);
  EXPECT_EQ(fa.extractor, name);
  const std::vector<Match> matches = match_features(fa, fb, MatcherOptions::for_extractor(name));
  ASSERT_GE(matches.size(), 50u) << name;
  int consistent = 0;
  for (const Match& m : matches) {
    const Keypoint& p = fa.keypoints[m.query];
    const Keypoint& q = fb.keypoints[m.reference];
    // ORB detects on coarse pyramid levels: allow its level's pixel size.
    consistent += std::hypot(q.x - (p.x + dx), q.y - (p.y + dy)) < std::max(1.0f, p.scale / 31.0f);
  }
  EXPECT_GE(consistent, min_fraction * matches.size()) << name << ": " << consistent << " of " << matches.size();
}

TEST(Extractors, ClassicalMatchesFollowAKnownShift) {
  for (const char* name : {"sift", "rootsift", "akaze", "orb"}) expect_matches_follow_shift(name, "", 0.9);
}

TEST(Extractors, XFeatMatchesFollowAKnownShift) {
  OBSCURA_REQUIRE_MODELS();
  expect_matches_follow_shift("xfeat", testing::shared_models_dir(), 0.9);
}

TEST(Extractors, XFeatDescriptorsAreUnitLengthAndResizedModeMapsBack) {
  OBSCURA_REQUIRE_MODELS();
  const cv::Mat image = texture(900, 500, 3);
  Params params;
  params.set("mode", "resize");
  params.set("max_keypoints", "300");
  const Features f = make_extractor("xfeat", params, testing::shared_models_dir())->extract(image);
  ASSERT_EQ(f.size(), 300u);
  ASSERT_EQ(f.descriptors.cols, 64);
  for (int i = 0; i < f.descriptors.rows; ++i) EXPECT_NEAR(cv::norm(f.descriptors.row(i)), 1.0, 1e-4);
  for (const Keypoint& kp : f.keypoints) {
    EXPECT_GT(kp.x, 0);
    EXPECT_LT(kp.x, 900);
    EXPECT_GT(kp.y, 0);
    EXPECT_LT(kp.y, 500);
  }
  EXPECT_TRUE(std::is_sorted(f.keypoints.begin(), f.keypoints.end(),
                             [](const Keypoint& a, const Keypoint& b) { return a.score > b.score; }));
}

TEST(Extractors, AreSafeToShareBetweenThreads) {
  std::vector<std::unique_ptr<FeatureExtractor>> extractors;
  extractors.push_back(make_extractor("orb", Params(), ""));
  if (!testing::shared_models_dir().empty()) {
    extractors.push_back(make_extractor("xfeat", Params(), testing::shared_models_dir()));
  }
  const std::vector<cv::Mat> images = {texture(640, 480, 1), texture(640, 480, 2), texture(640, 480, 3)};
  for (const auto& extractor : extractors) {
    std::vector<Features> sequential;
    for (const cv::Mat& image : images) sequential.push_back(extractor->extract(image));
    std::vector<Features> parallel(images.size());
    std::vector<std::thread> threads;
    for (size_t i = 0; i < images.size(); ++i) {
      threads.emplace_back([&, i] { parallel[i] = extractor->extract(images[i]); });
    }
    for (std::thread& t : threads) t.join();
    for (size_t i = 0; i < images.size(); ++i) {
      EXPECT_EQ(parallel[i].keypoints, sequential[i].keypoints) << extractor->name();
      EXPECT_EQ(cv::norm(parallel[i].descriptors, sequential[i].descriptors, cv::NORM_INF), 0) << extractor->name();
    }
  }
}

TEST(Extractors, RootSiftFromSiftIsTheRootSiftExtraction) {
  const cv::Mat image = texture(640, 480, 21);
  const Params options = Params::parse({"max_keypoints=500"});
  const auto sift = make_extractor("sift", options, "");
  const auto root_sift = make_extractor("rootsift", options, "");
  const Features from_sift = root_sift_from_sift(sift->extract(image));
  const Features extracted = root_sift->extract(image);
  ASSERT_GT(extracted.size(), 100u);
  EXPECT_EQ(from_sift.extractor, extracted.extractor);
  ASSERT_EQ(from_sift.size(), extracted.size());
  for (size_t k = 0; k < extracted.size(); ++k) {
    EXPECT_EQ(from_sift.keypoints[k].x, extracted.keypoints[k].x);
    EXPECT_EQ(from_sift.keypoints[k].y, extracted.keypoints[k].y);
  }
  EXPECT_EQ(cv::norm(from_sift.descriptors, extracted.descriptors, cv::NORM_INF), 0.0);

  EXPECT_TRUE(is_root_sift_of(*root_sift, *sift));
  EXPECT_FALSE(is_root_sift_of(*make_extractor("rootsift", {}, ""), *sift));  // other max_keypoints
  EXPECT_FALSE(is_root_sift_of(*sift, *sift));
  EXPECT_THROW(root_sift_from_sift(extracted), Error);
}

TEST(Extractors, RejectBadNamesParametersAndImages) {
  expect_error([] { make_extractor("surf", Params(), ""); }, "unknown extractor 'surf'");
  Params typo;
  typo.set("max_keypointz", "10");
  expect_error([&] { make_extractor("sift", typo, ""); }, "max_keypointz");
  Params negative;
  negative.set("max_keypoints", "-1");
  expect_error([&] { make_extractor("orb", negative, ""); }, "max_keypoints");
  expect_error([] { make_extractor("xfeat", Params(), testing::temp_dir("no_models")); }, "xfeat.onnx");
  const auto sift = make_extractor("sift", Params(), "");
  expect_error([&] { sift->extract(cv::Mat()); }, "empty");
  expect_error([&] { sift->extract(cv::Mat(10, 10, CV_32F, cv::Scalar(0))); }, "8-bit");
  EXPECT_NE(sift->signature(), make_extractor("rootsift", Params(), "")->signature());
}

// Queries are noisy copies of database descriptors in shuffled order, plus distractors.
struct SyntheticSet {
  Features query, database;
  std::vector<int> truth;  // database index of each query, -1 for distractors
};

SyntheticSet synthetic_set(int n, int distractors, bool binary, uint64_t seed) {
  Random rng(seed);
  SyntheticSet s;
  const int dim = binary ? 32 : 128;
  const DescriptorKind kind = binary ? DescriptorKind::kBinary : DescriptorKind::kFloat;
  s.database.descriptor_kind = s.query.descriptor_kind = kind;
  s.database.descriptors.create(n, dim, descriptor_cv_type(kind));
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < dim; ++d) {
      if (binary) s.database.descriptors.at<uint8_t>(i, d) = static_cast<uint8_t>(rng.uniform_index(256));
      else s.database.descriptors.at<float>(i, d) = static_cast<float>(rng.normal());
    }
    s.database.keypoints.push_back({static_cast<float>(i), 0, 1, 0, 1});
  }
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  for (int i = n - 1; i > 0; --i) std::swap(order[i], order[rng.uniform_index(i + 1)]);
  s.query.descriptors.create(n + distractors, dim, s.database.descriptors.type());
  for (int i = 0; i < n + distractors; ++i) {
    const bool real = i < n;
    s.truth.push_back(real ? order[i] : -1);
    for (int d = 0; d < dim; ++d) {
      if (binary) {
        uint8_t v = real ? s.database.descriptors.at<uint8_t>(order[i], d) : static_cast<uint8_t>(rng.uniform_index(256));
        if (real && rng.uniform() < 0.1) v ^= static_cast<uint8_t>(1u << rng.uniform_index(8));
        s.query.descriptors.at<uint8_t>(i, d) = v;
      } else {
        s.query.descriptors.at<float>(i, d) =
            real ? s.database.descriptors.at<float>(order[i], d) + 0.1f * static_cast<float>(rng.normal())
                 : static_cast<float>(rng.normal());
      }
    }
    s.query.keypoints.push_back({static_cast<float>(i), 0, 1, 0, 1});
  }
  return s;
}

TEST(Matcher, RecoversNoisyCopiesAndRejectsDistractors) {
  for (bool binary : {false, true}) {
    const SyntheticSet s = synthetic_set(400, 100, binary, binary ? 2 : 1);
    for (const char* search : {"brute", "flann"}) {
      MatcherOptions options;
      options.search = search;
      const std::vector<Match> matches = match_features(s.query, s.database, options);
      int correct = 0;
      for (const Match& m : matches) correct += s.truth[m.query] == m.reference;
      const double wanted = std::string(search) == "brute" ? 1.0 : 0.9;
      EXPECT_GE(correct, wanted * 400) << search << (binary ? " binary" : " float");
      EXPECT_LE(matches.size() - correct, 5u) << search << (binary ? " binary" : " float");
      EXPECT_TRUE(std::is_sorted(matches.begin(), matches.end(), [](const Match& a, const Match& b) {
        return a.confidence > b.confidence;
      }));
      for (const Match& m : matches) {
        EXPECT_GT(m.confidence, 0);
        EXPECT_LE(m.confidence, 1);
      }
    }
  }
}

TEST(Matcher, FlannIsDeterministicForASeed) {
  const SyntheticSet s = synthetic_set(1000, 0, false, 5);
  MatcherOptions options;
  options.search = "flann";
  options.neighbor.flann_checks = 8;  // few checks: results depend on the trees built
  EXPECT_EQ(match_features(s.query, s.database, options), match_features(s.query, s.database, options));
}

TEST(Matcher, RatioTestMutualCheckCosineAndTopN) {
  // Two identical database rows: the ratio test must reject the ambiguous match.
  Features a, b;
  a.descriptors = (cv::Mat_<float>(2, 2) << 1, 0, 0, 1);
  b.descriptors = (cv::Mat_<float>(3, 2) << 1, 0.1f, 1, 0.1f, 0.1f, 1);
  for (int i = 0; i < 2; ++i) a.keypoints.push_back({});
  for (int i = 0; i < 3; ++i) b.keypoints.push_back({});
  MatcherOptions ratio;
  std::vector<Match> m = match_features(a, b, ratio);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].query, 1);
  EXPECT_EQ(m[0].reference, 2);

  MatcherOptions plain;
  plain.ratio = 1.0;
  plain.mutual = false;
  m = match_features(a, b, plain);
  ASSERT_EQ(m.size(), 2u);
  // Without the ratio test the confidence is the cosine similarity.
  EXPECT_NEAR(m[0].confidence, 1 / std::sqrt(1.01), 1e-5);

  plain.min_cosine = 0.999;
  EXPECT_TRUE(match_features(a, b, plain).empty());

  const SyntheticSet s = synthetic_set(300, 0, false, 9);
  MatcherOptions top;
  top.top_n = 50;
  m = match_features(s.query, s.database, top);
  ASSERT_EQ(m.size(), 50u);
  const std::vector<Match> all = match_features(s.query, s.database, MatcherOptions());
  EXPECT_EQ(std::vector<Match>(all.begin(), all.begin() + 50), m);

  // Mutual: every reference keypoint used once.
  std::set<int> used;
  for (const Match& match : all) EXPECT_TRUE(used.insert(match.reference).second);
}

TEST(Matcher, RejectsIncompatibleFeatures) {
  Features sift, xfeat, orb;
  sift.extractor = "sift";
  sift.descriptors = cv::Mat(1, 128, CV_32F, cv::Scalar(1));
  sift.keypoints.resize(1);
  xfeat = sift;
  xfeat.extractor = "xfeat";
  orb.extractor = "sift";
  orb.descriptors = cv::Mat(1, 32, CV_8U, cv::Scalar(1));
  orb.descriptor_kind = DescriptorKind::kBinary;
  orb.keypoints.resize(1);
  expect_error([&] { match_features(sift, xfeat, MatcherOptions()); }, "sift features against xfeat");
  expect_error([&] { match_features(sift, orb, MatcherOptions()); }, "float descriptors against binary");
  Features bytes = sift;
  bytes.descriptor_kind = DescriptorKind::kUint8;
  expect_error([&] { bytes.check("SIFT"); }, "uint8 descriptors must be CV_8U");
  bytes.descriptors = cv::Mat(1, 128, CV_8U, cv::Scalar(1));
  expect_error([&] { match_features(sift, bytes, MatcherOptions()); }, "float descriptors against uint8");
  Features broken = sift;
  broken.keypoints.resize(2);
  expect_error([&] { match_features(broken, sift, MatcherOptions()); }, "2 keypoints but 1 descriptor rows");
  Params bad;
  bad.set("ratio", "0");
  expect_error([&] { MatcherOptions::from_params(bad, MatcherOptions()); }, "ratio");
}

TEST(EpipolarError, IsZeroForTrueCorrespondencesAndGrowsWithOffsets) {
  for (const char* camera_text : {"PINHOLE 640 480 500 510 320 240", "SIMPLE_RADIAL 640 480 500 320 240 -0.1"}) {
    const Camera camera = Camera::parse(camera_text);
    const Rigid3d pose1 = Rigid3d::from_center(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0));
    const Eigen::Matrix3d R2 = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Rigid3d pose2 = Rigid3d::from_center(R2, Eigen::Vector3d(1, 0.1, 0));
    const EpipolarError epipolar(camera, pose1, camera, pose2);
    Random rng(1);
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d X(rng.uniform(-2, 2), rng.uniform(-1.5, 1.5), rng.uniform(4, 8));
      const Eigen::Vector2d p1 = camera.project(pose1 * X);
      const Eigen::Vector2d p2 = camera.project(pose2 * X);
      EXPECT_LT(*epipolar.sampson_distance(p1, p2), 1e-6) << camera_text;
      // Along the epipolar line the error stays zero; across it, Sampson's first-order
      // distance shares the offset between both images: more than nothing, at most all.
      const Eigen::Vector2d p2_near = camera.project(pose2 * (X + 0.3 * X.normalized()));
      const Eigen::Vector2d along = (p2_near - p2).normalized();
      const Eigen::Vector2d across(-along.y(), along.x());
      EXPECT_LT(*epipolar.sampson_distance(p1, p2 + 5 * along), camera.has_distortion() ? 0.05 : 1e-6);
      const double d = *epipolar.sampson_distance(p1, p2 + 5 * across);
      EXPECT_GT(d, 1.0);
      EXPECT_LE(d, 5.0 + 1e-6);
    }
  }
  expect_error([] { EpipolarError(Camera::parse("PINHOLE 10 10 5 5 5 5"), Rigid3d(), Camera::parse("PINHOLE 10 10 5 5 5 5"), Rigid3d()); },
               "distinct camera centres");
}

}  // namespace
}  // namespace obscura
