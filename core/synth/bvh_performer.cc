#include "core/synth/bvh_performer.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "core/synth/internal/seeded_random.h"

namespace skel::synth {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

// Indices into kSegmentNames and kStandardJoints.
enum Seg : std::size_t {
  kHead,
  kChest,
  kPelvis,
  kRUpperArm,
  kRLowerArm,
  kRHand,
  kLUpperArm,
  kLLowerArm,
  kLHand,
  kRUpperLeg,
  kRLowerLeg,
  kRFoot,
  kLUpperLeg,
  kLLowerLeg,
  kLFoot
};
enum Jnt : std::size_t {
  kNeck,
  kRoot,
  kRShoulder,
  kRElbow,
  kRWrist,
  kLShoulder,
  kLElbow,
  kLWrist,
  kRHip,
  kRKnee,
  kRAnkle,
  kLHip,
  kLKnee,
  kLAnkle
};

// Index into kSegmentNames; kSegmentCount when `name` is none of them.
constexpr std::size_t SegmentIndex(std::string_view name) {
  for (std::size_t i = 0; i < kSegmentNames.size(); ++i) {
    if (kSegmentNames[i] == name) return i;
  }
  return kSegmentCount;
}

// The parent and child segment of every standard joint.
constexpr std::array<std::size_t, kJointCount> kParentOf = [] {
  std::array<std::size_t, kJointCount> a{};
  for (std::size_t j = 0; j < kJointCount; ++j) a[j] = SegmentIndex(kStandardJoints[j].parent);
  return a;
}();
constexpr std::array<std::size_t, kJointCount> kChildOf = [] {
  std::array<std::size_t, kJointCount> a{};
  for (std::size_t j = 0; j < kJointCount; ++j) a[j] = SegmentIndex(kStandardJoints[j].child);
  return a;
}();
static_assert(kParentOf[kNeck] == kChest && kChildOf[kNeck] == kHead);
static_assert(kParentOf[kLAnkle] == kLLowerLeg && kChildOf[kLAnkle] == kLFoot);

constexpr double kCmuMmPerUnit = 25.4 / 0.45;  // CMU ASF "length 0.45": 1 unit = 1/0.45 inch

// A built-in mapping and the joint that tells its family apart from similar ones.
struct BuiltIn {
  BvhMapping mapping;
  const char* signature;
};

BvhMapping Make(const char* name, double mm_per_unit, std::array<std::string, 15> segments,
                std::array<std::string, 14> joints) {
  BvhMapping m;
  m.name = name;
  m.mm_per_unit = mm_per_unit;
  m.up_axis = 'y';
  m.segment_bone = std::move(segments);
  m.joint_centre = std::move(joints);
  return m;
}

// Segment bones in kSegmentNames order: head chest pelvis r_upper_arm r_lower_arm r_hand
// l_upper_arm l_lower_arm l_hand r_upper_leg r_lower_leg r_foot l_upper_leg l_lower_leg l_foot.
// Joint centres in kStandardJoints order: neck root r_shoulder r_elbow r_wrist l_shoulder l_elbow
// l_wrist r_hip r_knee r_ankle l_hip l_knee l_ankle.
// The root joint is the middle one of the three lumbar joints (CMU) or the lower of the two
// (Bandai); the neck joint the middle cervical joint (CMU) or the base of the neck (Bandai).
const std::array<BuiltIn, 4>& BuiltIns() {
  static const std::array<BuiltIn, 4> kTables = [] {
    const std::array<std::string, 15> mb_segments = {
        "Head",      "Spine1",    "Hips",        "RightArm", "RightForeArm",
        "RightHand", "LeftArm",   "LeftForeArm", "LeftHand", "RightUpLeg",
        "RightLeg",  "RightFoot", "LeftUpLeg",   "LeftLeg",  "LeftFoot"};
    const std::array<std::string, 14> mb_joints = {
        "Neck1",    "Spine",      "RightArm", "RightForeArm", "RightHand", "LeftArm", "LeftForeArm",
        "LeftHand", "RightUpLeg", "RightLeg", "RightFoot",    "LeftUpLeg", "LeftLeg", "LeftFoot"};
    const std::array<std::string, 15> max_segments = {
        "Head",       "Chest2",       "Hips",      "RightShoulder", "RightElbow",
        "RightWrist", "LeftShoulder", "LeftElbow", "LeftWrist",     "RightHip",
        "RightKnee",  "RightAnkle",   "LeftHip",   "LeftKnee",      "LeftAnkle"};
    const std::array<std::string, 14> max_joints = {
        "Neck",         "Chest",     "RightShoulder", "RightElbow", "RightWrist",
        "LeftShoulder", "LeftElbow", "LeftWrist",     "RightHip",   "RightKnee",
        "RightAnkle",   "LeftHip",   "LeftKnee",      "LeftAnkle"};
    const std::array<std::string, 15> bandai_segments = {
        "Head",       "Chest",      "Hips",       "UpperArm_R", "LowerArm_R",
        "Hand_R",     "UpperArm_L", "LowerArm_L", "Hand_L",     "UpperLeg_R",
        "LowerLeg_R", "Foot_R",     "UpperLeg_L", "LowerLeg_L", "Foot_L"};
    const std::array<std::string, 14> bandai_joints = {
        "Neck",       "Spine",      "UpperArm_R", "LowerArm_R", "Hand_R",
        "UpperArm_L", "LowerArm_L", "Hand_L",     "UpperLeg_R", "LowerLeg_R",
        "Foot_R",     "UpperLeg_L", "LowerLeg_L", "Foot_L"};
    return std::array<BuiltIn, 4>{{
        {Make("cmu-mb-2010", kCmuMmPerUnit, mb_segments, mb_joints), "LeftHandIndex1"},
        {Make("cmu-mb-2008", kCmuMmPerUnit, mb_segments, mb_joints), "LFingers"},
        {Make("cmu-max", kCmuMmPerUnit, max_segments, max_joints), "LeftCollar"},
        {Make("bandai-namco", 10.0, bandai_segments, bandai_joints), "joint_Root"},
    }};
  }();
  return kTables;
}

bool HasEveryJoint(const BvhMapping& m, const Bvh& bvh) {
  for (const auto& name : m.segment_bone) {
    if (!bvh.FindJoint(name)) return false;
  }
  for (const auto& name : m.joint_centre) {
    if (!bvh.FindJoint(name)) return false;
  }
  return true;
}

// The cyclic permutation of axes that takes the file's up axis to +Z: p_W = C * p_file.
Matrix3d UpConversion(char up) {
  Matrix3d C;
  switch (up) {
    case 'x':
      C << 0, 1, 0, 0, 0, 1, 1, 0, 0;  // (y, z, x)
      break;
    case 'y':
      C << 0, 0, 1, 1, 0, 0, 0, 1, 0;  // (z, x, y)
      break;
    default:
      C.setIdentity();
      break;
  }
  return C;
}

Matrix3d ProjectToRotation(const Matrix3d& M) {
  const Eigen::JacobiSVD<Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d U = svd.matrixU();
  if ((U * svd.matrixV().transpose()).determinant() < 0.0) U.col(2) *= -1.0;
  return U * svd.matrixV().transpose();
}

// v without its component along unit u, normalised; `fallback` when that is degenerate.
Vector3d Orthogonal(const Vector3d& v, const Vector3d& u, const Vector3d& fallback) {
  const Vector3d w = v - v.dot(u) * u;
  if (w.norm() > 1e-6 * std::max(1.0, v.norm())) return w.normalized();
  const Vector3d f = fallback - fallback.dot(u) * u;
  if (f.norm() > 1e-9) return f.normalized();
  return u.unitOrthogonal();
}

Vector3d Normalized(const Vector3d& v, const Vector3d& fallback) {
  return v.norm() > 1e-9 ? v.normalized() : fallback;
}

// Columns x, y = z cross x, z.
Matrix3d Axes(const Vector3d& x, const Vector3d& z) {
  Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

// ---------------------------------------------------------------------------------------------
// Rest geometry

// The BVH joints a mapping names, its unit and its axes.
struct Rig {
  std::array<int, kSegmentCount> bone{};
  std::array<int, kJointCount> centre{};
  double mm_per_unit = 1.0;
  Matrix3d C = Matrix3d::Identity();  // file axes to the Z-up world: p_W = C p_file
};

struct EndPoint {
  int joint;     // the BVH joint it is, or whose End Site it is
  int end_site;  // -1 for the joint itself
};

bool IsDescendant(const Bvh& bvh, int k, int ancestor) {
  for (int p = bvh.joints[static_cast<std::size_t>(k)].parent; p >= 0;
       p = bvh.joints[static_cast<std::size_t>(p)].parent) {
    if (p == ancestor) return true;
  }
  return false;
}

// The end points under joint b: its descendant joints and every End Site of b and below.
std::vector<EndPoint> SubtreeEnds(const Bvh& bvh, int b) {
  std::vector<EndPoint> out;
  for (int k = 0; k < static_cast<int>(bvh.joints.size()); ++k) {
    if (k != b && !IsDescendant(bvh, k, b)) continue;
    if (k != b) out.push_back({k, -1});
    const auto sites = bvh.joints[static_cast<std::size_t>(k)].end_sites.size();
    for (int e = 0; e < static_cast<int>(sites); ++e) out.push_back({k, e});
  }
  return out;
}

bool IsEndSegment(std::size_t s) {
  return s == kHead || s == kRHand || s == kLHand || s == kRFoot || s == kLFoot;
}

// Averages over the rest samples (the zero pose, or every kept frame) of vectors in segment
// frames, in world axes and mm.
struct RestAverages {
  std::array<Vector3d, kJointCount> c_parent, c_child;    // joint centres
  std::array<Matrix3d, kSegmentCount> R_PS;               // pelvis-to-segment rotations
  std::array<std::vector<Vector3d>, kSegmentCount> ends;  // head, hands and feet: SubtreeEnds
};

RestAverages AverageRest(const Bvh& bvh, const Rig& rig, RestPose rest, int first) {
  RestAverages sum;
  for (auto& c : sum.c_parent) c.setZero();
  for (auto& c : sum.c_child) c.setZero();
  for (auto& R : sum.R_PS) R.setZero();
  std::array<std::vector<EndPoint>, kSegmentCount> ends;
  for (std::size_t s = 0; s < kSegmentCount; ++s) {
    if (!IsEndSegment(s)) continue;
    ends[s] = SubtreeEnds(bvh, rig.bone[s]);
    sum.ends[s].assign(ends[s].size(), Vector3d::Zero());
  }
  int samples = 0;
  auto accumulate = [&](const BvhPose& pose) {
    auto in_frame = [&](int b, const Vector3d& p) {
      const auto i = static_cast<std::size_t>(b);
      return Vector3d(pose.R_WJ[i].transpose() * (p - pose.p_WJ[i]));
    };
    for (std::size_t j = 0; j < kJointCount; ++j) {
      const Vector3d& p = pose.p_WJ[static_cast<std::size_t>(rig.centre[j])];
      sum.c_parent[j] += in_frame(rig.bone[kParentOf[j]], p);
      sum.c_child[j] += in_frame(rig.bone[kChildOf[j]], p);
    }
    const Matrix3d& R_WP = pose.R_WJ[static_cast<std::size_t>(rig.bone[kPelvis])];
    for (std::size_t s = 0; s < kSegmentCount; ++s) {
      sum.R_PS[s] += R_WP.transpose() * pose.R_WJ[static_cast<std::size_t>(rig.bone[s])];
      for (std::size_t e = 0; e < ends[s].size(); ++e) {
        const auto k = static_cast<std::size_t>(ends[s][e].joint);
        Vector3d p = pose.p_WJ[k];
        if (ends[s][e].end_site >= 0) {
          const auto site = static_cast<std::size_t>(ends[s][e].end_site);
          p += pose.R_WJ[k] * (rig.mm_per_unit * bvh.joints[k].end_sites[site]);
        }
        sum.ends[s][e] += in_frame(rig.bone[s], p);
      }
    }
    ++samples;
  };
  if (rest == RestPose::kZero) {
    accumulate(ZeroPose(bvh, rig.mm_per_unit));
  } else {
    for (int f = first; f < bvh.frame_count; ++f) {
      accumulate(ForwardKinematics(bvh, f, rig.mm_per_unit));
    }
  }
  const double inv = 1.0 / samples;
  for (auto& c : sum.c_parent) c = rig.C * (inv * c);
  for (auto& c : sum.c_child) c = rig.C * (inv * c);
  for (auto& R : sum.R_PS) R = rig.C * ProjectToRotation(R) * rig.C.transpose();
  for (auto& ends_of : sum.ends) {
    for (auto& e : ends_of) e = rig.C * (inv * e);
  }
  return sum;
}

// A direction in segment a's frame, expressed in segment b's (by the mean rotations).
Vector3d Transport(const RestAverages& avg, const Vector3d& v, std::size_t a, std::size_t b) {
  return avg.R_PS[b].transpose() * (avg.R_PS[a] * v);
}

// The farthest end point of an end segment from its bone's origin; zero when it has none.
Vector3d FarEnd(const RestAverages& avg, std::size_t s) {
  Vector3d best = Vector3d::Zero();
  for (const Vector3d& e : avg.ends[s]) {
    if (e.norm() > best.norm()) best = e;
  }
  return best;
}

void SetSpan(SegmentRest& rest, const Vector3d& proximal, const Vector3d& distal) {
  rest.p_proximal = proximal;
  rest.p_distal = distal;
  rest.length_mm = (distal - proximal).norm();
}

// Pelvis: up from the hips' midpoint to the root joint, left from the right hip to the left.
// Chest: up from the root joint to the neck, left from the right shoulder to the left.
void SetTrunk(const RestAverages& avg, std::array<SegmentRest, kSegmentCount>& rest) {
  const Vector3d hl = avg.c_parent[kLHip];
  const Vector3d hr = avg.c_parent[kRHip];
  const Vector3d mid = 0.5 * (hl + hr);
  SetSpan(rest[kPelvis], mid, avg.c_parent[kRoot]);
  Vector3d z = Normalized(avg.c_parent[kRoot] - mid, Vector3d::UnitZ());
  Vector3d y = Orthogonal(hl - hr, z, Vector3d::UnitY());
  rest[kPelvis].R_SA = Axes(y.cross(z), z);

  SetSpan(rest[kChest], avg.c_child[kRoot], avg.c_parent[kNeck]);
  z = Normalized(avg.c_parent[kNeck] - avg.c_child[kRoot], Vector3d::UnitZ());
  y = Orthogonal(avg.c_parent[kLShoulder] - avg.c_parent[kRShoulder], z,
                 Transport(avg, rest[kPelvis].R_SA.col(1), kPelvis, kChest));
  rest[kChest].R_SA = Axes(y.cross(z), z);
}

// Head: up along its BVH end when that is long enough (CMU), else from the neck joint to the
// head bone (Bandai, whose head End Site is at the head joint), else the chest's up.
void SetHead(const RestAverages& avg, std::array<SegmentRest, kSegmentCount>& rest) {
  const Vector3d end = FarEnd(avg, kHead);
  const Vector3d neck = avg.c_child[kNeck];
  SetSpan(rest[kHead], neck, end.norm() > 0.0 ? end : neck);
  Vector3d z = Transport(avg, rest[kChest].R_SA.col(2), kChest, kHead);
  if (end.norm() > 50.0) {
    z = end.normalized();
  } else if (neck.norm() > 30.0) {
    z = (-neck).normalized();
  }
  const Vector3d forward = Transport(avg, rest[kChest].R_SA.col(0), kChest, kHead);
  rest[kHead].R_SA = Axes(Orthogonal(forward, z, Vector3d::UnitX()), z);
}

// Limbs: up toward the proximal joint, forward as the chest's (arms) or pelvis's (legs).
void SetLimbs(const RestAverages& avg, std::array<SegmentRest, kSegmentCount>& rest) {
  struct Limb {
    std::size_t segment, proximal, distal, trunk;
  };
  for (const Limb& l :
       {Limb{kRUpperArm, kRShoulder, kRElbow, kChest}, Limb{kRLowerArm, kRElbow, kRWrist, kChest},
        Limb{kLUpperArm, kLShoulder, kLElbow, kChest}, Limb{kLLowerArm, kLElbow, kLWrist, kChest},
        Limb{kRUpperLeg, kRHip, kRKnee, kPelvis}, Limb{kRLowerLeg, kRKnee, kRAnkle, kPelvis},
        Limb{kLUpperLeg, kLHip, kLKnee, kPelvis}, Limb{kLLowerLeg, kLKnee, kLAnkle, kPelvis}}) {
    const Vector3d p = avg.c_child[l.proximal];
    const Vector3d d = avg.c_parent[l.distal];
    SetSpan(rest[l.segment], p, d);
    const Vector3d z = Normalized(p - d, -Vector3d::UnitZ());
    const Vector3d x = Transport(avg, rest[l.trunk].R_SA.col(0), l.trunk, l.segment);
    rest[l.segment].R_SA = Axes(Orthogonal(x, z, Vector3d::UnitX()), z);
  }
}

// Hands: along the BVH's fingers when they are long enough, else along the forearm; x toward
// the thumb (the end farthest off the axis), else the chest's forward, which is where the thumb
// points with the arms hanging or in a T-pose.
void SetHands(const RestAverages& avg, std::array<SegmentRest, kSegmentCount>& rest) {
  for (const auto [hand, forearm, wrist] :
       {std::array<std::size_t, 3>{kRHand, kRLowerArm, kRWrist},
        std::array<std::size_t, 3>{kLHand, kLLowerArm, kLWrist}}) {
    const Vector3d w = avg.c_child[wrist];
    const Vector3d end = FarEnd(avg, hand);
    SetSpan(rest[hand], w, end.norm() > 0.0 ? end : w);
    const Vector3d axis = (end - w).norm() > 50.0
                              ? Vector3d((end - w).normalized())
                              : Vector3d(-Transport(avg, rest[forearm].R_SA.col(2), forearm, hand));
    Vector3d thumb = Transport(avg, rest[kChest].R_SA.col(0), kChest, hand);
    double best = 10.0;  // mm off the axis, at least
    for (const Vector3d& e : avg.ends[hand]) {
      const Vector3d v = e - w;
      const double off = (v - v.dot(axis) * axis).norm();
      if (off > 0.4 * v.norm() && off > best) {
        best = off;
        thumb = v;
      }
    }
    rest[hand].R_SA = Axes(Orthogonal(thumb, -axis, Vector3d::UnitX()), -axis);
  }
}

// Feet: x toward the toes, z dorsal (the shank's up, made orthogonal to the foot).
void SetFeet(const RestAverages& avg, std::array<SegmentRest, kSegmentCount>& rest) {
  for (const auto [foot, shank, ankle] :
       {std::array<std::size_t, 3>{kRFoot, kRLowerLeg, kRAnkle},
        std::array<std::size_t, 3>{kLFoot, kLLowerLeg, kLAnkle}}) {
    const Vector3d a = avg.c_child[ankle];
    const Vector3d end = FarEnd(avg, foot);
    SetSpan(rest[foot], a, end.norm() > 0.0 ? end : a);
    const Vector3d up = Transport(avg, rest[shank].R_SA.col(2), shank, foot);
    const Vector3d x = (end - a).norm() > 30.0
                           ? Vector3d((end - a).normalized())
                           : Orthogonal(Transport(avg, rest[kPelvis].R_SA.col(0), kPelvis, foot),
                                        up, Vector3d::UnitX());
    const Vector3d z = Orthogonal(up, x, Vector3d::UnitZ());
    Matrix3d R;
    R.col(0) = x;
    R.col(1) = z.cross(x);
    R.col(2) = z;
    rest[foot].R_SA = R;
  }
}

// ---------------------------------------------------------------------------------------------
// Frames

double NominalRate(double frame_time_s) {
  const double r = 1.0 / frame_time_s;
  const double whole = std::round(r);
  return std::abs(r - whole) <= 1e-4 * r ? whole : r;
}

// The joints in an order where each joint's parent segment is placed before it (pelvis first).
std::array<std::size_t, kJointCount> TreeOrder() {
  std::array<std::size_t, kJointCount> order{};
  std::array<bool, kSegmentCount> placed{};
  placed[kPelvis] = true;
  std::array<bool, kJointCount> done{};
  std::size_t n = 0;
  while (n < kJointCount) {
    for (std::size_t j = 0; j < kJointCount; ++j) {
      if (!done[j] && placed[kParentOf[j]]) {
        order[n++] = j;
        done[j] = true;
        placed[kChildOf[j]] = true;
      }
    }
  }
  return order;
}

// One kept BVH frame, in the Z-up world, mm.
struct Sample {
  std::array<Matrix3d, kSegmentCount> R_WS;
  std::array<Vector3d, kSegmentCount> p_bone;  // the bones' own FK positions
  std::array<Vector3d, kJointCount> p_node;    // the joint centres' FK positions
};

std::vector<Sample> KeptSamples(const Bvh& bvh, const Rig& rig, int first) {
  std::vector<Sample> samples(static_cast<std::size_t>(bvh.frame_count - first));
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const BvhPose pose = ForwardKinematics(bvh, first + static_cast<int>(k), rig.mm_per_unit);
    Sample& s = samples[k];
    for (std::size_t i = 0; i < kSegmentCount; ++i) {
      const auto b = static_cast<std::size_t>(rig.bone[i]);
      s.R_WS[i] = rig.C * pose.R_WJ[b] * rig.C.transpose();
      s.p_bone[i] = rig.C * pose.p_WJ[b];
    }
    for (std::size_t j = 0; j < kJointCount; ++j) {
      s.p_node[j] = rig.C * pose.p_WJ[static_cast<std::size_t>(rig.centre[j])];
    }
  }
  return samples;
}

// The number of output frames: those at start + n / rate up to the last kept BVH frame, and
// within `seconds` when that is set.
int OutputFrames(const PerformerMotion& m, int kept, const MotionOptions& options) {
  const double t_last = (kept - 1) / m.bvh_rate_hz;
  if (options.start_s > t_last + 1e-9) {
    throw std::invalid_argument("the start time " + std::to_string(options.start_s) +
                                " s is after the last BVH frame (" + std::to_string(t_last) +
                                " s)");
  }
  auto frames =
      static_cast<long long>(std::floor((t_last - options.start_s) * m.rate_hz + 1e-6)) + 1;
  if (options.seconds > 0.0) {
    frames =
        std::min(frames, static_cast<long long>(std::ceil(options.seconds * m.rate_hz - 1e-6)));
  }
  if (frames < 1) throw std::invalid_argument("the time window holds no frame");
  if (frames > 50000000) throw std::invalid_argument("too many output frames");
  return static_cast<int>(frames);
}

// Output frame n: slerp and lerp between the two BVH frames around its time, then (rigid
// model) the positions rebuilt down the tree from the pelvis.
void FillFrame(const std::vector<Sample>& samples, std::size_t n, const MotionOptions& options,
               const std::array<std::size_t, kJointCount>& order, PerformerMotion& m) {
  const auto kept = static_cast<long long>(samples.size());
  // Position in BVH frames: exact integers when the rates agree and the start is on a frame.
  const double x = m.rate_hz == m.bvh_rate_hz
                       ? options.start_s * m.bvh_rate_hz + static_cast<double>(n)
                       : (options.start_s + static_cast<double>(n) / m.rate_hz) * m.bvh_rate_hz;
  auto k0 = static_cast<long long>(std::floor(x + 1e-9));
  double u = x - static_cast<double>(k0);
  if (u < 1e-9) u = 0.0;
  if (k0 >= kept - 1) {
    k0 = kept - 1;
    u = 0.0;
  }
  const Sample& a = samples[static_cast<std::size_t>(k0)];
  const Sample& b = samples[static_cast<std::size_t>(std::min(k0 + 1, kept - 1))];
  Matrix3d* R = &m.R_WS[n * kSegmentCount];
  Vector3d* p = &m.p_WS[n * kSegmentCount];
  Vector3d* J = &m.p_WJ[n * kJointCount];
  for (std::size_t s = 0; s < kSegmentCount; ++s) {
    if (u == 0.0) {
      R[s] = a.R_WS[s];
      p[s] = a.p_bone[s];
    } else {
      R[s] = Quaterniond(a.R_WS[s]).slerp(u, Quaterniond(b.R_WS[s])).toRotationMatrix();
      p[s] = (1.0 - u) * a.p_bone[s] + u * b.p_bone[s];
    }
  }
  if (options.joint_model == JointModel::kBvh) {
    for (std::size_t j = 0; j < kJointCount; ++j) {
      J[j] = u == 0.0 ? a.p_node[j] : Vector3d((1.0 - u) * a.p_node[j] + u * b.p_node[j]);
    }
    return;
  }
  for (const std::size_t j : order) {
    const std::size_t A = kParentOf[j];
    const std::size_t B = kChildOf[j];
    J[j] = R[A] * m.c_parent[j] + p[A];
    p[B] = J[j] - R[B] * m.c_child[j];
  }
}

}  // namespace

