#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/scheme.h"

namespace obscura {

// Per-image inputs besides the pixels.
struct ObfuscationContext {
  std::filesystem::path models_dir;  // where the ONNX models are (see util/resources.h)
  // The run's seed (a map's, `obscura obfuscate --seed`): methods draw segment colours
  // and GrabCut from image_seed(seed, image_name) (util/random.h).
  uint64_t seed = 0;
  std::string image_name;            // relative name, for labels=DIR lookups
};

struct ObfuscatedImage {
  cv::Mat image;  // same size as the input; CV_8UC1 for two-valued outputs, else CV_8UC3
  // CV_32S connected segment ids 0..n-1 for the segment / labels methods (empty
  // otherwise), kept for segment-centroid pose refinement.
  cv::Mat labels;
  // CV_8UC1, 255 where the method removed content on purpose: anonymize's regions, the
  // text filter's filled text regions (empty where nothing was removed); lets a user or a
  // privacy measurement check what was hidden.
  cv::Mat mask;
  bool two_valued = false;  // image is CV_8UC1 with every pixel 0 or 255
};

// How an obfuscated image is stored and sent unless a format is asked for: one bit per
// pixel for two-valued images, lossless PNG for segment colourings (JPEG would smear
// segment edges), JPEG otherwise. Maps, queries and measurements all use it, so what a
// server sees is what `obscura obfuscate --format auto` writes.
ImageFormat auto_image_format(const ObfuscatedImage& image);

// The share of the image's pixels the method removed on purpose (`mask`); 0 without one.
double hidden_share(const ObfuscatedImage& image);

// One obfuscation method with fixed parameters. apply() is const and safe to call from
// several threads at once on one instance (learned models are pooled, one network per
// concurrent call).
class Obfuscator {
 public:
  virtual ~Obfuscator();
  // Accepts 8-bit grey, BGR or BGRA images of any size.
  virtual ObfuscatedImage apply(const cv::Mat& image, const ObfuscationContext& context) const = 0;
  // The resolved scheme: the method and every parameter, defaults included.
  const ObfuscationScheme& scheme() const { return scheme_; }

 protected:
  explicit Obfuscator(ObfuscationScheme resolved) : scheme_(std::move(resolved)) {}

 private:
  ObfuscationScheme scheme_;
};

// How much of the image's private content a method hides (the paper's discussion):
// none (blur, pixelize, edges: invertible or detailed), partial (selected objects),
// whole_image (everything but the shapes of segments).
enum class PrivacyLevel { none, partial, whole_image };
std::string_view privacy_level_name(PrivacyLevel level);  // "none" | "partial" | "whole-image"

struct ParamInfo {
  std::string name;
  std::string default_value;
  std::string description;
  // Where input data live (a label folder), not how images are obfuscated: a query's
  // maps sit elsewhere than the reference's, so same_obfuscation() ignores it.
  bool data_location = false;
  // For a parameter added after maps were built: the value that reproduces what schemes
  // recorded without it did (recorded_scheme()). Empty when it did not change anything.
  std::string before_it_existed = {};
};

struct MethodInfo {
  std::string name;
  std::string description;
  PrivacyLevel privacy = PrivacyLevel::none;
  std::vector<ParamInfo> params;
  std::vector<std::string> models;  // ONNX files the method may load
  std::vector<std::string> notes;   // e.g. classes no bundled detector covers
};

// Every method, in CLI order.
std::vector<MethodInfo> list_methods();

// Validates `scheme` (method name, parameter names, values) and returns it with every
// default written out. Cheap: loads no model and reads no file.
ObfuscationScheme resolve_scheme(const ObfuscationScheme& scheme);

// A scheme as a map recorded it, with every parameter added since then set to the value
// that reproduces the recorded obfuscation (ParamInfo::before_it_existed), so that
// queries against a map built by an older obscura are obfuscated as its references were.
// Throws for an unknown method.
ObfuscationScheme recorded_scheme(const ObfuscationScheme& recorded);

// True when `a` and `b` obfuscate alike: the same method and resolved parameters, apart
// from data locations (ParamInfo::data_location). What a server checks before matching
// a query against a map. Throws when either scheme is invalid.
bool same_obfuscation(const ObfuscationScheme& a, const ObfuscationScheme& b);

// resolve_scheme() + construction. Learned models are located (and checksummed) in
// `models_dir` here, so a missing model fails before any image is processed.
std::unique_ptr<Obfuscator> make_obfuscator(const ObfuscationScheme& scheme,
                                            const std::filesystem::path& models_dir);

}  // namespace obscura
