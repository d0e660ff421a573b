// obscura map sfm | align: "end-to-end" mapping, reference poses from COLMAP run on the
// obfuscated images instead of ground truth.

#include <cstdio>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "obscura/io/colmap_model.h"
#include "obscura/sfm/obfuscated_reconstruction.h"
#include "obscura/sfm/similarity_alignment.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/resources.h"
#include "progress.h"
#include "scheme_options.h"

namespace obscura::cli {
namespace {

struct SfmArgs {
  std::string images, obfuscation = "original", out, workspace;
  std::vector<std::string> settings;
  std::string feature_source = "auto", features = "sift";
  std::vector<std::string> feature_settings;
  ImagePairOptions pairs;
  ColmapOptions colmap;
  std::string vocab_tree;
  uint64_t seed = 0;
  int jobs = 1;
};

struct AlignArgs {
  std::string model, reference, out;
  SimilarityAlignmentOptions options;
  bool json = false;
};

void print_alignment(const ModelAlignment& alignment) {
  std::printf("%-24s %12s %12s %s\n", "image", "position", "orientation", "");
  for (const AlignedImageError& image : alignment.images) {
    std::printf("%-24s %12.4f %11.3f° %s\n", image.name.c_str(), image.position_error, image.orientation_error_deg,
                image.inlier ? "" : "(outlier)");
  }
  for (const std::string& name : alignment.missing) std::printf("%-24s not registered\n", name.c_str());
  const Similarity3d& t = alignment.alignment.transform;
  std::printf("aligned %zu images (%d inliers at %.4g), scale %.6g; median position %.4f, orientation %.3f°\n",
              alignment.images.size(), alignment.alignment.num_inliers, alignment.alignment.threshold, t.scale,
              alignment.median_position_error, alignment.median_orientation_error_deg);
}

}  // namespace

void add_map_sfm_commands(CLI::App* map, const GlobalOptions& global) {
  auto sfm_args = std::make_shared<SfmArgs>();
  CLI::App* sfm = map->add_subcommand(
      "sfm",
      "Reconstruct a scene from its OBFUSCATED images with COLMAP (the `colmap` program, CPU): obfuscate each photo, "
      "extract and match features (COLMAP's SIFT, or for two-valued images such as segment borders and edges "
      "Obscura's own features and matches, imported into COLMAP's database and verified by COLMAP), run incremental "
      "mapping, and write the largest reconstruction as a COLMAP text model named by the original image names. "
      "Align it to ground truth with `map align`.");
  sfm->add_option("--images", sfm_args->images, "Folder of the original photos")->required();
  sfm->add_option("--obfuscation", sfm_args->obfuscation, "Obfuscation method (see obscura obfuscate --list)")
      ->capture_default_str();
  sfm->add_option("--set", sfm_args->settings, "Obfuscation parameter key=value (repeatable)");
  sfm->add_option("--out", sfm_args->out, "Folder for the sparse model (cameras.txt, images.txt, points3D.txt)")
      ->required();
  sfm->add_option("--workspace", sfm_args->workspace,
                  "Folder for the obfuscated images, COLMAP's database and log (default: OUT.work)");
  sfm->add_option("--sfm-features", sfm_args->feature_source,
                  "auto (Obscura's features when every obfuscated image is two-valued, else COLMAP's SIFT), colmap or "
                  "obscura")
      ->capture_default_str();
  sfm->add_option("--features", sfm_args->features,
                  "With Obscura's features: the extractor (sift, rootsift, akaze, orb, xfeat), as "
                  "`map build --features`")
      ->capture_default_str();
  sfm->add_option("--feature-set", sfm_args->feature_settings,
                  "With Obscura's features: extractor option key=value (repeatable), as `map build --feature-set`");
  sfm->add_option("--obscura-exhaustive-max-images", sfm_args->pairs.exhaustive_max_images,
                  "With Obscura's features: every pair is matched up to this many images, above that a VLAD shortlist")
      ->capture_default_str();
  sfm->add_option("--obscura-pairs-per-image", sfm_args->pairs.neighbors,
                  "With Obscura's features above --obscura-exhaustive-max-images: images each image is matched with")
      ->capture_default_str();
  sfm->add_option("--camera-model", sfm_args->colmap.camera_model, "COLMAP camera model")->capture_default_str();
  sfm->add_option("--camera-params", sfm_args->colmap.camera_params,
                  "Known intrinsics, COLMAP's comma-separated parameters of --camera-model (PINHOLE: fx,fy,cx,cy)");
  sfm->add_flag("--fix-intrinsics", sfm_args->colmap.fix_intrinsics,
                "Keep the --camera-params intrinsics fixed in bundle adjustment (a calibrated camera)");
  sfm->add_flag("--single-camera", sfm_args->colmap.single_camera, "All images share one camera");
  sfm->add_option("--max-image-size", sfm_args->colmap.max_image_size,
                  "Long side SIFT runs at (0: COLMAP's default); poses stay at full resolution")
      ->capture_default_str();
  sfm->add_option("--max-features", sfm_args->colmap.max_num_features, "COLMAP's SIFT: features per image")
      ->capture_default_str();
  sfm->add_option("--matcher", sfm_args->colmap.matcher,
                  "auto (exhaustive up to --exhaustive-max-images, then vocab_tree with --vocab-tree or sequential), "
                  "exhaustive, sequential or vocab_tree")
      ->capture_default_str();
  sfm->add_option("--exhaustive-max-images", sfm_args->colmap.exhaustive_max_images,
                  "Largest image count matched exhaustively by auto")
      ->capture_default_str();
  sfm->add_option("--vocab-tree", sfm_args->vocab_tree, "COLMAP vocabulary tree file (for vocab_tree)");
  sfm->add_option("--min-matches", sfm_args->colmap.min_num_matches, "Verified matches an image pair needs")
      ->capture_default_str();
  sfm->add_option("--colmap", sfm_args->colmap.executable, "The COLMAP program (name on PATH or path)")
      ->capture_default_str();
  sfm->add_option("--seed", sfm_args->seed, "Seed for random segment colours")->capture_default_str();
  sfm->add_option("-j,--jobs", sfm_args->jobs, "Images obfuscated in parallel (also COLMAP's threads)")
      ->capture_default_str();
  sfm->callback([sfm_args, &global] {
    ObfuscatedSfmOptions options;
    options.images_dir = sfm_args->images;
    options.obfuscation = scheme_from_options(sfm_args->obfuscation, sfm_args->settings, "--set");
    options.colmap = sfm_args->colmap;
    options.colmap.vocab_tree = sfm_args->vocab_tree;
    options.colmap.threads = sfm_args->jobs;
    options.workspace = sfm_args->workspace.empty() ? sfm_args->out + ".work" : sfm_args->workspace;
    options.models_dir = models_dir(global.models_dir);
    options.seed = sfm_args->seed;
    options.jobs = sfm_args->jobs;
    options.feature_source = sfm_args->feature_source;
    options.features = feature_config_from_options(sfm_args->features, sfm_args->feature_settings);
    options.pairs = sfm_args->pairs;
    options.pairs.seed = sfm_args->seed;
    Progress progress("obfuscate", 0, global.quiet);
    ObfuscatedSfmProgress callbacks;
    callbacks.obfuscated = [&](size_t done, size_t total) {
      progress.report(done, total);
    };
    callbacks.step = [&](const std::string& step) {
      if (!global.quiet) std::fprintf(stderr, "sfm: %s\n", step.c_str());
    };
    const ObfuscatedSfmSummary summary = reconstruct_obfuscated(options, sfm_args->out, callbacks);
    if (summary.feature_source == "obscura") {
      std::printf("features %s; %d pairs matched, %lld matches; COLMAP verified %d pairs, %lld inlier matches\n",
                  summary.features.c_str(), summary.pairs, static_cast<long long>(summary.database.matches),
                  summary.database.verified_pairs, static_cast<long long>(summary.database.inlier_matches));
    }
    std::printf("model %s: %d of %d images registered (%s features, %s matching; %d reconstruction%s, the "
                "largest kept)\n",
                sfm_args->out.c_str(), summary.registered, summary.images, summary.feature_source.c_str(),
                summary.matcher.c_str(), summary.models, summary.models == 1 ? "" : "s");
  });

  auto align_args = std::make_shared<AlignArgs>();
  CLI::App* align = map->add_subcommand(
      "align",
      "Align a model (from `map sfm`) to a reference model (ground truth) by a robust similarity transform on the "
      "camera centres of images with the same names, report each image's position and orientation error, and with "
      "--out write the aligned model (usable as `eval --map-model`).");
  align->add_option("--model", align_args->model, "Model to align")->required();
  align->add_option("--reference", align_args->reference, "Reference model (ground truth)")->required();
  align->add_option("--out", align_args->out, "Write the aligned model here (COLMAP text)");
  align->add_option("--max-error", align_args->options.max_error,
                    "Inlier distance of camera centres in reference units (0: relative to the scene's extent)")
      ->capture_default_str();
  align->add_option("--relative-threshold", align_args->options.relative_threshold,
                    "With --max-error 0: the inlier distance as a fraction of the reference cameras' median "
                    "distance from their centroid")
      ->capture_default_str();
  align->add_option("--seed", align_args->options.seed, "RANSAC seed")->capture_default_str();
  align->add_flag("--json", align_args->json, "Print JSON");
  align->callback([align_args] {
    const ColmapModel model = read_colmap_model(align_args->model);
    const ColmapModel reference = read_colmap_model(align_args->reference);
    const ModelAlignment alignment = align_model(model, reference, align_args->options);
    if (!align_args->out.empty()) {
      const std::string partial = align_args->out + ".partial";
      std::filesystem::remove_all(partial);
      write_colmap_text(transform_model(model, alignment.alignment.transform), partial);
      std::filesystem::remove_all(align_args->out);
      std::filesystem::rename(partial, align_args->out);
    }
    if (align_args->json) {
      std::printf("%s\n", alignment.to_json().dump(2).c_str());
    } else {
      print_alignment(alignment);
    }
  });
}

}  // namespace obscura::cli
