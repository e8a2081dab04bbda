#include "core/synth/procedural_performer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace skel::synth {
namespace {

using Eigen::AngleAxisd;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kDeg = std::numbers::pi / 180.0;

// The pose X_WS of every standard segment S: rotation R_WS and origin p_WSo (its proximal joint).
struct Pose {
  Matrix3d R = Matrix3d::Identity();
  Vector3d p = Vector3d::Zero();
};

Matrix3d Ry(double a) { return AngleAxisd(a, Vector3d::UnitY()).toRotationMatrix(); }
Matrix3d Rx(double a) { return AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix(); }
Matrix3d Rz(double a) { return AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }

// Smooth bump: 0 outside [start, start + length], 1 in the middle.
double Bump(double t, double start, double length) {
  if (t <= start || t >= start + length) return 0.0;
  const double u = (t - start) / length;
  return std::sin(std::numbers::pi * u) * std::sin(std::numbers::pi * u);
}

// Segment geometry in its own frame: the body axis from the proximal joint, its length, and the
// radius at which skin markers sit. Limbs hang along -z; the foot points along +x.
struct Shape {
  Vector3d axis;
  double length;
  double radius;
};

Shape ShapeOf(std::string_view segment) {
  if (segment == "head") return {Vector3d::UnitZ(), 220, 85};
  if (segment == "chest") return {Vector3d::UnitZ(), 330, 120};
  if (segment == "pelvis") return {Vector3d::UnitZ(), 90, 130};
  if (segment.ends_with("upper_arm")) return {-Vector3d::UnitZ(), 290, 45};
  if (segment.ends_with("lower_arm")) return {-Vector3d::UnitZ(), 260, 35};
  if (segment.ends_with("hand")) return {-Vector3d::UnitZ(), 90, 30};
  if (segment.ends_with("upper_leg")) return {-Vector3d::UnitZ(), 430, 70};
  if (segment.ends_with("lower_leg")) return {-Vector3d::UnitZ(), 420, 50};
  return {Vector3d::UnitX(), 160, 40};  // feet
}

// Forward kinematics of the standard skeleton at time t (seconds), indexed like kSegmentNames.
std::array<Pose, 15> PerformerPose(double t) {
  const double gait = 2.0 * std::numbers::pi * 0.9 * t;  // 0.9 strides per second
  const double heading = 0.12 * t;                       // a wide circle
  const double kick = Bump(t, 4.0, 0.8);
  const double crouch = Bump(t, 6.5, 2.0);
  std::array<Pose, 15> X;
  auto& pelvis = X[2];
  pelvis.R = Rz(heading);
  const double radius = 1.2 / 0.12;  // m: speed / turn rate
  pelvis.p =
      Vector3d(1000.0 * radius * std::sin(heading), 1000.0 * radius * (1 - std::cos(heading)),
               960.0 + 20.0 * std::cos(2 * gait) - 280.0 * crouch);
  auto& chest = X[1];
  chest.R = pelvis.R * Ry((8.0 + 12.0 * std::sin(0.8 * t) + 25.0 * crouch) * kDeg) *
            Rz(8.0 * kDeg * std::sin(gait) + 15.0 * kDeg * std::sin(0.3 * t)) *
            Rx(12.0 * kDeg * std::sin(0.45 * t));
  chest.p = pelvis.p + pelvis.R * Vector3d(0, 0, 100);
  auto& head = X[0];
  head.R = chest.R * Ry(-5.0 * kDeg * std::sin(gait) + 15.0 * kDeg * std::sin(0.9 * t)) *
           Rz(25.0 * kDeg * std::sin(0.4 * t)) * Rx(10.0 * kDeg * std::sin(0.55 * t));
  head.p = chest.p + chest.R * Vector3d(0, 0, 360);
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? -1.0 : 1.0;  // right is -y
    const double phase = side == 0 ? 0.0 : std::numbers::pi;
    const int upper_arm = side == 0 ? 3 : 6;
    const double swing = 22.0 * kDeg * std::sin(gait + phase + std::numbers::pi);
    // Abduction varies slowly, so that the shoulder moves about two axes (a ball joint).
    X[upper_arm].R = chest.R * Ry(-swing - 30.0 * kDeg * crouch) *
                     Rx(s * (12.0 + 10.0 * std::sin(0.35 * t + phase)) * kDeg);
    X[upper_arm].p = chest.p + chest.R * Vector3d(0, s * 180.0, 300.0);
    X[upper_arm + 1].R = X[upper_arm].R * Ry(-(25.0 + 15.0 * std::sin(gait + phase)) * kDeg);
    X[upper_arm + 1].p = X[upper_arm].p + X[upper_arm].R * Vector3d(0, 0, -290.0);
    X[upper_arm + 2].R = X[upper_arm + 1].R * Ry(-10.0 * kDeg * std::sin(gait)) *
                         Rx(20.0 * kDeg * std::sin(0.7 * t + phase));
    X[upper_arm + 2].p = X[upper_arm + 1].p + X[upper_arm + 1].R * Vector3d(0, 0, -260.0);

    const int thigh = side == 0 ? 9 : 12;
    const double hip = 25.0 * kDeg * std::sin(gait + phase) +
                       (side == 0 ? 75.0 * kDeg * kick : 0.0) + 70.0 * kDeg * crouch;
    const double knee =
        (8.0 + 35.0 * std::max(0.0, std::sin(gait + phase + 0.5 * std::numbers::pi))) * kDeg +
        110.0 * kDeg * crouch;
    X[thigh].R = pelvis.R * Ry(-hip) * Rx(s * (3.0 + 6.0 * std::sin(0.5 * gait + phase)) * kDeg);
    X[thigh].p = pelvis.p + pelvis.R * Vector3d(0, s * 90.0, -60.0);
    X[thigh + 1].R = X[thigh].R * Ry(knee);
    X[thigh + 1].p = X[thigh].p + X[thigh].R * Vector3d(0, 0, -430.0);
    X[thigh + 2].R = X[thigh + 1].R * Ry(-10.0 * kDeg * std::sin(gait + phase)) *
                     Rx(12.0 * kDeg * std::sin(0.6 * t + phase));
    X[thigh + 2].p = X[thigh + 1].p + X[thigh + 1].R * Vector3d(0, 0, -420.0);
  }
  return X;
}