std::span<const BvhMapping> BuiltInBvhMappings() {
  static const std::vector<BvhMapping> kAll = [] {
    std::vector<BvhMapping> out;
    for (const BuiltIn& b : BuiltIns()) out.push_back(b.mapping);
    return out;
  }();
  return kAll;
}

std::optional<BvhMapping> FindBuiltInBvhMapping(std::string_view name) {
  for (const BuiltIn& b : BuiltIns()) {
    if (b.mapping.name == name) return b.mapping;
  }
  return std::nullopt;
}

std::optional<BvhMapping> DetectBvhMapping(const Bvh& bvh) {
  for (const BuiltIn& b : BuiltIns()) {
    if (bvh.FindJoint(b.signature) && HasEveryJoint(b.mapping, bvh)) return b.mapping;
  }
  return std::nullopt;
}

void CheckBvhMapping(const BvhMapping& mapping, const Bvh& bvh) {
  const std::string prefix = bvh.source + ": mapping " + mapping.name + ": ";
  if (!(mapping.mm_per_unit > 0.0 && std::isfinite(mapping.mm_per_unit))) {
    throw std::runtime_error(prefix + "the unit must be a positive number of mm");
  }
  if (mapping.up_axis != 'x' && mapping.up_axis != 'y' && mapping.up_axis != 'z') {
    throw std::runtime_error(prefix + "the up axis must be x, y or z");
  }
  for (std::size_t s = 0; s < kSegmentCount; ++s) {
    if (!bvh.FindJoint(mapping.segment_bone[s])) {
      throw std::runtime_error(prefix + "segment " + std::string(kSegmentNames[s]) +
                               ": no BVH joint '" + mapping.segment_bone[s] + "'");
    }
  }
  for (std::size_t j = 0; j < kJointCount; ++j) {
    if (!bvh.FindJoint(mapping.joint_centre[j])) {
      throw std::runtime_error(prefix + "joint " + std::string(kStandardJoints[j].name) +
                               ": no BVH joint '" + mapping.joint_centre[j] + "'");
    }
  }
  if (mapping.skip_frames >= bvh.frame_count) {
    throw std::runtime_error(prefix + "skipping " + std::to_string(mapping.skip_frames) +
                             " frames leaves none of the " + std::to_string(bvh.frame_count));
  }
}

