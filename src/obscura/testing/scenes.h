#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace obscura::testing {

// A COLMAP text model holding only `names` of the shared model at `model_dir`, written to
// `out_dir` (tests run on small subsets of the real scenes to stay fast).
void write_model_subset(const std::filesystem::path& model_dir, const std::vector<std::string>& names,
                        const std::filesystem::path& out_dir);

// fountain-P11's folder under the shared data (empty when absent).
std::filesystem::path fountain_dir();

// darknet's sample person (Debian package darknet), scaled 2x, pasted into the Lund street
// photo scaled to 4000x3000: a face of about 46 px (7 px at YuNet's 640 input over the
// whole image). Empty image when the photo or the shared data are absent.
struct SmallFaceScene {
  cv::Mat image;
  cv::Rect2f face;
};
SmallFaceScene small_face_scene();

}  // namespace obscura::testing
