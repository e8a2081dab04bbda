// A procedural performer: a parametric full-body motion (walking on a wide circle with arm
// swing, a kick and a crouch) that carries the markers of any marker set, so that the project's
// demo and tests have a recording without any file from outside. Markers are attached rigidly
// to their segments (a marker shared by two segments sits at their joint), with seeded
// measurement noise and seeded occlusion gaps.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "core/io/c3d.h"
#include "core/markerset/markerset.h"

namespace skel::synth {

struct ProceduralOptions {
  double seconds = 10.0;
  double fps = 120.0;
  double noise_mm = 0.5;  // standard deviation of the measurement noise per axis
  int gaps = 20;          // occlusion gaps of single markers (0.1 - 1 s, after the first 1 s)
  std::uint64_t seed = 1;
};

// Points are labelled with the marker set's keys ("LFHD", or "12" for numeric ids).
// Throws std::invalid_argument on options out of range.
io::PointRecording MakeProceduralPerformer(const MarkerSet& markers,
                                           const ProceduralOptions& options);

// The true centres of the standard joints (kStandardJoints order, mm, world) at time t seconds:
// every joint of the performer is an exact ball joint at its child segment's origin.
std::array<Eigen::Vector3d, kStandardJoints.size()> ProceduralJointCentres(double t);

}  // namespace skel::synth