bool IsSyntheticTPose(const Bvh& bvh) {
  if (bvh.frame_count < 2 || bvh.joints.empty()) return false;
  const auto f0 = bvh.frame(0);
  const auto f1 = bvh.frame(1);
  const BvhJoint& root = bvh.joints[0];
  int rotations = 0;
  int zeros = 0;
  for (const BvhJoint& j : bvh.joints) {
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      const auto i = static_cast<std::size_t>(j.first_channel) + c;
      if (j.channels[c] < BvhChannel::kXrotation) {
        if (&j == &root && f0[i] != f1[i]) return false;
        continue;
      }
      if (f0[i] != std::round(f0[i])) return false;
      ++rotations;
      zeros += f0[i] == 0.0 ? 1 : 0;
    }
  }
  return rotations > 0 && zeros >= 0.8 * rotations;
}

PerformerMotion MakePerformerMotion(const Bvh& bvh, const BvhMapping& mapping,
                                    const MotionOptions& options) {
  CheckBvhMapping(mapping, bvh);
  if (!(options.fps == 0.0 || (options.fps >= 1.0 && options.fps <= 10000.0))) {
    throw std::invalid_argument("fps must be in [1, 10000] (or 0 for the BVH's rate)");
  }
  if (!(options.start_s >= 0.0 && std::isfinite(options.start_s))) {
    throw std::invalid_argument("the start time must be >= 0 s");
  }
  if (!(options.seconds >= 0.0 && std::isfinite(options.seconds))) {
    throw std::invalid_argument("the duration must be >= 0 s");
  }
  PerformerMotion m;
  m.family = mapping.name;
  m.bvh_frames = bvh.frame_count;
  m.bvh_rate_hz = NominalRate(bvh.frame_time_s);
  m.joint_model = options.joint_model;
  if (mapping.skip_frames >= 0) {
    m.skipped_frames = mapping.skip_frames;
  } else if (IsSyntheticTPose(bvh)) {
    m.skipped_frames = 1;
    m.skipped_tpose = true;
  }
  if (bvh.frame_count - m.skipped_frames < 1) {
    throw std::runtime_error(bvh.source + ": the BVH has no motion frames");
  }

  Rig rig;
  for (std::size_t s = 0; s < kSegmentCount; ++s) {
    rig.bone[s] = *bvh.FindJoint(mapping.segment_bone[s]);
  }
  for (std::size_t j = 0; j < kJointCount; ++j) {
    rig.centre[j] = *bvh.FindJoint(mapping.joint_centre[j]);
  }
  rig.mm_per_unit = mapping.mm_per_unit;
  rig.C = UpConversion(mapping.up_axis);

  const RestAverages avg = AverageRest(bvh, rig, options.rest, m.skipped_frames);
  m.c_parent = avg.c_parent;
  m.c_child = avg.c_child;
  SetTrunk(avg, m.rest);
  SetHead(avg, m.rest);
  SetLimbs(avg, m.rest);
  SetHands(avg, m.rest);
  SetFeet(avg, m.rest);

  const std::vector<Sample> samples = KeptSamples(bvh, rig, m.skipped_frames);
  const bool same_rate =
      options.fps == 0.0 || std::abs(options.fps - m.bvh_rate_hz) <= 1e-9 * m.bvh_rate_hz;
  m.rate_hz = same_rate ? m.bvh_rate_hz : options.fps;
  m.frame_count = OutputFrames(m, static_cast<int>(samples.size()), options);
  const auto frames = static_cast<std::size_t>(m.frame_count);
  m.R_WS.resize(frames * kSegmentCount);
  m.p_WS.resize(frames * kSegmentCount);
  m.p_WJ.resize(frames * kJointCount);
  const auto order = TreeOrder();
  for (std::size_t n = 0; n < frames; ++n) FillFrame(samples, n, options, order, m);
  return m;
}

