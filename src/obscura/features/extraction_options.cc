#include "obscura/features/extraction_options.h"

#include <fmt/format.h>

#include "obscura/util/error.h"

namespace obscura {

ExtractionOptions ExtractionOptions::from_params(const Params& params,
                                                 const ExtractionOptions& defaults) {
  ExtractionOptions options;
  options.max_keypoints = params.get_int("max_keypoints", defaults.max_keypoints);
  options.max_size = params.get_int("max_size", defaults.max_size);
  options.even_distribution = params.get_bool("even", defaults.even_distribution);
  options.distribution_cells = params.get_int("cells", defaults.distribution_cells);
  options.rendering.mode = parse_binary_rendering(
      params.get_string("render", binary_rendering_name(defaults.rendering.mode)));
  options.rendering.range = params.get_double("render_range", defaults.rendering.range);
  options.check();
  return options;
}

void ExtractionOptions::check() const {
  if (max_keypoints < 0) fail("max_keypoints must be >= 0 (0: all), got {}", max_keypoints);
  if (max_size != 0 && max_size < 32) fail("max_size must be 0 (off) or >= 32, got {}", max_size);
  if (distribution_cells < 1 || distribution_cells > 1024) {
    fail("cells must be in 1..1024, got {}", distribution_cells);
  }
  rendering.check();
}

std::string ExtractionOptions::to_string() const {
  std::string text = fmt::format("cells={},even={},max_keypoints={},max_size={}", distribution_cells,
                                 even_distribution ? 1 : 0, max_keypoints, max_size);
  // render=none leaves the signature as it was before rendering existed.
  if (rendering.mode != BinaryRendering::kNone) {
    text += fmt::format(",render={},render_range={}", binary_rendering_name(rendering.mode), rendering.range);
  }
  return text;
}

}  // namespace obscura
