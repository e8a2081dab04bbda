// Seeded random recordings for the C3D tests.
#pragma once

#include <random>
#include <string>

#include "core/io/c3d.h"

namespace skel::io::testing {

inline PointRecording RandomRecording(std::uint32_t seed, int points, int frames,
                                      double missing_fraction = 0.1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-3000.0F, 3000.0F);
  std::uniform_real_distribution<float> residual(0.0F, 20.0F);
  std::bernoulli_distribution missing(missing_fraction);
  PointRecording rec;
  rec.rate_hz = 120.0;
  rec.first_frame = 1;
  for (int p = 0; p < points; ++p) rec.labels.push_back("Subject:M" + std::to_string(p));
  rec.Allocate(frames);
  for (int f = 0; f < frames; ++f) {
    for (int p = 0; p < points; ++p) {
      if (missing(rng)) continue;
      float* xyz = rec.position(f, p);
      for (int a = 0; a < 3; ++a) xyz[a] = coord(rng);
      rec.residual[static_cast<std::size_t>(f) * points + p] = residual(rng);
    }
  }
  return rec;
}

}  // namespace skel::io::testing