// ---------------------------------------------------------------------------------------------
// Markers

namespace {

// Candidate positions of n markers of segment s, in its anatomical axes relative to the
// segment's anatomical origin; returned in the segment's frame.
std::vector<Vector3d> DrawPlacement(std::size_t s, int n, const PerformerMotion& motion,
                                    std::mt19937_64& rng) {
  using internal::Uniform;
  const SegmentRest& r = motion.rest[s];
  std::vector<Vector3d> out;
  const double two_pi = 2.0 * std::numbers::pi;
  // A random order, so that angle and position along the segment are not tied together.
  std::vector<int> perm(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) perm[static_cast<std::size_t>(i)] = i;
  for (int i = n - 1; i > 0; --i) {
    std::swap(perm[static_cast<std::size_t>(i)],
              perm[static_cast<std::size_t>(internal::UniformInt(rng, 0, i))]);
  }
  auto to_segment = [&](const Vector3d& origin, const Vector3d& q) {
    out.push_back(origin + r.R_SA * q);
  };
  const double nd = n;
  const std::string_view name = kSegmentNames[s];
  if (name.ends_with("_arm") || name.ends_with("_leg")) {
    double lo = 38;
    double hi = 50;
    if (name.ends_with("upper_leg")) {
      lo = 45;
      hi = 65;
    } else if (name.ends_with("lower_arm")) {
      lo = 32;
      hi = 42;
    }
    const double length = r.length_mm > 1.0 ? r.length_mm : 300.0;
    const double theta0 = Uniform(rng, 0.0, two_pi);
    for (int k = 0; k < n; ++k) {
      const double along = 0.25 + 0.5 * (k + Uniform(rng, 0.2, 0.8)) / nd;
      const double theta =
          theta0 + two_pi * perm[static_cast<std::size_t>(k)] / nd + Uniform(rng, -0.25, 0.25);
      const double radius = Uniform(rng, lo, hi);
      to_segment(r.p_proximal,
                 Vector3d(radius * std::cos(theta), radius * std::sin(theta), -along * length));
    }
  } else if (s == kPelvis) {
    const double half_width = 0.5 * (motion.c_parent[kLHip] - motion.c_parent[kRHip]).norm();
    for (int k = 0; k < n; ++k) {
      const double phi = std::numbers::pi / nd + two_pi * k / nd + Uniform(rng, -0.15, 0.15);
      to_segment(r.p_proximal, Vector3d(Uniform(rng, 80, 100) * std::cos(phi),
                                        (half_width + Uniform(rng, 30, 50)) * std::sin(phi),
                                        Uniform(rng, 40, 80)));
    }
  } else if (s == kChest) {
    // Relative to the midpoint of the shoulders, heights bounded by the chest's own size.
    const Vector3d ls = motion.c_parent[kLShoulder];
    const Vector3d rs = motion.c_parent[kRShoulder];
    const Vector3d mid = 0.5 * (ls + rs);
    const Matrix3d& A = r.R_SA;
    const double sw = 0.5 * (ls - rs).norm();
    const double h = std::max(60.0, A.col(2).dot(mid - r.p_proximal));  // above the root joint
    const double neck = A.col(2).dot(r.p_distal - mid);  // neck joint above the shoulders
    const double df = std::clamp(0.55 * sw, 70.0, 120.0);
    const double db = std::clamp(0.45 * sw, 60.0, 100.0);
    const std::array<Vector3d, 6> landmarks = {
        Vector3d(df, 0, -30),                                       // jugular notch (CLAV)
        Vector3d(-db, 0, std::min(30.0, neck - 10.0)),              // C7
        Vector3d(df + 10, 0, -std::min(160.0, 0.75 * h)),           // xiphoid (STRN)
        Vector3d(-db + 10, -0.45 * sw, -std::min(110.0, 0.5 * h)),  // right scapula (RBAC)
        Vector3d(-db, 0, -std::min(200.0, 0.9 * h)),                // T10
        Vector3d(-db + 10, 0.45 * sw, -std::min(60.0, 0.3 * h)),    // left scapula
    };
    for (int k = 0; k < n; ++k) {
      Vector3d q;
      if (k < static_cast<int>(landmarks.size())) {
        q = landmarks[static_cast<std::size_t>(k)];
      } else {
        const double phi = Uniform(rng, 0.0, two_pi);
        q = Vector3d(df * std::cos(phi), 0.8 * sw * std::sin(phi), -Uniform(rng, 0.0, 0.8) * h);
      }
      q += Vector3d(Uniform(rng, -5, 5), Uniform(rng, -5, 5), Uniform(rng, -5, 5));
      to_segment(mid, q);
    }
  } else if (s == kHead) {
    for (int k = 0; k < n; ++k) {
      Vector3d q;
      if (k < 4 || n <= 4) {
        const double m = std::min(nd, 4.0);
        const double phi = std::numbers::pi / m + two_pi * (k % 4) / m + Uniform(rng, -0.15, 0.15);
        q = Vector3d(100 * std::cos(phi), 80 * std::sin(phi), 75 + Uniform(rng, -10, 10));
      } else {
        const double phi = Uniform(rng, 0.0, two_pi);
        const double tilt = Uniform(rng, 0.2, 0.9);  // from the top
        q = Vector3d(95 * std::sin(tilt) * std::cos(phi), 80 * std::sin(tilt) * std::sin(phi),
                     60 + 95 * std::cos(tilt));
      }
      to_segment(Vector3d::Zero(), q);
    }
  } else {
    // Hands (z toward the wrist, x toward the thumb, dorsum lateral) and feet (x toward the
    // toes, z dorsal), on bony landmarks spread as widely as the segment allows, since a small
    // spread makes the pose (and every joint centre taken from it) sensitive to skin motion:
    // hand - the back of the wrist on the radial and the ulnar side, the 2nd and the 5th
    // knuckles; foot - the heel, the 5th and the 1st metatarsal heads, the instep.
    const bool hand = name.ends_with("hand");
    const double length = std::max(r.length_mm, hand ? 90.0 : 120.0);
    const double side = name.starts_with("l_") ? 1.0 : -1.0;
    const std::array<Vector3d, 4> hand_marks = {Vector3d(30, 20, -15), Vector3d(-30, 20, -20),
                                                Vector3d(12, 15, -0.55 * length),
                                                Vector3d(-25, 15, -0.45 * length)};
    const std::array<Vector3d, 4> foot_marks = {
        Vector3d(-55, 0, -40), Vector3d(0.65 * length, 40, -40), Vector3d(0.8 * length, -35, -30),
        Vector3d(0.35 * length, 0, 10)};
    for (int k = 0; k < n; ++k) {
      const auto i = static_cast<std::size_t>(perm[static_cast<std::size_t>(k)] % 4);
      Vector3d q = hand ? hand_marks[i] : foot_marks[i];
      if (k >= 4) q *= 0.5 + 0.1 * (k - 3);  // more than four: in between, nearer the joint
      q += Vector3d(Uniform(rng, -5, 5), Uniform(rng, -5, 5), Uniform(rng, -5, 5));
      to_segment(r.p_proximal, Vector3d(q.x(), side * q.y(), q.z()));
    }
  }
  return out;
}

double MinDistance(const std::vector<Vector3d>& points) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      best = std::min(best, (points[i] - points[j]).norm());
    }
  }
  return best;
}

}  // namespace

