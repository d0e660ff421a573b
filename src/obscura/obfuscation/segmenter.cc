#include "obscura/obfuscation/segmenter.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <unordered_map>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "obscura/obfuscation/connected_segments.h"
#include "obscura/obfuscation/label_rendering.h"
#include "obscura/obfuscation/watershed.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

// A Sobel derivative of a Gaussian-smoothed step of height h peaks near h / 2.5 per
// pixel (sigma ~1 px); this turns mean boundary gradients back into step heights so that
// they are comparable with colour differences.
constexpr double kGradientToStep = 2.5;

// One seed per grid cell, at the cell's lowest gradient, flooded.
cv::Mat watershed_superpixels(const cv::Mat& gradient, int spacing, int* count) {
  const int rows = gradient.rows;
  const int cols = gradient.cols;
  const std::vector<uint16_t> level = flooding_levels(gradient);
  cv::Mat labels(rows, cols, CV_32S, cv::Scalar(-1));
  int* label = labels.ptr<int>();
  std::vector<int> seeds;
  int next_label = 0;
  for (int y0 = 0; y0 < rows; y0 += spacing) {
    for (int x0 = 0; x0 < cols; x0 += spacing) {
      int best = -1;
      for (int y = y0; y < std::min(rows, y0 + spacing); ++y) {
        for (int x = x0; x < std::min(cols, x0 + spacing); ++x) {
          const int i = y * cols + x;
          if (best < 0 || level[i] < level[best]) best = i;
        }
      }
      label[best] = next_label++;
      seeds.push_back(best);
    }
  }
  flood(level, seeds, SeedStart::at_own_level, labels);
  *count = next_label;
  return labels;
}

// Labels scaled up from the working resolution have their borders on the working grid
// (steps of 1 / scale input pixels) and only as precise as that grid. Borders are
// localisation features, so they are placed again on the input's own gradient: every
// pixel within `band` of a label change is released and re-flooded from the rest, and
// the floods meet on the input-resolution gradient ridge nearest the coarse border.
// A segment narrower than the band keeps its innermost pixels as seeds, and seeds all
// start at once, so that it is not lost to the floods around it.
void place_borders_at_input_resolution(const cv::Mat& bgr, double smoothing, int band, cv::Mat& labels) {
  const int rows = labels.rows;
  const int cols = labels.cols;
  // Both pixels of every label change are 0, the rest 255.
  const cv::Mat interior = render_borders(labels, 2);
  cv::Mat distance;
  cv::distanceTransform(interior, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  double largest_label = 0;
  cv::minMaxLoc(labels, nullptr, &largest_label);
  std::vector<float> deepest(static_cast<size_t>(largest_label) + 1, 0.0f);
  for (int y = 0; y < rows; ++y) {
    const int* l = labels.ptr<int>(y);
    const float* d = distance.ptr<float>(y);
    for (int x = 0; x < cols; ++x) deepest[l[x]] = std::max(deepest[l[x]], d[x]);
  }
  for (int y = 0; y < rows; ++y) {
    int* l = labels.ptr<int>(y);
    const float* d = distance.ptr<float>(y);
    for (int x = 0; x < cols; ++x) {
      if (d[x] <= band && d[x] < deepest[l[x]]) l[x] = -1;
    }
  }
  // Only seeds beside a released pixel can claim anything.
  std::vector<int> seeds;
  const int* label = labels.ptr<int>();
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const int i = y * cols + x;
      const bool frontier = (x > 0 && label[i - 1] < 0) || (x + 1 < cols && label[i + 1] < 0) ||
                            (y > 0 && label[i - cols] < 0) || (y + 1 < rows && label[i + cols] < 0);
      if (label[i] >= 0 && frontier) seeds.push_back(i);
    }
  }
  flood(flooding_levels_by_strips(bgr, smoothing), seeds, SeedStart::at_once, labels);
}

struct Region {
  double area = 0;
  double sum[3] = {0, 0, 0};
  int parent = -1;  // merged into; -1 while alive
  std::vector<int> edges;
  double mean(int c) const { return sum[c] / area; }
};

struct Edge {
  int a = 0, b = 0;
  double strength_sum = 0;  // gradient summed over the boundary's pixel pairs
  double length = 0;        // pixel pairs on the boundary
  int version = 0;
  bool alive = true;
};

