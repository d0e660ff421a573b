#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "obscura/map/map_config.h"
#include "obscura/obfuscation/scheme.h"
#include "obscura/util/shard.h"

namespace obscura {

// Called after each image with (done, total); from the thread that writes the map.
using ProgressCallback = std::function<void(size_t done, size_t total)>;

struct MapBuildOptions {
  std::filesystem::path images_dir;  // original reference photos, named as in the model
  std::filesystem::path model_dir;   // COLMAP model with their poses and intrinsics
  ObfuscationScheme obfuscation;
  FeatureConfig features;
  RetrievalConfig retrieval;
  // How the obfuscated references are stored: "auto" (bilevel-png for two-valued
  // outputs, png for colour segment maps, jpg otherwise) or an ImageFormat name.
  std::string image_format = "auto";
  uint64_t seed = 0;
  int jobs = 1;
  // Shard I/N builds every N-th reference into a shard map; `merge_map_shards` joins them.
  Shard shard;
  std::filesystem::path models_dir;
  // Images of the model left out of the map (the queries of a held-out evaluation).
  std::vector<std::string> exclude;

  void check() const;
};

struct MapBuildSummary {
  int references = 0;  // in the map now
  int added = 0;       // obfuscated and extracted by this run
  int resumed = 0;     // already in an interrupted build and kept
  bool complete = false;
  // Of the references this run added: how many had content removed on purpose (the text
  // filter's text regions, anonymize's regions; ObfuscatedImage::mask), and the mean share
  // of an image removed.
  int added_with_hidden = 0;
  double added_mean_hidden_share = 0;
};

// Builds the map at `out`. Work goes into `out`.partial (or `out`.shard-I-of-N), one
// transaction per reference; an interrupted build resumes from there when run again with
// the same settings. A complete build trains retrieval, drops the staged data and renames
// the file over `out`, so `out` is always either the previous map or the new one.
// A sharded build stops before retrieval training and leaves its shard file.
MapBuildSummary build_map(const MapBuildOptions& options, const std::filesystem::path& out,
                          const ProgressCallback& progress = {});

// Joins shard files built with the same settings into the map at `out` and finalizes it.
MapBuildSummary merge_map_shards(const std::vector<std::filesystem::path>& shards, const std::filesystem::path& out);

// The file a (sharded) build writes before it is complete.
std::filesystem::path partial_map_path(const std::filesystem::path& out, const Shard& shard);

}  // namespace obscura
