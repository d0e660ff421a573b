#include "obscura/localization/guided_matching.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include <cmath>

#include "obscura/geometry/skew.h"
#include "obscura/geometry/synthetic.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

// Two cameras 1 m apart looking at points 4-6 m away; each scene point gets a random
// descriptor seen (with a little noise) in both images.
struct TwoViewScene {
  Camera camera{CameraModel::kPinhole, 640, 480, {500, 500, 320, 240}};
  Rigid3d query_from_world, reference_from_world;
  Features query, reference;
  std::vector<int> truth;  // reference keypoint of each query keypoint
};

TwoViewScene make_scene(uint64_t seed, int num_points) {
  Random random(seed);
  TwoViewScene scene;
  scene.query_from_world = look_at({0, 0, 0}, {0, 5, 0}).to_rigid();
  scene.reference_from_world = look_at({1, 0, 0.2}, {0, 5, 0}).to_rigid();
  scene.query.descriptors.create(0, 32, CV_32F);
  scene.reference.descriptors.create(0, 32, CV_32F);
  while (static_cast<int>(scene.truth.size()) < num_points) {
    const Eigen::Vector3d point(4 * random.uniform() - 2, 4 + 2 * random.uniform(), 3 * random.uniform() - 1.5);
    const Eigen::Vector3d in_query = scene.query_from_world * point;
    const Eigen::Vector3d in_reference = scene.reference_from_world * point;
    const Eigen::Vector2d p = scene.camera.project(in_query), q = scene.camera.project(in_reference);
    if (p.x() < 0 || p.y() < 0 || p.x() > 640 || p.y() > 480 || q.x() < 0 || q.y() < 0 || q.x() > 640 || q.y() > 480) {
      continue;
    }
    cv::Mat descriptor(1, 32, CV_32F), noisy(1, 32, CV_32F);
    for (int k = 0; k < 32; ++k) {
      descriptor.at<float>(k) = static_cast<float>(random.uniform());
      noisy.at<float>(k) = descriptor.at<float>(k) + static_cast<float>(0.02 * (random.uniform() - 0.5));
    }
    scene.query.keypoints.push_back({static_cast<float>(p.x()), static_cast<float>(p.y())});
    scene.reference.keypoints.push_back({static_cast<float>(q.x()), static_cast<float>(q.y())});
    scene.query.descriptors.push_back(descriptor);
    scene.reference.descriptors.push_back(noisy);
    scene.truth.push_back(static_cast<int>(scene.truth.size()));
  }
  return scene;
}

std::vector<Match> guided(const TwoViewScene& scene, const Rigid3d& query_from_world,
                          const GuidedMatchingOptions& options = {}) {
  return match_along_epipolar_lines(scene.query, scene.camera, query_from_world, scene.reference, scene.camera,
                                    scene.reference_from_world, options);
}

TEST(GuidedMatching, FindsTheTrueMatchesAlongTheLines) {
  const TwoViewScene scene = make_scene(1, 200);
  const std::vector<Match> matches = guided(scene, scene.query_from_world);
  EXPECT_GE(matches.size(), 195u);
  for (const Match& m : matches) EXPECT_EQ(m.reference, scene.truth[m.query]);
  for (size_t i = 1; i < matches.size(); ++i) EXPECT_GE(matches[i - 1].confidence, matches[i].confidence);
}

TEST(GuidedMatching, IgnoresLookAlikesOffTheLine) {
  // A copy of query keypoint 0's descriptor, 40 px from its epipolar line and closer in
  // descriptor space than the true match: unguided matching would take it.
  TwoViewScene scene = make_scene(2, 50);
  const Keypoint& truth = scene.reference.keypoints[0];
  scene.reference.keypoints.push_back({truth.x, truth.y + 40});
  scene.reference.descriptors.push_back(scene.query.descriptors.row(0).clone());
  const std::vector<Match> matches = guided(scene, scene.query_from_world);
  bool found = false;
  for (const Match& m : matches) {
    EXPECT_NE(m.reference, 50);
    found = found || (m.query == 0 && m.reference == 0);
  }
  EXPECT_TRUE(found);
}

