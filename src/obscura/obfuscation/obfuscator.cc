#include "obscura/obfuscation/obfuscator.h"

#include <map>

#include <opencv2/imgproc.hpp>

#include "obscura/obfuscation/methods/method.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

const std::vector<MethodDefinition>& registry() {
  static const std::vector<MethodDefinition> methods = {
      original_method(), blur_method(),   pixelize_method(), canny_method(),
      edges_ldc_method(), segment_method(), labels_method(),   anonymize_method(),
  };
  return methods;
}

const MethodDefinition& find_method(const std::string& name) {
  std::string known;
  for (const MethodDefinition& method : registry()) {
    if (method.info.name == name) return method;
    known += (known.empty() ? "" : ", ") + method.info.name;
  }
  fail("unknown obfuscation method '{}' (expected one of {})", name, known);
}

}  // namespace

Obfuscator::~Obfuscator() = default;

std::string_view privacy_level_name(PrivacyLevel level) {
  switch (level) {
    case PrivacyLevel::none: return "none";
    case PrivacyLevel::partial: return "partial";
    case PrivacyLevel::whole_image: return "whole-image";
  }
  return "";
}

std::vector<MethodInfo> list_methods() {
  std::vector<MethodInfo> infos;
  for (const MethodDefinition& method : registry()) infos.push_back(method.info);
  return infos;
}

ObfuscationScheme resolve_scheme(const ObfuscationScheme& scheme) {
  const MethodDefinition& method = find_method(scheme.method);
  return {scheme.method, method.resolve(scheme.params)};
}

ObfuscationScheme recorded_scheme(const ObfuscationScheme& recorded) {
  ObfuscationScheme scheme = recorded;
  for (const ParamInfo& param : find_method(recorded.method).info.params) {
    if (!param.before_it_existed.empty() && !scheme.params.has(param.name)) {
      scheme.params.set(param.name, param.before_it_existed);
    }
  }
  return scheme;
}

bool same_obfuscation(const ObfuscationScheme& a, const ObfuscationScheme& b) {
  const ObfuscationScheme resolved_a = resolve_scheme(a);
  const ObfuscationScheme resolved_b = resolve_scheme(b);
  if (resolved_a.method != resolved_b.method) return false;
  std::map<std::string, std::string> values_a = resolved_a.params.values();
  std::map<std::string, std::string> values_b = resolved_b.params.values();
  for (const ParamInfo& param : find_method(a.method).info.params) {
    if (param.data_location) {
      values_a.erase(param.name);
      values_b.erase(param.name);
    }
  }
  return values_a == values_b;
}

std::unique_ptr<Obfuscator> make_obfuscator(const ObfuscationScheme& scheme,
                                            const std::filesystem::path& models_dir) {
  const MethodDefinition& method = find_method(scheme.method);
  return method.create({scheme.method, method.resolve(scheme.params)}, models_dir);
}

cv::Mat to_bgr(const cv::Mat& image) {
  if (image.empty()) fail("cannot obfuscate an empty image");
  if (image.depth() != CV_8U) {
    fail("cannot obfuscate an image with {}-bit samples (expected 8-bit grey or colour)",
         image.elemSize1() * 8);
  }
  switch (image.channels()) {
    case 3: return image;
    case 1: {
      cv::Mat bgr;
      cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
      return bgr;
    }
    case 4: {
      cv::Mat bgr;
      cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
      return bgr;
    }
    default: fail("cannot obfuscate an image with {} channels (expected 1, 3 or 4)", image.channels());
  }
}

ImageFormat auto_image_format(const ObfuscatedImage& image) {
  if (image.two_valued) return ImageFormat::bilevel_png;
  if (!image.labels.empty()) return ImageFormat::png;
  return ImageFormat::jpg;
}

double hidden_share(const ObfuscatedImage& image) {
  return image.mask.empty() ? 0.0 : cv::countNonZero(image.mask) / static_cast<double>(image.mask.total());
}

}  // namespace obscura
