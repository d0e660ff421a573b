#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "obscura/obfuscation/scheme.h"

namespace obscura {

// A simple attacker who knows the scheme and its parameters and tries to undo it.
struct Reconstruction {
  std::string attack;  // "wiener" (blur), "bicubic" (pixelize), "none" (everything else)
  cv::Mat image;       // the attacker's estimate of the original, same size and type
};

struct InversionOptions {
  // Wiener filter noise-to-signal power ratio: the JPEG quantization noise of a stored
  // blur (quality 95, some 2 grey levels) against natural image contrast (some 50).
  double noise_to_signal = 2e-3;
  void check() const;
};

// `resolved` is the scheme as resolve_scheme() returns it (parameters written out);
// `obfuscated` the image as the attacker received it. Blur is deconvolved with its known
// Gaussian; pixelization's blocks are taken as samples and interpolated bicubically;
// other schemes (two-valued outputs, segment colours, anonymization) have no simple
// inverse, so the attacker's estimate is the image itself.
Reconstruction invert_obfuscation(const ObfuscationScheme& resolved, const cv::Mat& obfuscated,
                                  const InversionOptions& options = {});

// Wiener deconvolution of a Gaussian blur of standard deviation `sigma` (8-bit grey or
// BGR). The image is mirrored at its borders first, as the blur saw it, so that the
// frequency-domain filter's periodic wrap does not ring at the edges.
cv::Mat wiener_deblur(const cv::Mat& image, double sigma, double noise_to_signal);

// Bicubic interpolation through the centres of `factor`-pixel blocks.
cv::Mat upsample_pixelized(const cv::Mat& image, int factor);

}  // namespace obscura