int StandardIndex(std::string_view segment) {
  for (std::size_t i = 0; i < kSegmentNames.size(); ++i) {
    if (kSegmentNames[i] == segment) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

std::array<Eigen::Vector3d, kStandardJoints.size()> ProceduralJointCentres(double t) {
  const auto X = PerformerPose(t);
  std::array<Eigen::Vector3d, kStandardJoints.size()> centres;
  for (std::size_t j = 0; j < kStandardJoints.size(); ++j) {
    centres[j] = X[static_cast<std::size_t>(StandardIndex(kStandardJoints[j].child))].p;
  }
  return centres;
}

io::PointRecording MakeProceduralPerformer(const MarkerSet& markers,
                                           const ProceduralOptions& options) {
  if (!(options.seconds > 0.0 && options.seconds <= 3600.0)) {
    throw std::invalid_argument("seconds must be in (0, 3600]");
  }
  if (!(options.fps >= 1.0 && options.fps <= 10000.0)) {
    throw std::invalid_argument("fps must be in [1, 10000]");
  }
  if (!(options.noise_mm >= 0.0 && options.noise_mm < 100.0)) {
    throw std::invalid_argument("noise must be in [0, 100) mm");
  }
  if (options.gaps < 0) throw std::invalid_argument("gaps must be >= 0");
  std::mt19937_64 rng(options.seed);

  // Each marker's segment (the child one for a marker on a joint) and its offset p_SM.
  const auto& keys = markers.markers();
  std::vector<int> segment_of(keys.size());
  std::vector<Vector3d> offset(keys.size());
  std::uniform_real_distribution<double> jitter(-0.15, 0.15);
  for (std::size_t m = 0; m < keys.size(); ++m) {
    const auto& owners = markers.marker_segments()[m];
    int seg = owners[0];
    if (owners.size() == 2) {
      for (const Joint& j : markers.joints()) {
        if ((j.parent == owners[0] && j.child == owners[1]) ||
            (j.parent == owners[1] && j.child == owners[0])) {
          seg = j.child;
        }
      }
    }
    segment_of[m] = StandardIndex(markers.segments()[static_cast<std::size_t>(seg)].name);
    const Shape shape = ShapeOf(markers.segments()[static_cast<std::size_t>(seg)].name);
    const Vector3d u = shape.axis.unitOrthogonal();
    const Vector3d v = shape.axis.cross(u);
    const auto& members = markers.segments()[static_cast<std::size_t>(seg)].markers;
    const auto rank = static_cast<double>(
        std::find(members.begin(), members.end(), static_cast<int>(m)) - members.begin());
    const double count = static_cast<double>(members.size());
    // Spread along the axis and around it, far from the joint and from each other.
    const double along =
        owners.size() == 2 ? 0.0 : (0.25 + 0.55 * (rank + 0.5) / count + jitter(rng) * 0.3);
    const double angle = 2.0 * std::numbers::pi * (rank + 0.5) / count + jitter(rng);
    offset[m] = along * shape.length * shape.axis +
                shape.radius * (std::cos(angle) * u + std::sin(angle) * v);
  }

  // Point order: the marker set's order, or by id when every marker is numeric, so that a
  // PhaseSpace-style set has point index == marker id.
  std::vector<std::size_t> order(keys.size());
  for (std::size_t m = 0; m < keys.size(); ++m) order[m] = m;
  if (std::all_of(keys.begin(), keys.end(), [](const MarkerKey& k) { return k.id.has_value(); })) {
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return *keys[a].id < *keys[b].id; });
  }
  io::PointRecording rec;
  rec.rate_hz = options.fps;
  for (std::size_t m : order) rec.labels.push_back(keys[m].ToString());
  const int frames = static_cast<int>(std::lround(options.seconds * options.fps));
  rec.Allocate(frames);
  std::normal_distribution<double> noise(0.0, options.noise_mm);
  for (int f = 0; f < frames; ++f) {
    const auto X = PerformerPose(f / options.fps);
    for (std::size_t point = 0; point < keys.size(); ++point) {
      const std::size_t m = order[point];
      const Pose& pose = X[static_cast<std::size_t>(segment_of[m])];
      const Vector3d p_WM = pose.p + pose.R * offset[m];
      float* out = rec.position(f, static_cast<int>(point));
      for (int a = 0; a < 3; ++a) out[a] = static_cast<float>(p_WM[a] + noise(rng));
      rec.residual[static_cast<std::size_t>(f) * keys.size() + point] = 0.5F;
    }
  }
  // Occlusions: single markers, never in the first second.
  const int earliest = static_cast<int>(options.fps);
  if (frames > earliest + 1 && !keys.empty()) {
    std::uniform_int_distribution<int> marker(0, static_cast<int>(keys.size()) - 1);
    std::uniform_int_distribution<int> start(earliest, frames - 1);
    std::uniform_real_distribution<double> length(0.1, 1.0);
    for (int g = 0; g < options.gaps; ++g) {
      const int m = marker(rng);
      const int s = start(rng);
      const int e = std::min(frames, s + static_cast<int>(length(rng) * options.fps));
      for (int f = s; f < e; ++f) {
        rec.residual[static_cast<std::size_t>(f) * keys.size() + static_cast<std::size_t>(m)] =
            -1.0F;
        float* out = rec.position(f, m);
        out[0] = out[1] = out[2] = 0.0F;
      }
    }
  }
  return rec;
}

}  // namespace skel::synth
