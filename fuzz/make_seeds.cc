// Writes the fuzz targets' seed inputs from the real data (../shared/data): small, valid
// instances of every format the targets read, so fuzzing starts past the magic numbers.
// Usage: obscura_fuzz_seeds DATA_DIR OUT_DIR (scripts/fuzz.sh runs it).

#include <cstdio>
#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "fuzz_input.h"
#include "obscura/io/colmap_model.h"
#include "obscura/features/hloc_h5.h"
#include "obscura/io/image_codec.h"
#include "obscura/io/label_map_codec.h"
#include "obscura/map/map_database.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace fs = std::filesystem;
using namespace obscura;

namespace {

void write_seed(const fs::path& out, const std::string& target, const std::string& name, const std::string& bytes) {
  fs::create_directories(out / target);
  write_file_atomic(out / target / name, bytes);
}

std::string joined(const std::vector<std::string>& fields) {
  std::string all;
  for (size_t i = 0; i < fields.size(); ++i) all += (i ? std::string(fuzz::kSeparator) : "") + fields[i];
  return all;
}

// A model cut to its first `images` images and their observations (for small seeds).
ColmapModel small_model(const ColmapModel& model, size_t images, size_t points_per_image) {
  ColmapModel small;
  for (const auto& [id, image] : model.images) {
    if (small.images.size() == images) break;
    ColmapImage copy = image;
    if (copy.points2D.size() > points_per_image) copy.points2D.resize(points_per_image);
    for (ColmapPoint2D& point : copy.points2D) point.point3D_id = -1;
    small.cameras[copy.camera_id] = model.camera_of(image);
    small.images[id] = copy;
  }
  return small;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s DATA_DIR OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path data = argv[1], out = argv[2];
  try {
    const fs::path fountain = data / "strecha/fountain-P11";
    cv::Mat photo = read_image(fountain / "images/0005.jpg");
    cv::resize(photo, photo, cv::Size(48, 32), 0, 0, cv::INTER_AREA);
    cv::Mat grey, edges;
    cv::cvtColor(photo, grey, cv::COLOR_BGR2GRAY);
    cv::Canny(grey, edges, 50, 150);
    const cv::Mat lines = 255 - edges;
    const std::vector<std::pair<std::string, std::string>> images = {
        {"photo.jpg", encode_image(photo, ImageFormat::jpg)},
        {"photo.png", encode_image(photo, ImageFormat::png)},
        {"grey.png", encode_image(grey, ImageFormat::png)},
        {"edges.png", encode_image(lines, ImageFormat::bilevel_png)},
        {"edges.pbm.zst", encode_image(lines, ImageFormat::pbm_zst)}};
    for (const auto& [name, bytes] : images) {
      write_seed(out, "image_decode", name, bytes);
      write_seed(out, "privacy_guard", name, bytes);
    }

    cv::Mat labels;
    grey.convertTo(labels, CV_32S, 1.0 / 48);  // a few segments following the photo
    write_seed(out, "label_map", "labels.bin", encode_label_map(labels));

    const ColmapModel model = small_model(read_colmap_model(fountain / "sparse"), 2, 8);
    const fs::path scratch = fuzz::scratch_dir() / "seeds";
    write_colmap_text(model, scratch / "text");
    write_seed(out, "colmap_text", "fountain.txt",
               joined({read_file(scratch / "text/cameras.txt"), read_file(scratch / "text/images.txt"),
                       read_file(scratch / "text/points3D.txt")}));
    write_colmap_binary(model, scratch / "binary");
    write_seed(out, "colmap_binary", "fountain.bin",
               joined({read_file(scratch / "binary/cameras.bin"), read_file(scratch / "binary/images.bin"),
                       read_file(scratch / "binary/points3D.bin")}));

    const ColmapImage& first = model.images.begin()->second;
    const Camera& camera = model.camera_of(first);
    write_seed(out, "localize_request", "query",
               joined({nlohmann::json({{"camera", camera.to_string()},
                                       {"name", first.name},
                                       {"options", {{"solver", "lt"}, {"top_k", 5}, {"ransac_seed", 1}}}})
                           .dump(),
                       std::string(16, '\0'), encode_image(lines, ImageFormat::bilevel_png)}));
    write_seed(out, "localize_request", "query_object_camera",
               joined({nlohmann::json({{"camera",
                                        {{"model", "PINHOLE"}, {"width", 48}, {"height", 32},
                                         {"params", {40.0, 40.0, 24.0, 16.0}}}}})
                           .dump(),
                       "", encode_image(photo, ImageFormat::png)}));

    write_seed(out, "params", "features.txt", "max_size=800\nmax_keypoints=1500\n");
    write_seed(out, "params", "scheme.txt", "threshold=0.6\nthin=1\nrender=borders\nsigma=-1.5e3\n");

    // hloc files: features of two images, their matches and global descriptors.
    std::map<std::string, Features> features;
    for (const std::string name : {"a.jpg", "b.jpg"}) {
      Features f;
      f.extractor = "hloc";
      f.image_size = photo.size();
      for (int i = 0; i < 4; ++i) f.keypoints.push_back({float(3 * i), float(2 * i), 4, 0, 1});
      f.descriptors = cv::Mat(4, 8, CV_32F, cv::Scalar(0.25));
      features[name] = f;
    }
    write_hloc_features(scratch / "features.h5", features);
    write_seed(out, "hloc_h5", "features.h5", read_file(scratch / "features.h5"));
    write_hloc_matches(scratch / "matches.h5", {{"a.jpg", "b.jpg", 4, {{0, 1, 0.9f}, {2, 3, 0.5f}}}});
    write_seed(out, "hloc_h5", "matches.h5", read_file(scratch / "matches.h5"));
    write_hloc_global_descriptors(scratch / "global.h5", {{"a.jpg", Eigen::VectorXf::Ones(8)}});
    write_seed(out, "hloc_h5", "global.h5", read_file(scratch / "global.h5"));

    // A map of one reference.
    fs::remove(scratch / "map.obscura");
    {
      MapDatabase map = MapDatabase::create(scratch / "map.obscura");
      MapMetadata metadata;
      metadata.obfuscation = {{"method", "canny"}};
      metadata.features = {{"extractor", "sift"}};
      metadata.retrieval = {{"method", "none"}};
      metadata.state = MapState::kComplete;
      metadata.obscura_version = OBSCURA_VERSION;
      map.write_metadata(metadata);
      MapReference reference;
      reference.name = first.name;
      reference.camera = camera;
      reference.cam_from_world = first.cam_from_world;
      reference.image_format = "bilevel-png";
      reference.image = encode_image(lines, ImageFormat::bilevel_png);
      reference.features = "features";
      reference.labels = encode_label_map(labels);
      map.put_reference(reference);
      map.put_blob("global_descriptors", std::string(32, '\1'));
    }
    write_seed(out, "map_database", "map.obscura", read_file(scratch / "map.obscura"));
    fs::remove_all(scratch);
  } catch (const Error& e) {
    std::fprintf(stderr, "obscura_fuzz_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