class RegionGraph {
 public:
  RegionGraph(const cv::Mat& superpixels, int count, const LabImage& image, double colour_weight)
      : regions_(count), colour_weight_(colour_weight) {
    const int rows = superpixels.rows;
    const int cols = superpixels.cols;
    for (int y = 0; y < rows; ++y) {
      const int* l = superpixels.ptr<int>(y);
      const float* lab = image.lab.ptr<float>(y);
      for (int x = 0; x < cols; ++x) {
        Region& region = regions_[l[x]];
        region.area += 1;
        for (int c = 0; c < 3; ++c) region.sum[c] += lab[3 * x + c];
      }
    }
    std::unordered_map<uint64_t, int> index;
    index.reserve(static_cast<size_t>(count) * 4);
    auto add = [&](int a, int b, float strength) {
      if (a > b) std::swap(a, b);
      const uint64_t key = (static_cast<uint64_t>(a) << 32) | static_cast<uint32_t>(b);
      auto [it, inserted] = index.try_emplace(key, static_cast<int>(edges_.size()));
      if (inserted) {
        edges_.push_back({a, b, 0, 0, 0, true});
        regions_[a].edges.push_back(it->second);
        regions_[b].edges.push_back(it->second);
      }
      Edge& edge = edges_[it->second];
      edge.strength_sum += strength;
      edge.length += 1;
    };
    for (int y = 0; y < rows; ++y) {
      const int* l = superpixels.ptr<int>(y);
      const int* below = y + 1 < rows ? superpixels.ptr<int>(y + 1) : nullptr;
      const float* g = image.gradient.ptr<float>(y);
      const float* g_below = below ? image.gradient.ptr<float>(y + 1) : nullptr;
      for (int x = 0; x < cols; ++x) {
        if (x + 1 < cols && l[x + 1] != l[x]) add(l[x], l[x + 1], 0.5f * (g[x] + g[x + 1]));
        if (below && below[x] != l[x]) add(l[x], below[x], 0.5f * (g[x] + g_below[x]));
      }
    }
    for (int e = 0; e < static_cast<int>(edges_.size()); ++e) push(e);
  }

  // Merges the cheapest boundaries while they cost less than `threshold`.
  void merge_below(double threshold) {
    while (!heap_.empty()) {
      const auto [cost, e, version] = heap_.top();
      if (cost >= threshold) break;
      heap_.pop();
      if (!edges_[e].alive || edges_[e].version != version) continue;
      merge(edges_[e].a, edges_[e].b);
    }
  }

  // Joins every region smaller than `min_area` to the neighbour it is cheapest to merge
  // with, smallest regions first.
  void absorb_small(double min_area) {
    std::vector<int> small;
    for (int r = 0; r < static_cast<int>(regions_.size()); ++r) {
      if (regions_[r].parent < 0 && regions_[r].area < min_area) small.push_back(r);
    }
    std::sort(small.begin(), small.end(), [&](int a, int b) {
      return regions_[a].area != regions_[b].area ? regions_[a].area < regions_[b].area : a < b;
    });
    for (const int r : small) {
      if (regions_[r].parent >= 0 || regions_[r].area >= min_area) continue;
      int best = -1;
      double best_cost = 0;
      for (const int e : regions_[r].edges) {
        if (!edges_[e].alive) continue;
        const double c = cost(edges_[e]);
        if (best < 0 || c < best_cost || (c == best_cost && e < best)) {
          best = e;
          best_cost = c;
        }
      }
      if (best >= 0) merge(edges_[best].a, edges_[best].b);
    }
  }

  int root(int r) const {
    while (regions_[r].parent >= 0) r = regions_[r].parent;
    return r;
  }

 private:
  double cost(const Edge& edge) const {
    const Region& a = regions_[edge.a];
    const Region& b = regions_[edge.b];
    double colour = 0;
    for (int c = 0; c < 3; ++c) colour += (a.mean(c) - b.mean(c)) * (a.mean(c) - b.mean(c));
    const double contrast = kGradientToStep * edge.strength_sum / edge.length;
    return (1.0 - colour_weight_) * contrast + colour_weight_ * std::sqrt(colour);
  }

  void push(int e) { heap_.push({cost(edges_[e]), e, edges_[e].version}); }

  void merge(int a, int b) {
    // Keep the region with more edges, so the adjacency lists moved are the short ones.
    if (regions_[a].edges.size() < regions_[b].edges.size()) std::swap(a, b);
    Region& keep = regions_[a];
    Region& gone = regions_[b];
    keep.area += gone.area;
    for (int c = 0; c < 3; ++c) keep.sum[c] += gone.sum[c];
    gone.parent = a;
    // Neighbours of `keep`, by region, to find boundaries the two now share.
    if (stamp_.size() < regions_.size()) stamp_.assign(regions_.size(), -1);
    for (const int e : keep.edges) {
      const Edge& edge = edges_[e];
      if (!edge.alive) continue;
      stamp_[edge.a == a ? edge.b : edge.a] = e;
    }
    for (const int e : gone.edges) {
      Edge& edge = edges_[e];
      if (!edge.alive) continue;
      const int other = edge.a == b ? edge.b : edge.a;
      if (other == a) {
        edge.alive = false;
        continue;
      }
      const int shared = stamp_[other];
      if (shared >= 0) {
        // Both touched `other`: one boundary now, with the pixel pairs of both.
        edges_[shared].strength_sum += edge.strength_sum;
        edges_[shared].length += edge.length;
        edge.alive = false;
      } else {
        if (edge.a == b) edge.a = a; else edge.b = a;
        if (edge.a > edge.b) std::swap(edge.a, edge.b);
        keep.edges.push_back(e);
        stamp_[other] = e;
      }
    }
    gone.edges.clear();
    // Drop dead boundaries and re-price the rest: the merged region's mean changed.
    std::vector<int> live;
    live.reserve(keep.edges.size());
    for (const int e : keep.edges) {
      Edge& edge = edges_[e];
      if (!edge.alive) continue;
      stamp_[edge.a == a ? edge.b : edge.a] = -1;
      live.push_back(e);
      ++edge.version;
      push(e);
    }
    keep.edges.swap(live);
    for (const int e : keep.edges) {
      Region& other = regions_[edges_[e].a == a ? edges_[e].b : edges_[e].a];
      // The neighbour's list may still name dead edges; prune it now and then.
      if (other.edges.size() > 64) {
        std::erase_if(other.edges, [&](int k) { return !edges_[k].alive; });
      }
    }
  }

