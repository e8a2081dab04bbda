// Random numbers for the synthetic recordings, drawn only from std::mt19937_64's raw output
// (whose sequence the standard fixes) and plain arithmetic, so that a seed gives the same
// recording on every platform; no std::*_distribution, whose algorithms the standard leaves open.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace skel::synth::internal {

// An independent stream for one purpose (placement, skin, noise, occlusion) of one seed:
// SplitMix64 of the seed and the purpose, so that changing one option does not change the
// random numbers of the others.
inline std::mt19937_64 Stream(std::uint64_t seed, std::uint64_t purpose) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (purpose + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return std::mt19937_64(z ^ (z >> 31));
}

// Uniform in the open interval (0, 1), 53 random bits.
inline double Uniform01(std::mt19937_64& rng) {
  return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53;
}

inline double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(rng);
}

// Uniform in [0, n), n > 0, without modulo bias.
inline std::uint64_t UniformBelow(std::mt19937_64& rng, std::uint64_t n) {
  const std::uint64_t threshold = (std::uint64_t{0} - n) % n;
  while (true) {
    const std::uint64_t x = rng();
    if (x >= threshold) return x % n;
  }
}

// Uniform integer in [lo, hi] (inclusive), lo <= hi.
inline int UniformInt(std::mt19937_64& rng, int lo, int hi) {
  return lo + static_cast<int>(UniformBelow(rng, static_cast<std::uint64_t>(hi - lo) + 1));
}

// Standard normal deviates by the Box-Muller transform, two per pair of uniforms.
class Normal {
 public:
  double operator()(std::mt19937_64& rng) {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(Uniform01(rng)));
    const double a = 2.0 * std::numbers::pi * Uniform01(rng);
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace skel::synth::internal
