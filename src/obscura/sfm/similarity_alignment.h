#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "obscura/geometry/rigid3d.h"
#include "obscura/io/colmap_model.h"

namespace obscura {

// x' = scale · R x + t: maps points of one reconstruction's frame into another's
// (an SfM model has an arbitrary frame and scale).
struct Similarity3d {
  double scale = 1;
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return scale * (rotation * x) + translation; }
  // A world-to-camera pose of the source frame, expressed in the target frame (same
  // camera, so its orientation turns by Rᵀ and its centre maps through the transform).
  Rigid3d transform_pose(const Rigid3d& cam_from_world) const;
  nlohmann::json to_json() const;
};

// The least-squares similarity taking `source` onto `target` (Umeyama, PAMI 1991;
// Eigen::umeyama):
// minimises Σ |target_i - (s R source_i + t)|². Needs three points not on one line;
// returns false for degenerate input.
bool umeyama_similarity(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
                        Similarity3d* similarity);

struct SimilarityAlignmentOptions {
  // A pair is an inlier when its aligned distance is below this, in target units; 0
  // chooses it from the data: `relative_threshold` times the median distance of the
  // target points from their centroid, so the default carries over to any scene scale.
  double max_error = 0;
  double relative_threshold = 0.05;
  int iterations = 2000;  // at most this many RANSAC samples of three pairs
  uint64_t seed = 0;
  void check() const;
};

struct SimilarityAlignment {
  Similarity3d transform;
  std::vector<char> inliers;  // per pair
  int num_inliers = 0;
  double threshold = 0;       // the inlier threshold used, target units
};

// Robust similarity on point pairs: LO-RANSAC (estimators/lo_ransac.h) over minimal
// samples of three pairs, MSAC-scored, locally optimised by Umeyama on the inliers. Throws with a reason for fewer than three pairs
// or when no sample is non-degenerate.
SimilarityAlignment align_points(const std::vector<Eigen::Vector3d>& source,
                                 const std::vector<Eigen::Vector3d>& target, const SimilarityAlignmentOptions& options);

// Per image of `model` that `reference` also holds (matched by name): its error after
// alignment.
struct AlignedImageError {
  std::string name;
  double position_error = 0;       // camera-centre distance, reference units
  double orientation_error_deg = 0;
  bool inlier = false;             // used by the final fit
};

struct ModelAlignment {
  SimilarityAlignment alignment;
  std::vector<AlignedImageError> images;  // sorted by name
  std::vector<std::string> missing;       // in `reference` but not registered in `model`
  double median_position_error = 0, median_orientation_error_deg = 0;

  nlohmann::json to_json() const;
};

// Aligns the camera centres of `model` (an SfM reconstruction) to those of the images of
// the same names in `reference` (ground truth).
ModelAlignment align_model(const ColmapModel& model, const ColmapModel& reference,
                           const SimilarityAlignmentOptions& options);

// `model` with every pose (and 3D point) moved into the reference frame.
ColmapModel transform_model(const ColmapModel& model, const Similarity3d& transform);

}  // namespace obscura
