#pragma once

#include <opencv2/core.hpp>

namespace obscura {

// Both take two 8-bit grey or BGR images of one size (a colour image is compared by its
// luminance, so a grey reconstruction is not penalised for lacking colour) and throw
// otherwise.

// Peak signal-to-noise ratio in dB for peak 255; +infinity for identical images.
double psnr(const cv::Mat& a, const cv::Mat& b);

// Structural similarity (Wang et al. 2004): 11x11 Gaussian window with sigma 1.5,
// K1 = 0.01, K2 = 0.03, averaged over the image. 1 for identical images.
double ssim(const cv::Mat& a, const cv::Mat& b);

}  // namespace obscura
