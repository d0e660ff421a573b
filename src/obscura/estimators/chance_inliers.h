#pragma once

namespace obscura {

// How many inliers a RANSAC model needs before chance is an unlikely explanation of them:
// the a-contrario test of ORSA (Moisan and Stival, "A probabilistic criterion to detect
// rigid point matches between two images", IJCV 2004). A model fitted to `sample_size` of
// n = `num_correspondences` correspondences, where any other correspondence falls within
// the inlier threshold of a wrong model with probability p = `inlier_probability`, has k
// inliers by chance in an expected
//   NFA(k) = (n − sample_size) · C(n, k) · C(k, sample_size) · p^(k − sample_size)
// of all the ways to choose them; the answer is the fewest k > sample_size with
// NFA(k) < 1, or n + 1 when no k <= n has it (no model is beyond chance). It counts every
// possible sample, not those RANSAC drew, so it does not depend on when RANSAC stopped.
// Throws obscura::Error on counts below 1 or a probability outside (0, 1].
int fewest_inliers_beyond_chance(int num_correspondences, int sample_size, double inlier_probability);

// The probability that a point reprojects within `max_error_px` of an unrelated pixel of
// a `width` x `height` image (the threshold's disc over the image's area, at most 1).
double reprojection_inlier_probability(double max_error_px, int width, int height);

}  // namespace obscura