std::vector<MarkerAttachment> AttachMarkers(const MarkerSet& markers, const PerformerMotion& motion,
                                            std::uint64_t seed) {
  const auto& keys = markers.markers();
  std::vector<MarkerAttachment> out(keys.size());
  std::vector<std::size_t> standard(markers.segments().size());
  for (std::size_t s = 0; s < markers.segments().size(); ++s) {
    const std::size_t index = SegmentIndex(markers.segments()[s].name);
    if (index == kSegmentCount) {
      throw std::invalid_argument("segment '" + markers.segments()[s].name +
                                  "' is not a segment of the standard model");
    }
    standard[s] = index;
  }
  // Markers on one segment, grouped per standard segment; shared markers at their joint.
  std::array<std::vector<std::size_t>, kSegmentCount> own;
  for (std::size_t m = 0; m < keys.size(); ++m) {
    const auto& owners = markers.marker_segments()[m];
    if (owners.size() == 1) {
      own[standard[static_cast<std::size_t>(owners[0])]].push_back(m);
      continue;
    }
    const std::size_t a = standard[static_cast<std::size_t>(owners[0])];
    const std::size_t b = standard[static_cast<std::size_t>(owners[1])];
    bool found = false;
    for (std::size_t j = 0; j < kJointCount && !found; ++j) {
      const std::size_t parent = kParentOf[j];
      const std::size_t child = kChildOf[j];
      if ((parent == a && child == b) || (parent == b && child == a)) {
        out[m] = {child, motion.c_child[j]};
        found = true;
      }
    }
    if (!found || owners.size() > 2) {
      throw std::invalid_argument("marker " + keys[m].ToString() +
                                  " is shared by segments that no joint connects");
    }
  }
  std::mt19937_64 rng = internal::Stream(seed, 1);
  constexpr double kWanted = 60.0;  // mm between the markers of one segment
  for (std::size_t s = 0; s < kSegmentCount; ++s) {
    const auto& members = own[s];
    if (members.empty()) continue;
    const int n = static_cast<int>(members.size());
    std::vector<Vector3d> best;
    double best_distance = -1.0;
    for (int attempt = 0; attempt < 50; ++attempt) {
      std::vector<Vector3d> trial = DrawPlacement(s, n, motion, rng);
      const double d = n > 1 ? MinDistance(trial) : kWanted;
      if (d > best_distance) {
        best = std::move(trial);
        best_distance = d;
      }
      if (best_distance >= kWanted) break;
    }
    for (int k = 0; k < n; ++k) {
      out[members[static_cast<std::size_t>(k)]] = {s, best[static_cast<std::size_t>(k)]};
    }
  }
  return out;
}

