#include "obscura/features/xfeat_extractor.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <vector>

#include <fmt/format.h>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "obscura/features/binary_rendering.h"
#include "obscura/features/image_resizing.h"
#include "obscura/features/keypoint_selection.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/resources.h"

namespace obscura {
namespace {

constexpr int kSize = XFeatExtractor::kInputSize;
constexpr int kCell = 8;                  // heatmap cells are 8×8 input pixels
constexpr int kGrid = kSize / kCell;      // 80×80 output maps
constexpr int kDescriptorDim = 64;
constexpr const char* kDescriptorOutput = "output";   // 1×64×80×80
constexpr const char* kLogitsOutput = "1266";        // 1×65×80×80
constexpr const char* kReliabilityOutput = "266";    // 1×1×80×80

// A network input: where it sits in the working image and which part of it it owns
// (neighbouring tiles overlap; each keypoint belongs to exactly one tile).
struct Tile {
  int x0 = 0, y0 = 0;
  int own_x0 = 0, own_x1 = 0, own_y0 = 0, own_y1 = 0;
};

// Start positions of inputs covering [0, length) with at least `overlap` pixels shared,
// spread evenly, and the owned interval of each (split in the middle of the overlaps).
std::vector<std::pair<int, std::pair<int, int>>> cover_axis(int length, int overlap) {
  std::vector<std::pair<int, std::pair<int, int>>> result;
  if (length <= kSize) {
    result.push_back({0, {0, length}});
    return result;
  }
  const int count = static_cast<int>(std::ceil(static_cast<double>(length - overlap) /
                                               (kSize - overlap)));
  std::vector<int> starts(count);
  for (int i = 0; i < count; ++i) {
    starts[i] = static_cast<int>(std::lround(static_cast<double>(i) * (length - kSize) /
                                             std::max(1, count - 1)));
  }
  for (int i = 0; i < count; ++i) {
    const int lo = i == 0 ? 0 : (starts[i - 1] + kSize + starts[i]) / 2;
    const int hi = i == count - 1 ? length : (starts[i] + kSize + starts[i + 1]) / 2;
    result.push_back({starts[i], {lo, hi}});
  }
  return result;
}

// Bilinear sample of a C×H×W map at map coordinates (u, v) (cell centres at integers),
// zero outside the map as in grid_sample's default padding.
void sample_bilinear(const float* map, int channels, float u, float v, float* out) {
  const int u0 = static_cast<int>(std::floor(u));
  const int v0 = static_cast<int>(std::floor(v));
  const float du = u - u0;
  const float dv = v - v0;
  std::fill(out, out + channels, 0.0f);
  for (int dy = 0; dy < 2; ++dy) {
    const int y = v0 + dy;
    if (y < 0 || y >= kGrid) continue;
    const float wy = dy ? dv : 1 - dv;
    for (int dx = 0; dx < 2; ++dx) {
      const int x = u0 + dx;
      if (x < 0 || x >= kGrid) continue;
      const float w = wy * (dx ? du : 1 - du);
      const size_t offset = static_cast<size_t>(y) * kGrid + x;
      for (int c = 0; c < channels; ++c) out[c] += w * map[c * kGrid * kGrid + offset];
    }
  }
}

// XFeat samples its maps at grid_sample coordinates normalised by (input size − 1)
// with align_corners=False; this is the same map coordinate for input pixel x.
float map_coordinate(int pixel) {
  return static_cast<float>(pixel) * kGrid / (kSize - 1) - 0.5f;
}

struct Candidate {
  int tile;
  int x, y;  // pixel in the tile's input
  float score;
};

}  // namespace

// cv::dnn::Net is not safe to use from several threads at once: each call borrows a net
// of its own, created from the model bytes on first need and kept for reuse.
class XFeatExtractor::NetPool {
 public:
  explicit NetPool(std::string model) : model_(std::move(model)) {
    release(create());  // fail early on a model OpenCV cannot load
  }

  cv::dnn::Net acquire() {
    {
      std::lock_guard lock(mutex_);
      if (!idle_.empty()) {
        cv::dnn::Net net = idle_.back();
        idle_.pop_back();
        return net;
      }
    }
    return create();
  }

  void release(cv::dnn::Net net) {
    std::lock_guard lock(mutex_);
    idle_.push_back(std::move(net));
  }

 private:
  cv::dnn::Net create() const {
    try {
      cv::dnn::Net net = cv::dnn::readNetFromONNX(model_.data(), model_.size());
      net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
      net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
      return net;
    } catch (const cv::Exception& e) {
      fail("{}: OpenCV cannot load the model: {}", kModelFile, e.what());
    }
  }

