// A synthetic performer driven by real BVH motion, with exact ground truth for joint centres.
//
// Three steps, each usable alone:
//
// 1. A mapping (BvhMapping) names, for the project's 15 segments and 14 joints (DESIGN
//    section 4), the BVH joint each segment rides on (its bone) and the BVH joint that is each
//    joint centre, with the file's unit and up axis. Built-in tables cover the three skeleton
//    families of ../shared/data/bvh (CMU MotionBuilder-friendly 2010 and 2008, CMU
//    3dsMax-friendly, Bandai Namco dataset-1) and are detected from the joint names; other
//    skeletons take a TOML mapping (daemon/config/bvh_mapping_loader.h).
//
// 2. MakePerformerMotion turns the BVH into the poses X_WS = (R_WS, p_WS) of the 15 segments and
//    the positions p_WJ of the 14 joint centres, at the output rate, in a Z-up world in mm.
//    Segment S takes its orientation from the full forward kinematics of its bone, so spine,
//    neck and clavicle rotations in between still shape it. Positions depend on the joint model:
//    - kRigid (default): the joints are exact ball joints. Every joint j between parent A and
//      child B has fixed centres c_A (in A's frame) and c_B (in B's frame), from the rest
//      geometry below. The pelvis is placed at its bone's position; down the tree,
//        p_WB = R_WA c_A + p_WA - R_WB c_B,
//      so the joint centre R_WA c_A + p_WA == R_WB c_B + p_WB in every frame (to rounding),
//      and that point is the true joint position.
//    - kBvh: every segment sits at its bone's own FK position and the true joint is the FK
//      position of its BVH joint. Realistic: spine and clavicle motion move the centre within
//      each segment, so no segment pair has a fixed centre.
//    Rest geometry (RestPose): c_A = R_WA^T (p_j - p_WA) in the rest configuration.
//    - kMean (default): the average of that vector over every kept BVH frame, i.e. the
//      best-fitting fixed centre. Where no rotating BVH joint lies between the bone and the joint
//      (knee in the thigh's frame, hip in the pelvis's frame, ...) it equals the OFFSET chain
//      exactly, in every frame.
//    - kZero: the zero-rotation pose, where every frame is aligned with the world. Exact for
//      CMU (whose clavicle and hip-offset joints never rotate), but in the Bandai files the
//      clavicle joints carry large constant rotations, so the zero pose puts the shoulders 5 cm
//      from the midline at different heights.
//    Axes: the BVH's up axis becomes +Z by a cyclic permutation of axes (a Y-up file's +Z
//    becomes +X, +X becomes +Y), units become mm.
//    Resampling to another rate: segment rotations by quaternion slerp, positions linearly,
//    between the BVH frames (none when the rate is the BVH's own). A synthetic T-pose in frame 0
//    (the cgspeed CMU conversions add one) is detected and skipped.
//
// 3. AttachMarkers places every marker of a marker set rigidly in its segment's frame at a
//    plausible skin position; RenderMarkers then writes the recording: true positions, plus
//    seeded skin motion and measurement noise, minus seeded occlusion gaps.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/io/c3d.h"
#include "core/markerset/markerset.h"
#include "core/synth/bvh.h"
#include "core/synth/occlusion.h"

