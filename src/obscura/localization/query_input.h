#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "obscura/geometry/camera.h"

namespace obscura {

struct QueryInput {
  std::string name;
  cv::Mat image;                  // the original photo, or with already_obfuscated the obfuscated image
  bool already_obfuscated = false;
  Camera camera;
  // The query's global descriptor computed by the client (on its original photo);
  // without it the localizer computes one when it can.
  std::optional<Eigen::VectorXf> global_descriptor;
  std::string exclude_reference;  // left out of retrieval (leave-one-out evaluation)
  uint64_t seed = 0;              // for obfuscations with random colours
};

}  // namespace obscura
