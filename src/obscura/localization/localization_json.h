#pragma once

#include <nlohmann/json.hpp>

#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/localization_result.h"
#include "obscura/localization/localize_options.h"

namespace obscura {

// The JSON the CLI, the service and evaluation reports write; the library structs stay
// typed.

// {"qvec": [w, x, y, z], "tvec": [x, y, z]}
nlohmann::json pose_to_json(const Rigid3d& pose);

// Flat keys, as reports and /v1/info have always shown them ("top_k", "rerank",
// "e5p1_min_tracks", ...).
nlohmann::json localize_options_to_json(const LocalizeOptions& options);

// {"localized", "reason" | "pose", "inliers", "references": [...], "timings_ms"
//  [, "ransac": {"iterations", "inlier_ratio"}, "points3D", "refinement", "tracks_agreeing", "tracks_placing", "guided_tracks", "fallback", "joint_refinement": {"points", "matches"}]}
// A localized pose with an uncertainty has "uncertainty": {"position_sigma" (map units),
// "orientation_sigma_deg", "least_determined_direction" (map frame), "pixel_sigma",
// "points", "covariance" (6x6 rows over (ω, c): the rotation perturbed as
// R <- exp([ω]×) R in radians, the camera centre c in map units)}.
nlohmann::json localization_result_to_json(const LocalizationResult& result);

}  // namespace obscura
