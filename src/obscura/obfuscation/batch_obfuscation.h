#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/io/image_files.h"
#include "obscura/obfuscation/obfuscator.h"

namespace obscura {

// Many images through one Obfuscator on util/parallel: the one loop behind
// `obscura obfuscate`, map building and obfuscated SfM.
struct BatchObfuscationOptions {
  std::filesystem::path models_dir;
  uint64_t seed = 0;  // the run's seed; each image's is image_seed(seed, name)
  int jobs = 1;
  // A failed image is recorded and the batch goes on; otherwise the first failure stops
  // the batch and is rethrown.
  bool keep_going = false;

  void check() const;
};

// Called on the worker threads, once per image that was read and obfuscated.
using ObfuscatedImageSink =
    std::function<void(size_t index, const cv::Mat& original, const ObfuscatedImage& obfuscated)>;
// Called after each image (obfuscated or failed), one call at a time.
using BatchProgress = std::function<void(size_t done, size_t total)>;

// One message per input, empty where the image was obfuscated and consumed; a message
// names the input file.
std::vector<std::string> obfuscate_batch(const Obfuscator& obfuscator, const std::vector<ImageFile>& inputs,
                                         const BatchObfuscationOptions& options, const ObfuscatedImageSink& sink,
                                         const BatchProgress& progress = {});

// Obfuscated images written to a folder under their inputs' relative names.
struct FolderOutputOptions {
  std::filesystem::path out_dir;
  std::string format = "auto";  // "auto" (auto_image_format) or an image format name
  EncodeOptions encode;
  std::filesystem::path labels_dir;  // when set, segment ids also go here (16-bit PNG)

  void check() const;
};

struct WrittenImage {
  std::string error;  // empty when written
  size_t bytes = 0;
  ImageFormat format = ImageFormat::png;
  double hidden_share = 0;  // obfuscation's hidden_share() of the image
};

// Where the output of input `name` goes: DIR/name with the format's extension (both
// parts of a compressed input's "a.pbm.zst" replaced).
std::filesystem::path obfuscated_output_path(const std::filesystem::path& dir, const std::string& name,
                                             ImageFormat format);

// Throws when an output folder exists and is not a folder, or when two inputs share an
// output name ("a.jpg" and "a.png" would both give "a.png"), naming both inputs.
void check_folder_outputs(const std::vector<ImageFile>& inputs, const FolderOutputOptions& output);

// check_folder_outputs() before any work, then writes DIR/obfuscation.json (the scheme
// and seed) and every image, each atomically. Failed images are reported in the result
// (BatchObfuscationOptions::keep_going is implied).
std::vector<WrittenImage> obfuscate_to_folder(const Obfuscator& obfuscator, const std::vector<ImageFile>& inputs,
                                              const FolderOutputOptions& output, BatchObfuscationOptions options,
                                              const BatchProgress& progress = {});

}  // namespace obscura