namespace skel::synth {

inline constexpr std::size_t kSegmentCount = kSegmentNames.size();  // 15
inline constexpr std::size_t kJointCount = kStandardJoints.size();  // 14

// ---------------------------------------------------------------------------------------------
// Mapping

struct BvhMapping {
  std::string name;          // "cmu-mb-2010", "cmu-mb-2008", "cmu-max", "bandai-namco", or own
  double mm_per_unit = 1.0;  // millimetres per file unit
  char up_axis = 'y';        // the file's up axis: 'x', 'y' or 'z'
  // Per segment (indexed like kSegmentNames): the BVH joint whose frame it rides on.
  std::array<std::string, kSegmentCount> segment_bone;
  // Per joint (indexed like kStandardJoints): the BVH joint at the joint centre.
  std::array<std::string, kJointCount> joint_centre;
  // Leading BVH frames to drop; -1: drop frame 0 when it is a synthetic T-pose (see
  // IsSyntheticTPose).
  int skip_frames = -1;
};

// The built-in tables, in detection order.
std::span<const BvhMapping> BuiltInBvhMappings();
// The built-in mapping named `name`, or nullopt.
std::optional<BvhMapping> FindBuiltInBvhMapping(std::string_view name);
// The first built-in mapping whose every BVH joint (and family signature joint: the finger joint
// that tells the 2010 and 2008 CMU releases apart) exists in the file; nullopt when none fits.
std::optional<BvhMapping> DetectBvhMapping(const Bvh& bvh);
// Throws std::runtime_error ("SOURCE: mapping NAME: segment pelvis: no BVH joint 'Hips'") when a
// named BVH joint is missing, or when the unit or up axis is invalid.
void CheckBvhMapping(const BvhMapping& mapping, const Bvh& bvh);

// Whether frame 0 looks like the cgspeed synthetic T-pose: there is a frame 1, the root's
// position channels repeat frame 1's exactly, and every rotation value is a whole number of
// degrees, at least 80 % of them zero.
bool IsSyntheticTPose(const Bvh& bvh);

// ---------------------------------------------------------------------------------------------
// Motion

enum class JointModel { kRigid, kBvh };
enum class RestPose { kMean, kZero };

struct MotionOptions {
  double fps = 0.0;      // output rate; 0: the BVH's own (rounded to whole Hz within 0.01 %)
  double start_s = 0.0;  // window start, seconds after the first kept BVH frame
  double seconds = 0.0;  // window length; 0: to the last BVH frame
  JointModel joint_model = JointModel::kRigid;
  RestPose rest = RestPose::kMean;
};

// The rest geometry of one segment in its own frame S (mm), from the BVH.
struct SegmentRest {
  Eigen::Vector3d p_proximal = Eigen::Vector3d::Zero();  // the joint to its parent; pelvis: the
                                                         // midpoint of the hips
  Eigen::Vector3d p_distal = Eigen::Vector3d::Zero();    // the joint to its (first) child, or
                                                         // the BVH end for head, hands, feet;
                                                         // pelvis: the root joint
  double length_mm = 0.0;  // |p_distal - p_proximal|; 0 when the BVH has no end (Bandai hands)
  // Anatomical axes in S, as columns: x forward (feet: toward the toes), y left, z up (limbs
  // and hands: toward the proximal joint; feet: dorsal), as in standing with the arms hanging.
  Eigen::Matrix3d R_SA = Eigen::Matrix3d::Identity();
};

struct PerformerMotion {
  std::string family;          // the mapping's name
  double bvh_rate_hz = 0.0;    // nominal rate of the BVH
  int bvh_frames = 0;          // in the file
  int skipped_frames = 0;      // dropped at the start
  bool skipped_tpose = false;  // the dropped frame was a detected synthetic T-pose
  double rate_hz = 0.0;        // output rate
  int frame_count = 0;         // output frames
  JointModel joint_model = JointModel::kRigid;
  std::array<SegmentRest, kSegmentCount> rest;
  // Rigid model: centre of joint j in its parent's and its child's frame (mm).
  std::array<Eigen::Vector3d, kJointCount> c_parent, c_child;
  // Frame-major: [frame * kSegmentCount + segment], [frame * kJointCount + joint].
  std::vector<Eigen::Matrix3d> R_WS;
  std::vector<Eigen::Vector3d> p_WS;
  std::vector<Eigen::Vector3d> p_WJ;