  struct HeapItem {
    double cost;
    int edge;
    int version;
    bool operator>(const HeapItem& other) const {
      return cost != other.cost ? cost > other.cost : edge > other.edge;
    }
  };

  std::vector<Region> regions_;
  std::vector<Edge> edges_;
  std::vector<int> stamp_;
  std::priority_queue<HeapItem, std::vector<HeapItem>, std::greater<HeapItem>> heap_;
  double colour_weight_;
};

}  // namespace

Granularity parse_granularity(std::string_view name) {
  if (name == "coarse") return Granularity::coarse;
  if (name == "fine") return Granularity::fine;
  fail("granularity '{}': expected coarse or fine", name);
}

std::string_view granularity_name(Granularity granularity) {
  return granularity == Granularity::coarse ? "coarse" : "fine";
}

void SegmenterOptions::check() const {
  if (working_size < 64 || working_size > 8192) fail("segmenter: working_size {} must be 64..8192", working_size);
  if (!(smoothing >= 0 && smoothing <= 10)) fail("segmenter: smoothing {} must be 0..10", smoothing);
  if (seed_spacing < 2 || seed_spacing > 64) fail("segmenter: seed_spacing {} must be 2..64", seed_spacing);
  if (!(merge_threshold >= 0)) fail("segmenter: merge_threshold {} must be >= 0", merge_threshold);
  if (!(colour_weight >= 0 && colour_weight <= 1)) fail("segmenter: colour_weight {} must be 0..1", colour_weight);
  if (!(min_area >= 0 && min_area < 0.5)) fail("segmenter: min_area {} must be 0..0.5", min_area);
}

SegmenterOptions SegmenterOptions::preset(Granularity granularity) {
  SegmenterOptions options;
  if (granularity == Granularity::coarse) {
    options.merge_threshold = 16.0;
    options.min_area = 0.002;
  }
  return options;
}

cv::Mat segment_image(const cv::Mat& image, const SegmenterOptions& options) {
  options.check();
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 3 && image.channels() != 1)) {
    fail("segmenter: expected an 8-bit grey or BGR image");
  }
  cv::Mat bgr = image;
  if (image.channels() == 1) cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  const double scale = static_cast<double>(options.working_size) / std::max(bgr.cols, bgr.rows);
  const cv::Size working(std::max(1, static_cast<int>(std::lround(bgr.cols * scale))),
                         std::max(1, static_cast<int>(std::lround(bgr.rows * scale))));
  cv::Mat small;
  cv::resize(bgr, small, working, 0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);

  const LabImage lab = lab_and_gradient(small, options.smoothing);
  int count = 0;
  const cv::Mat superpixels = watershed_superpixels(lab.gradient, options.seed_spacing, &count);
  RegionGraph graph(superpixels, count, lab, options.colour_weight);
  graph.merge_below(options.merge_threshold);
  graph.absorb_small(options.min_area * working.area());

  cv::Mat merged(superpixels.size(), CV_32S);
  std::vector<int> root(count);
  for (int r = 0; r < count; ++r) root[r] = graph.root(r);
  for (int y = 0; y < merged.rows; ++y) {
    const int* in = superpixels.ptr<int>(y);
    int* out = merged.ptr<int>(y);
    for (int x = 0; x < merged.cols; ++x) out[x] = root[in[x]];
  }
  cv::Mat full;
  cv::resize(merged, full, bgr.size(), 0, 0, cv::INTER_NEAREST_EXACT);
  if (options.input_resolution_borders && scale < 1) {
    // On the working grid a border lies within half a working pixel of the edge.
    const int band = static_cast<int>(std::ceil(0.5 / scale));
    place_borders_at_input_resolution(bgr, options.smoothing, band, full);
  }
  return relabel_connected(full);
}

}  // namespace obscura