  std::string model_;
  std::mutex mutex_;
  std::vector<cv::dnn::Net> idle_;
};

XFeatOptions XFeatOptions::from_params(const Params& params) {
  XFeatOptions options;
  options.common = ExtractionOptions::from_params(params, options.common);
  options.mode = params.get_choice("mode", options.mode, {"tile", "resize"});
  options.detection_threshold = params.get_double("threshold", options.detection_threshold);
  options.nms_size = params.get_int("nms_size", options.nms_size);
  options.tile_overlap = params.get_int("tile_overlap", options.tile_overlap);
  options.check();
  return options;
}

void XFeatOptions::check() const {
  common.check();
  if (mode != "tile" && mode != "resize") fail("mode must be tile or resize, got '{}'", mode);
  if (!(detection_threshold >= 0 && detection_threshold < 1)) {
    fail("threshold must be in [0, 1), got {}", detection_threshold);
  }
  if (nms_size < 1 || nms_size > 31 || nms_size % 2 == 0) {
    fail("nms_size must be odd and in 1..31, got {}", nms_size);
  }
  if (tile_overlap < 2 * nms_size || tile_overlap > kSize / 2) {
    fail("tile_overlap must be in {}..{} (at least twice nms_size), got {}", 2 * nms_size,
         kSize / 2, tile_overlap);
  }
}

XFeatExtractor::XFeatExtractor(const std::filesystem::path& models_dir, XFeatOptions options)
    : options_(std::move(options)) {
  options_.check();
  nets_ = std::make_unique<NetPool>(read_file(locate_model(kModelFile, models_dir)));
}

XFeatExtractor::~XFeatExtractor() = default;

std::string XFeatExtractor::signature() const {
  return fmt::format("xfeat:{},mode={},nms_size={},threshold={},tile_overlap={}",
                     options_.common.to_string(), options_.mode, options_.nms_size,
                     options_.detection_threshold, options_.tile_overlap);
}

Features XFeatExtractor::extract(const cv::Mat& image) const {
  const cv::Mat gray = render_for_extraction(to_gray_8u(image, "xfeat"), options_.common.rendering);

  // The working image: scaled to fit one input, or to max_size for tiling.
  ResizedImage working;
  if (options_.mode == "resize") {
    working.original_size = gray.size();
    const double scale = static_cast<double>(kSize) / std::max(gray.cols, gray.rows);
    const cv::Size size(std::clamp(static_cast<int>(std::lround(gray.cols * scale)), 1, kSize),
                        std::clamp(static_cast<int>(std::lround(gray.rows * scale)), 1, kSize));
    cv::resize(gray, working.image, size, 0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    working.factor_x = static_cast<double>(gray.cols) / size.width;
    working.factor_y = static_cast<double>(gray.rows) / size.height;
  } else {
    working = resize_to_max_size(gray, options_.common.max_size);
  }
  const int width = working.image.cols;
  const int height = working.image.rows;

  // Inputs smaller than the network's are mirrored out to its size; keypoints in the
  // mirrored part are never owned by a tile, so they are dropped.
  cv::Mat padded = working.image;
  if (width < kSize || height < kSize) {
    cv::copyMakeBorder(working.image, padded, 0, std::max(0, kSize - height), 0,
                       std::max(0, kSize - width), cv::BORDER_REFLECT_101);
  }

  std::vector<Tile> tiles;
  for (const auto& [y0, own_y] : cover_axis(height, options_.tile_overlap)) {
    for (const auto& [x0, own_x] : cover_axis(width, options_.tile_overlap)) {
      tiles.push_back({x0, y0, own_x.first, own_x.second, own_y.first, own_y.second});
    }
  }

  const cv::Mat kernel = cv::Mat::ones(options_.nms_size, options_.nms_size, CV_8U);
  std::vector<cv::Mat> descriptor_maps(tiles.size());
  std::vector<Candidate> candidates;
  cv::dnn::Net net = nets_->acquire();
  try {
    for (size_t t = 0; t < tiles.size(); ++t) {
      const Tile& tile = tiles[t];
      cv::Mat input;
      cv::cvtColor(padded(cv::Rect(tile.x0, tile.y0, kSize, kSize)), input, cv::COLOR_GRAY2BGR);
      // The network averages the channels and normalises each input itself.
      net.setInput(cv::dnn::blobFromImage(input, 1.0 / 255.0));
      std::vector<cv::Mat> outputs;
      net.forward(outputs, std::vector<cv::String>{kDescriptorOutput, kLogitsOutput,
                                                   kReliabilityOutput});
      const cv::Mat& descriptors = outputs[0];
      const cv::Mat& logits = outputs[1];
      const cv::Mat& reliability = outputs[2];
      if (descriptors.total() != static_cast<size_t>(kDescriptorDim) * kGrid * kGrid ||
          logits.total() != static_cast<size_t>(65) * kGrid * kGrid ||
          reliability.total() != static_cast<size_t>(kGrid) * kGrid) {
        fail("{}: unexpected output sizes (is it the 640×640 XFeat export?)", kModelFile);
      }

      // Softmax over the 65 channels of each cell; channel r*8+c is the pixel at row r,
      // column c of the cell, channel 64 the "no keypoint" dustbin.
      cv::Mat heatmap(kSize, kSize, CV_32F);
      const float* logit = logits.ptr<float>();
      constexpr size_t plane = static_cast<size_t>(kGrid) * kGrid;
      for (int gy = 0; gy < kGrid; ++gy) {
        for (int gx = 0; gx < kGrid; ++gx) {
          const size_t offset = static_cast<size_t>(gy) * kGrid + gx;
          float largest = -INFINITY;
          for (int c = 0; c < 65; ++c) largest = std::max(largest, logit[c * plane + offset]);
          float values[65];
          float sum = 0;
          for (int c = 0; c < 65; ++c) {
            values[c] = std::exp(logit[c * plane + offset] - largest);
            sum += values[c];
          }
          for (int c = 0; c < 64; ++c) {
            heatmap.at<float>(gy * kCell + c / kCell, gx * kCell + c % kCell) = values[c] / sum;
          }
        }
      }

      cv::Mat local_max;
      cv::dilate(heatmap, local_max, kernel);
      const float* reliability_map = reliability.ptr<float>();
      const int x_lo = tile.own_x0 - tile.x0, x_hi = tile.own_x1 - tile.x0;
      const int y_lo = tile.own_y0 - tile.y0, y_hi = tile.own_y1 - tile.y0;
      for (int y = y_lo; y < y_hi; ++y) {
        const float* heat = heatmap.ptr<float>(y);
        const float* peak = local_max.ptr<float>(y);
        for (int x = x_lo; x < x_hi; ++x) {
          if (heat[x] <= options_.detection_threshold || heat[x] != peak[x]) continue;
          float reliable = 0;
          sample_bilinear(reliability_map, 1, map_coordinate(x), map_coordinate(y), &reliable);
          const float score = heat[x] * reliable;
          if (score > 0) candidates.push_back({static_cast<int>(t), x, y, score});
        }
      }

      // Unit-length descriptor per cell before interpolation, as XFeat does.
      cv::Mat normalized(kDescriptorDim, kGrid * kGrid, CV_32F);
      const float* raw = descriptors.ptr<float>();
      for (size_t i = 0; i < plane; ++i) {
        double norm = 0;
        for (int c = 0; c < kDescriptorDim; ++c) norm += raw[c * plane + i] * raw[c * plane + i];
        const float inv = static_cast<float>(1.0 / std::max(std::sqrt(norm), 1e-12));
        for (int c = 0; c < kDescriptorDim; ++c) {
          normalized.ptr<float>(c)[i] = raw[c * plane + i] * inv;
        }
      }
      descriptor_maps[t] = normalized;
    }
  } catch (const cv::Exception& e) {
    nets_->release(net);
    fail("{}: inference failed: {}", kModelFile, e.what());
  } catch (...) {
    nets_->release(net);
    throw;
  }
  nets_->release(net);

  Features features;
  features.extractor = name();
  features.image_size = image.size();
  features.keypoints.reserve(candidates.size());
  for (const Candidate& c : candidates) {
    Keypoint kp;
    kp.x = static_cast<float>(tiles[c.tile].x0 + c.x) + 0.5f;
    kp.y = static_cast<float>(tiles[c.tile].y0 + c.y) + 0.5f;
    kp.scale = kCell;
    kp.score = c.score;
    features.keypoints.push_back(kp);
  }
  const std::vector<int> selected =
      select_keypoints(features.keypoints, options_.common.max_keypoints,
                       options_.common.even_distribution, options_.common.distribution_cells,
                       working.image.size());

  std::vector<Keypoint> keypoints;
  keypoints.reserve(selected.size());
  features.descriptors.create(static_cast<int>(selected.size()), kDescriptorDim, CV_32F);
  for (size_t i = 0; i < selected.size(); ++i) {
    const Candidate& c = candidates[selected[i]];
    keypoints.push_back(features.keypoints[selected[i]]);
    float* row = features.descriptors.ptr<float>(static_cast<int>(i));
    sample_bilinear(descriptor_maps[c.tile].ptr<float>(), kDescriptorDim, map_coordinate(c.x),
                    map_coordinate(c.y), row);
    double norm = 0;
    for (int d = 0; d < kDescriptorDim; ++d) norm += row[d] * row[d];
    const float inv = static_cast<float>(1.0 / std::max(std::sqrt(norm), 1e-12));
    for (int d = 0; d < kDescriptorDim; ++d) row[d] *= inv;
  }
  features.keypoints = std::move(keypoints);
  working.to_original(features.keypoints);
  return features;
}

}  // namespace obscura