  [[nodiscard]] const Eigen::Matrix3d& R(int frame, std::size_t segment) const {
    return R_WS[static_cast<std::size_t>(frame) * kSegmentCount + segment];
  }
  [[nodiscard]] const Eigen::Vector3d& p(int frame, std::size_t segment) const {
    return p_WS[static_cast<std::size_t>(frame) * kSegmentCount + segment];
  }
  [[nodiscard]] const Eigen::Vector3d& joint(int frame, std::size_t j) const {
    return p_WJ[static_cast<std::size_t>(frame) * kJointCount + j];
  }
};

// Throws std::runtime_error (one line) on a mapping that does not fit the file, and
// std::invalid_argument on options out of range or a window with no frame.
PerformerMotion MakePerformerMotion(const Bvh& bvh, const BvhMapping& mapping,
                                    const MotionOptions& options);

// ---------------------------------------------------------------------------------------------
// Markers

struct MarkerAttachment {
  std::size_t segment = 0;                         // index into kSegmentNames
  Eigen::Vector3d p_SM = Eigen::Vector3d::Zero();  // in the segment's frame, mm
};

// One attachment per marker of `markers` (MarkerSet::markers order). Placement, in each
// segment's anatomical axes (SegmentRest::R_SA):
// - limbs: around the long axis at the skin radius (thigh 45-65 mm, shank and upper arm
//   38-50 mm, forearm 32-42 mm), between 25 % and 75 % of the bone length, spread evenly in
//   angle and along the bone;
// - pelvis: on a ring 40-80 mm above the hip centres, reaching 40 mm beyond the hips sideways
//   and about 90 mm to the front and back: 3 markers are both ASIS and the sacrum, 4 the front
//   and back of both sides;
// - chest: jugular notch, C7, xiphoid, right scapula, T10, left scapula, then points around the
//   ribcage;
// - head: a band around the head (100 mm to the front and back, 80 mm to the sides) 75 mm above
//   the head bone's origin (the skull base in CMU), more markers over the top;
// - hands and feet: on the back of the hand and the dorsum of the foot, 18-28 mm above the bone
//   line, alternating sides, between 25 % and 75 % of the length (at least 90 mm for a hand,
//   120 mm for a foot);
// - a marker listed on two segments: exactly at their joint centre, riding on the child.
// Each segment's markers are redrawn (up to 50 times) until they are at least 60 mm apart, or
// as far apart as the segment allows (hands, small heads). Deterministic given the seed.
// Throws std::invalid_argument for a segment outside the standard model or a marker shared by
// two segments that no standard joint connects.
std::vector<MarkerAttachment> AttachMarkers(const MarkerSet& markers, const PerformerMotion& motion,
                                            std::uint64_t seed);

struct RenderOptions {
  double noise_mm = 1.0;  // white Gaussian measurement noise, SD per axis
  double skin_mm = 3.0;   // slow skin motion per marker, SD per axis (three sinusoids per axis,
                          // 0.1-1 Hz, random phases, in the segment's frame)
  OcclusionSpec occlusion;
  OcclusionOptions occlusion_options;
  std::uint64_t seed = 1;
};

struct SynthRecording {
  // Measured: skin motion and noise, occluded samples missing (residual -1, xyz 0). Labels are
  // the marker keys, in the marker set's order, or by id when every marker is numeric.
  io::PointRecording measured;
  // The same points without skin motion and noise, none missing: truth[frame * points + point]
  // (mm, world).
  std::vector<Eigen::Vector3d> truth;
  std::vector<int> marker_of_point;  // MarkerSet::markers index of each point
  std::vector<OcclusionGap> gaps;
  double occluded_frame_fraction = 0.0;  // frames with at least one missing sample
};

// Throws std::invalid_argument on options out of range (and what PlanOcclusion throws).
SynthRecording RenderMarkers(const PerformerMotion& motion, const MarkerSet& markers,
                             std::span<const MarkerAttachment> attachments,
                             const RenderOptions& options);

}  // namespace skel::synth