TEST(GuidedMatching, AmbiguousCandidatesOnTheLineFailTheRatioTest) {
  // A second reference keypoint on query keypoint 0's line with its descriptor exactly:
  // two equally good candidates.
  TwoViewScene scene = make_scene(3, 50);
  const Keypoint& truth = scene.reference.keypoints[0];
  scene.reference.keypoints.push_back({truth.x + 0.5f, truth.y});
  scene.reference.descriptors.push_back(scene.reference.descriptors.row(0).clone());
  for (const Match& m : guided(scene, scene.query_from_world)) EXPECT_NE(m.query, 0);
}

TEST(GuidedMatching, AWrongPoseFindsFewMatches) {
  const TwoViewScene scene = make_scene(4, 200);
  Rigid3d wrong = scene.query_from_world;
  wrong.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY())) * wrong.rotation;
  EXPECT_LT(guided(scene, wrong).size(), 60u);
}

// The definition, keypoint pair by keypoint pair: every reference keypoint within the band
// and in front of both cameras is a candidate; nearest and second nearest per query
// keypoint, nearest query keypoint per reference keypoint (first on ties), ratio test,
// mutual check.
std::vector<Match> exhaustive_guided(const TwoViewScene& scene, const Rigid3d& query_from_world, double band_px,
                                     double ratio) {
  const Rigid3d query_from_reference = query_from_world * scene.reference_from_world.inverse();
  const Eigen::Matrix3d R = query_from_reference.rotation.toRotationMatrix();
  const Eigen::Vector3d t = query_from_reference.translation;
  const Eigen::Matrix3d E = skew(t) * R;
  const double fx = scene.camera.focal_x(), fy = scene.camera.focal_y();
  const auto bearing = [&](const Keypoint& k) { return scene.camera.pixel_to_normalized(k.position())->homogeneous().eval(); };
  const auto distance = [](const cv::Mat& a, int i, const cv::Mat& b, int j) { return cv::norm(a.row(i), b.row(j)); };
  const int nq = static_cast<int>(scene.query.size()), nr = static_cast<int>(scene.reference.size());
  std::vector<int> best(nq, -1);
  std::vector<double> d1(nq, INFINITY), d2(nq, INFINITY), reference_best(nr, INFINITY);
  std::vector<int> reference_best_query(nr, -1);
  for (int i = 0; i < nq; ++i) {
    const Eigen::Vector3d q = bearing(scene.query.keypoints[i]);
    const Eigen::Vector3d line = E.transpose() * q;
    const double max_residual = band_px * std::hypot(line.x() / fx, line.y() / fy);
    for (int j = 0; j < nr; ++j) {
      const Eigen::Vector3d r = bearing(scene.reference.keypoints[j]);
      if (std::abs(line.dot(r)) > max_residual) continue;
      const Eigen::Vector3d ray = R * r;
      const double qq = q.squaredNorm(), qr = q.dot(ray), rr = ray.squaredNorm(), det = qq * rr - qr * qr;
      if (!(det > 1e-15 * qq * rr)) continue;
      if ((rr * q.dot(t) - qr * ray.dot(t)) / det <= 0 || (qr * q.dot(t) - qq * ray.dot(t)) / det <= 0) continue;
      const double d = distance(scene.query.descriptors, i, scene.reference.descriptors, j);
      if (d < d1[i]) {
        d2[i] = d1[i];
        d1[i] = d;
        best[i] = j;
      } else if (d < d2[i]) {
        d2[i] = d;
      }
      if (d < reference_best[j]) {
        reference_best[j] = d;
        reference_best_query[j] = i;
      }
    }
  }
  std::vector<Match> matches;
  for (int i = 0; i < nq; ++i) {
    if (best[i] < 0 || reference_best_query[best[i]] != i || !(d1[i] < ratio * d2[i])) continue;
    matches.push_back({i, best[i], std::isfinite(d2[i]) && d2[i] > 0 ? static_cast<float>(1 - d1[i] / d2[i]) : 1.0f});
  }
  std::stable_sort(matches.begin(), matches.end(), [](const Match& a, const Match& b) { return a.confidence > b.confidence; });
  return matches;
}

