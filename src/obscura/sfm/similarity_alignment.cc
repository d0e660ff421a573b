#include "obscura/sfm/similarity_alignment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <Eigen/SVD>

#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

double median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  const double upper = values[mid];
  if (values.size() % 2) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + mid));
}

struct Score {
  int inliers = 0;
  double cost = std::numeric_limits<double>::infinity();
  bool better_than(const Score& other) const {
    return inliers > other.inliers || (inliers == other.inliers && cost < other.cost);
  }
};

Score score(const Similarity3d& transform, const std::vector<Eigen::Vector3d>& source,
            const std::vector<Eigen::Vector3d>& target, double threshold2, std::vector<char>* mask) {
  Score result{0, 0};
  if (mask) mask->assign(source.size(), 0);
  for (size_t i = 0; i < source.size(); ++i) {
    const double e2 = (target[i] - transform * source[i]).squaredNorm();
    if (!(e2 < threshold2)) continue;
    ++result.inliers;
    result.cost += e2;
    if (mask) (*mask)[i] = 1;
  }
  return result;
}

}  // namespace

Rigid3d Similarity3d::transform_pose(const Rigid3d& cam_from_world) const {
  const Eigen::Quaterniond orientation = cam_from_world.rotation * rotation.conjugate();
  return Rigid3d::from_center(orientation.toRotationMatrix(), *this * cam_from_world.center());
}

nlohmann::json Similarity3d::to_json() const {
  return {{"scale", scale},
          {"qvec", {rotation.w(), rotation.x(), rotation.y(), rotation.z()}},
          {"tvec", {translation.x(), translation.y(), translation.z()}}};
}

bool umeyama_similarity(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                        Similarity3d* similarity) {
  const size_t n = source.size();
  if (n < 3 || target.size() != n) return false;
  Eigen::Vector3d mean_source = Eigen::Vector3d::Zero(), mean_target = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    mean_source += source[i];
    mean_target += target[i];
  }
  mean_source /= static_cast<double>(n);
  mean_target /= static_cast<double>(n);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double variance_source = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d s = source[i] - mean_source;
    covariance += (target[i] - mean_target) * s.transpose();
    variance_source += s.squaredNorm();
  }
  covariance /= static_cast<double>(n);
  variance_source /= static_cast<double>(n);
  if (!(variance_source > 0) || !covariance.allFinite()) return false;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d singular = svd.singularValues();
  // Collinear points leave the rotation about their line free.
  if (!(singular[1] > 1e-12 * singular[0])) return false;
  Eigen::Vector3d signs(1, 1, 1);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) signs[2] = -1;
  const Eigen::Matrix3d R = svd.matrixU() * signs.asDiagonal() * svd.matrixV().transpose();
  similarity->scale = singular.dot(signs) / variance_source;
  if (!(similarity->scale > 0)) return false;
  similarity->rotation = Eigen::Quaterniond(R).normalized();
  similarity->translation = mean_target - similarity->scale * (R * mean_source);
  return similarity->translation.allFinite();
}

void SimilarityAlignmentOptions::check() const {
  if (!(max_error >= 0)) fail("alignment max_error: expected >= 0 (0: relative to the scene), got {}", max_error);
  if (!(relative_threshold > 0)) fail("alignment relative_threshold: expected > 0, got {}", relative_threshold);
  if (iterations < 1) fail("alignment iterations: expected >= 1, got {}", iterations);
}

