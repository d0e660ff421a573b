#pragma once

#include <cstdint>
#include <string_view>

namespace obscura {

// A small, fast, seedable generator whose output is the same on every platform and
// standard library (std::uniform_*_distribution is implementation-defined, so it is not
// used for anything that must be reproducible).
class Random {
 public:
  explicit Random(uint64_t seed = 0) { reseed(seed); }

  void reseed(uint64_t seed) {
    state_ = seed;
    // Warm up so that nearby seeds give unrelated streams.
    next();
    next();
  }

  // SplitMix64.
  uint64_t next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; its bias is < n / 2^64).
  uint32_t uniform_index(uint32_t n) {
    return static_cast<uint32_t>((static_cast<unsigned __int128>(next()) * n) >> 64);
  }

  // Uniform double in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  // Standard normal (Box-Muller; one value per call keeps the stream simple).
  double normal();

 private:
  uint64_t state_ = 0;
};

// The seed of one image's random choices (segment colours, GrabCut, RANSAC): a run's
// seed mixed with the image's name, so every image gets its own stream and the result
// does not depend on processing order. Maps, `obscura obfuscate`, queries and
// evaluations all use it, so one seed gives one output per image everywhere.
uint64_t image_seed(uint64_t seed, std::string_view name);

}  // namespace obscura
