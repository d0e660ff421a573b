#include "obscura/sfm/similarity_alignment.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "obscura/estimators/lo_ransac.h"
#include "obscura/util/error.h"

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

// Minimal samples of three point pairs, MSAC-scored by aligned distance; the local
// optimisation is the closed-form least-squares fit on the inliers.
class SimilarityProblem {
 public:
  using Model = Similarity3d;
  struct Sample {
    int indices[3];
  };

  SimilarityProblem(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                    double threshold)
      : source_(source), target_(target), threshold2_(threshold * threshold) {}

  int sample_size() const { return 3; }
  int num_data() const { return static_cast<int>(source_.size()); }
  bool ordered_by_score() const { return false; }

  bool draw_sample(RansacSampler& sampler, Sample* sample) {
    sampler.draw(num_data(), 3, sample->indices);
    return true;
  }

  void generate(const Sample& sample, std::vector<Model>* models) const {
    std::vector<Eigen::Vector3d> source(3), target(3);
    for (int k = 0; k < 3; ++k) {
      source[k] = source_[sample.indices[k]];
      target[k] = target_[sample.indices[k]];
    }
    Similarity3d similarity;
    if (umeyama_similarity(source, target, &similarity)) models->push_back(similarity);
  }

  double squared_error(const Similarity3d& similarity, int i) const {
    return (target_[i] - similarity * source_[i]).squaredNorm();
  }

  RansacScore score(const Similarity3d& similarity, double bound) const {
    MsacScore score(threshold2_, bound);
    for (int i = 0; i < num_data(); ++i) {
      if (!score.add(squared_error(similarity, i))) break;
    }
    return score.result();
  }

  // The least-squares fit is closed-form, so there are no iterations to count.
  Similarity3d refine(const Similarity3d& similarity, int /*iterations*/) const {
    std::vector<Eigen::Vector3d> source, target;
    for (int i = 0; i < num_data(); ++i) {
      if (squared_error(similarity, i) >= threshold2_) continue;
      source.push_back(source_[i]);
      target.push_back(target_[i]);
    }
    Similarity3d refit;
    return umeyama_similarity(source, target, &refit) ? refit : similarity;
  }

 private:
  const std::vector<Eigen::Vector3d>& source_;
  const std::vector<Eigen::Vector3d>& target_;
  double threshold2_;
};

static_assert(RansacProblem<SimilarityProblem>);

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
  Eigen::Matrix3Xd from(3, n), to(3, n);
  for (size_t i = 0; i < n; ++i) {
    from.col(static_cast<Eigen::Index>(i)) = source[i];
    to.col(static_cast<Eigen::Index>(i)) = target[i];
  }
  // Collinear points leave the rotation about their line free.
  for (const Eigen::Matrix3Xd* points : {&from, &to}) {
    const Eigen::Matrix3Xd centred = points->colwise() - points->rowwise().mean();
    const Eigen::Vector3d spread = Eigen::JacobiSVD<Eigen::Matrix3Xd>(centred).singularValues();
    if (!(spread[1] > 1e-6 * spread[0])) return false;
  }
  const Eigen::Matrix4d transform = Eigen::umeyama(from, to, /*with_scaling=*/true);
  const Eigen::Matrix3d scaled_rotation = transform.topLeftCorner<3, 3>();
  const double scale = std::cbrt(scaled_rotation.determinant());
  if (!transform.allFinite() || !(scale > 0)) return false;
  similarity->scale = scale;
  similarity->rotation = Eigen::Quaterniond(Eigen::Matrix3d(scaled_rotation / scale)).normalized();
  similarity->translation = transform.topRightCorner<3, 1>();
  return true;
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

  RansacOptions ransac;
  ransac.max_error = result.threshold;
  ransac.max_iterations = options.iterations;
  ransac.min_iterations = std::min(ransac.min_iterations, options.iterations);
  ransac.seed = options.seed;
  ransac.use_prosac = false;
  SimilarityProblem problem(source, target, result.threshold);
  const RansacResult<Similarity3d> fit = run_lo_ransac(problem, ransac);
  if (!fit.success) fail("similarity alignment: every sample of three cameras is degenerate (cameras on one line?)");
  result.transform = fit.model;
  result.inliers.assign(source.size(), 0);
  for (int i = 0; i < n; ++i) {
    result.inliers[i] = problem.squared_error(fit.model, i) < threshold2;
    result.num_inliers += result.inliers[i];
  }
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