SimilarityAlignment align_points(const std::vector<Eigen::Vector3d>& source,
                                 const std::vector<Eigen::Vector3d>& target,
                                 const SimilarityAlignmentOptions& options) {
  options.check();
  if (source.size() != target.size()) {
    fail("similarity alignment: {} source points but {} target points", source.size(), target.size());
  }
  const int n = static_cast<int>(source.size());
  if (n < 3) fail("similarity alignment: needs at least 3 corresponding cameras, got {}", n);

  SimilarityAlignment result;
  result.threshold = options.max_error;
  if (result.threshold == 0) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& p : target) centroid += p;
    centroid /= n;
    std::vector<double> spread;
    for (const Eigen::Vector3d& p : target) spread.push_back((p - centroid).norm());
    result.threshold = options.relative_threshold * median(spread);
    if (!(result.threshold > 0)) fail("similarity alignment: the reference cameras all share one position");
  }
  const double threshold2 = result.threshold * result.threshold;

  Random random(options.seed);
  Score best;
  Similarity3d best_transform;
  bool found = false;
  std::vector<Eigen::Vector3d> sample_source(3), sample_target(3);
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    int picks[3];
    for (int k = 0; k < 3; ++k) {
      bool repeated;
      do {
        picks[k] = static_cast<int>(random.uniform_index(static_cast<uint32_t>(n)));
        repeated = false;
        for (int j = 0; j < k; ++j) repeated = repeated || picks[j] == picks[k];
      } while (repeated);
      sample_source[k] = source[picks[k]];
      sample_target[k] = target[picks[k]];
    }
    Similarity3d candidate;
    if (!umeyama_similarity(sample_source, sample_target, &candidate)) continue;
    const Score candidate_score = score(candidate, source, target, threshold2, nullptr);
    if (!found || candidate_score.better_than(best)) {
      best = candidate_score;
      best_transform = candidate;
      found = true;
    }
  }
  if (!found) fail("similarity alignment: every sample of three cameras is degenerate (cameras on one line?)");

  // Refit on the inliers while that gains inliers (or lowers their cost at equal count).
  std::vector<char> mask;
  score(best_transform, source, target, threshold2, &mask);
  for (int round = 0; round < 10; ++round) {
    std::vector<Eigen::Vector3d> inlier_source, inlier_target;
    for (int i = 0; i < n; ++i) {
      if (!mask[i]) continue;
      inlier_source.push_back(source[i]);
      inlier_target.push_back(target[i]);
    }
    Similarity3d refit;
    if (!umeyama_similarity(inlier_source, inlier_target, &refit)) break;
    std::vector<char> refit_mask;
    const Score refit_score = score(refit, source, target, threshold2, &refit_mask);
    if (!refit_score.better_than(best)) break;
    best = refit_score;
    best_transform = refit;
    mask = std::move(refit_mask);
  }
  result.transform = best_transform;
  result.inliers = std::move(mask);
  result.num_inliers = best.inliers;
  return result;
}

nlohmann::json ModelAlignment::to_json() const {
  nlohmann::json images_json = nlohmann::json::array();
  for (const AlignedImageError& image : images) {
    images_json.push_back({{"name", image.name},
                           {"position_error", image.position_error},
                           {"orientation_error_deg", image.orientation_error_deg},
                           {"inlier", image.inlier}});
  }
  return {{"transform", alignment.transform.to_json()},
          {"threshold", alignment.threshold},
          {"inliers", alignment.num_inliers},
          {"registered", images.size()},
          {"missing", missing},
          {"median_position_error", median_position_error},
          {"median_orientation_error_deg", median_orientation_error_deg},
          {"images", images_json}};
}

ModelAlignment align_model(const ColmapModel& model, const ColmapModel& reference,
                           const SimilarityAlignmentOptions& options) {
  std::map<std::string, const ColmapImage*> registered;
  for (const auto& [id, image] : model.images) registered[image.name] = &image;
  ModelAlignment result;
  std::vector<const ColmapImage*> model_images, reference_images;
  std::map<std::string, const ColmapImage*> reference_by_name;
  for (const auto& [id, image] : reference.images) reference_by_name[image.name] = &image;
  for (const auto& [name, image] : reference_by_name) {
    const auto it = registered.find(name);
    if (it == registered.end()) {
      result.missing.push_back(name);
      continue;
    }
    model_images.push_back(it->second);
    reference_images.push_back(image);
  }
  std::vector<Eigen::Vector3d> source, target;
  for (size_t i = 0; i < model_images.size(); ++i) {
    source.push_back(model_images[i]->cam_from_world.center());
    target.push_back(reference_images[i]->cam_from_world.center());
  }
  if (source.size() < 3) {
    fail("model alignment: only {} images of the model are in the reference (need 3; names must agree)",
         source.size());
  }
  result.alignment = align_points(source, target, options);
  std::vector<double> positions, orientations;
  for (size_t i = 0; i < model_images.size(); ++i) {
    const Rigid3d aligned = result.alignment.transform.transform_pose(model_images[i]->cam_from_world);
    AlignedImageError error;
    error.name = model_images[i]->name;
    error.position_error = center_distance(aligned, reference_images[i]->cam_from_world);
    error.orientation_error_deg = rotation_distance_deg(aligned, reference_images[i]->cam_from_world);
    error.inlier = result.alignment.inliers[i];
    positions.push_back(error.position_error);
    orientations.push_back(error.orientation_error_deg);
    result.images.push_back(std::move(error));
  }
  result.median_position_error = median(positions);
  result.median_orientation_error_deg = median(orientations);
  return result;
}

ColmapModel transform_model(const ColmapModel& model, const Similarity3d& transform) {
  ColmapModel moved = model;
  for (auto& [id, image] : moved.images) image.cam_from_world = transform.transform_pose(image.cam_from_world);
  for (auto& [id, point] : moved.points3D) point.xyz = transform * point.xyz;
  return moved;
}

}  // namespace obscura