TEST(GuidedMatching, FindsExactlyWhatAnExhaustiveScanFinds) {
  // Integer descriptors (as SIFT's), so that both sides compute the same distances; many
  // keypoints, wide bands and a wrong pose, so that the strips the search uses matter.
  TwoViewScene scene = make_scene(6, 1500);
  Random random(7);
  for (int r = 0; r < scene.reference.descriptors.rows; ++r) {
    for (int k = 0; k < 32; ++k) {
      scene.query.descriptors.at<float>(r, k) = std::round(40 * scene.query.descriptors.at<float>(r, k));
      scene.reference.descriptors.at<float>(r, k) =
          std::round(40 * scene.reference.descriptors.at<float>(r, k) + 6 * (random.uniform() - 0.5));
    }
  }
  Rigid3d wrong = scene.query_from_world;
  wrong.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitX())) * wrong.rotation;
  size_t total = 0;
  for (const Rigid3d& pose : {scene.query_from_world, wrong}) {
    for (const double band : {1.0, 4.0, 30.0}) {
      const std::vector<Match> fast = guided(scene, pose, {band, 0.9});
      const std::vector<Match> slow = exhaustive_guided(scene, pose, band, 0.9);
      ASSERT_EQ(fast.size(), slow.size()) << "band " << band;
      total += fast.size();
      for (size_t m = 0; m < fast.size(); ++m) {
        EXPECT_EQ(fast[m].query, slow[m].query);
        EXPECT_EQ(fast[m].reference, slow[m].reference);
        EXPECT_EQ(fast[m].confidence, slow[m].confidence);
      }
    }
  }
  EXPECT_GT(total, 1500u);
}

TEST(GuidedMatching, BadInputIsAnError) {
  TwoViewScene scene = make_scene(5, 10);
  EXPECT_THROW(guided(scene, scene.query_from_world, {0.0, 0.9}), Error);
  EXPECT_THROW(guided(scene, scene.query_from_world, {4.0, 1.5}), Error);
  scene.reference.descriptors = cv::Mat(10, 16, CV_32F, cv::Scalar(0));
  EXPECT_THROW(guided(scene, scene.query_from_world), Error);
  scene.query = Features{};
  EXPECT_TRUE(guided(scene, scene.query_from_world).empty());
}

// Byte (SIFT) descriptors are compared as vectors, not as bits: whole numbers 0..255 give
// exactly the matches and confidences of their float copies.
TEST(GuidedMatching, ByteDescriptorsMatchLikeTheirFloatCopies) {
  TwoViewScene scene = make_scene(4, 120);
  for (Features* features : {&scene.query, &scene.reference}) {
    features->descriptors.convertTo(features->descriptors, CV_32F, 255.0);
    for (float& value : cv::Mat_<float>(features->descriptors)) value = std::clamp(std::round(value), 0.0f, 255.0f);
  }
  const std::vector<Match> expected = guided(scene, scene.query_from_world);
  ASSERT_GE(expected.size(), 100u);
  TwoViewScene bytes = scene;
  for (Features* features : {&bytes.query, &bytes.reference}) {
    features->descriptors.convertTo(features->descriptors, CV_8U);
    features->descriptor_kind = DescriptorKind::kUint8;
  }
  EXPECT_EQ(guided(bytes, bytes.query_from_world), expected);
  bytes.reference.descriptor_kind = DescriptorKind::kBinary;
  EXPECT_THROW(guided(bytes, bytes.query_from_world), Error);
}

}  // namespace
}  // namespace obscura
