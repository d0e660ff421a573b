#pragma once

#include <filesystem>
#include <functional>
#include <memory>

#include "obscura/obfuscation/obfuscator.h"

namespace obscura {

// How a method plugs into the registry in obfuscator.cc: its description, a cheap
// validation that fills in defaults, and a factory taking the resolved parameters.
struct MethodDefinition {
  MethodInfo info;
  std::function<Params(const Params& given)> resolve;
  std::function<std::unique_ptr<Obfuscator>(const ObfuscationScheme& resolved,
                                            const std::filesystem::path& models_dir)>
      create;
};

MethodDefinition original_method();
MethodDefinition blur_method();
MethodDefinition pixelize_method();
MethodDefinition canny_method();
MethodDefinition edges_ldc_method();
MethodDefinition segment_method();
MethodDefinition labels_method();
MethodDefinition anonymize_method();

// 8-bit BGR view of an input image (grey and BGRA are converted); throws on other types.
cv::Mat to_bgr(const cv::Mat& image);

}  // namespace obscura
