#include "obscura/obfuscation/methods/method.h"

namespace obscura {
namespace {

class OriginalObfuscator : public Obfuscator {
 public:
  explicit OriginalObfuscator(ObfuscationScheme resolved) : Obfuscator(std::move(resolved)) {}
  ObfuscatedImage apply(const cv::Mat& image, const ObfuscationContext&) const override {
    ObfuscatedImage result;
    result.image = to_bgr(image).clone();
    return result;
  }
};

}  // namespace

MethodDefinition original_method() {
  MethodDefinition method;
  method.info = {"original", "The input unchanged (converted to 8-bit BGR): the baseline.",
                 PrivacyLevel::none, {}, {}, {}};
  method.resolve = [](const Params& given) {
    given.check_all_used("original");
    return Params();
  };
  method.create = [](const ObfuscationScheme& resolved, const std::filesystem::path&) {
    return std::make_unique<OriginalObfuscator>(resolved);
  };
  return method;
}

}  // namespace obscura