SynthRecording RenderMarkers(const PerformerMotion& motion, const MarkerSet& markers,
                             std::span<const MarkerAttachment> attachments,
                             const RenderOptions& options) {
  const auto& keys = markers.markers();
  if (attachments.size() != keys.size()) {
    throw std::invalid_argument("one attachment per marker is needed");
  }
  if (!(options.noise_mm >= 0.0 && options.noise_mm <= 100.0)) {
    throw std::invalid_argument("noise must be in [0, 100] mm");
  }
  if (!(options.skin_mm >= 0.0 && options.skin_mm <= 100.0)) {
    throw std::invalid_argument("skin motion must be in [0, 100] mm");
  }
  SynthRecording out;
  // Point order: the marker set's, or by id when every marker is numeric (point index == id for
  // a PhaseSpace-style set), as the procedural performer does.
  std::vector<int>& order = out.marker_of_point;
  order.resize(keys.size());
  for (std::size_t m = 0; m < keys.size(); ++m) order[m] = static_cast<int>(m);
  if (std::all_of(keys.begin(), keys.end(), [](const MarkerKey& k) { return k.id.has_value(); })) {
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return *keys[static_cast<std::size_t>(a)].id < *keys[static_cast<std::size_t>(b)].id;
    });
  }
  const std::size_t points = keys.size();
  const int frames = motion.frame_count;
  out.measured.rate_hz = motion.rate_hz;
  out.measured.first_frame = 1;
  for (int m : order) out.measured.labels.push_back(keys[static_cast<std::size_t>(m)].ToString());
  out.measured.Allocate(frames);
  out.truth.resize(static_cast<std::size_t>(frames) * points);

  // Skin motion: per point and axis, three sinusoids of equal amplitude (variance 3 a^2 / 2).
  struct Wave {
    double amplitude, omega, phase;
  };
  std::mt19937_64 skin_rng = internal::Stream(options.seed, 2);
  std::vector<std::array<Wave, 9>> skin(points);
  const double amplitude = options.skin_mm * std::sqrt(2.0 / 3.0);
  for (auto& waves : skin) {
    for (Wave& w : waves) {
      w.amplitude = amplitude;
      w.omega = 2.0 * std::numbers::pi * internal::Uniform(skin_rng, 0.1, 1.0);
      w.phase = internal::Uniform(skin_rng, 0.0, 2.0 * std::numbers::pi);
    }
  }
  std::mt19937_64 noise_rng = internal::Stream(options.seed, 3);
  internal::Normal normal;
  for (int f = 0; f < frames; ++f) {
    const double t = f / motion.rate_hz;
    for (std::size_t p = 0; p < points; ++p) {
      const MarkerAttachment& a = attachments[static_cast<std::size_t>(order[p])];
      const Matrix3d& R = motion.R(f, a.segment);
      const Vector3d& o = motion.p(f, a.segment);
      const Vector3d truth = R * a.p_SM + o;
      Vector3d offset = Vector3d::Zero();
      if (options.skin_mm > 0.0) {
        for (int axis = 0; axis < 3; ++axis) {
          for (int k = 0; k < 3; ++k) {
            const Wave& w = skin[p][static_cast<std::size_t>(axis * 3 + k)];
            offset[axis] += w.amplitude * std::sin(w.omega * t + w.phase);
          }
        }
      }
      Vector3d measured = R * (a.p_SM + offset) + o;
      for (int axis = 0; axis < 3; ++axis) {
        const double e = normal(noise_rng);  // drawn for every sample, occluded or not
        measured[axis] += options.noise_mm * e;
      }
      const std::size_t i = static_cast<std::size_t>(f) * points + p;
      out.truth[i] = truth;
      float* mp = out.measured.position(f, static_cast<int>(p));
      for (int axis = 0; axis < 3; ++axis) mp[axis] = static_cast<float>(measured[axis]);
      out.measured.residual[i] = static_cast<float>(std::max(0.1, options.noise_mm));
    }
  }

  out.gaps = PlanOcclusion(markers, frames, motion.rate_hz, options.occlusion, options.seed,
                           options.occlusion_options);
  std::vector<int> point_of_marker(points);
  for (std::size_t p = 0; p < points; ++p)
    point_of_marker[static_cast<std::size_t>(order[p])] = static_cast<int>(p);
  std::vector<char> frame_hit(static_cast<std::size_t>(frames), 0);
  for (const OcclusionGap& g : out.gaps) {
    for (int f = g.start_frame; f < g.end_frame(); ++f) {
      frame_hit[static_cast<std::size_t>(f)] = 1;
      for (int m : g.markers) {
        const int p = point_of_marker[static_cast<std::size_t>(m)];
        out.measured.residual[static_cast<std::size_t>(f) * points + static_cast<std::size_t>(p)] =
            -1.0F;
        float* xyz = out.measured.position(f, p);
        xyz[0] = xyz[1] = xyz[2] = 0.0F;
      }
    }
  }
  if (frames > 0) {
    out.occluded_frame_fraction =
        static_cast<double>(std::count(frame_hit.begin(), frame_hit.end(), 1)) / frames;
  }
  return out;
}

}  // namespace skel::synth
