// BVH motion files (Biovision Hierarchy): a joint tree with rest offsets and per-joint channels,
// then one line of channel values per frame.
//
// Format, as read here:
//   HIERARCHY
//   ROOT <name>            (exactly one root; a name may contain spaces)
//   {
//     OFFSET x y z         (in the parent's frame, file units)
//     CHANNELS n c1 .. cn  (c = Xposition|Yposition|Zposition|Xrotation|Yrotation|Zrotation, any
//                           order, any count from 0 to 6, each at most once)
//     JOINT <name> { ... } (any number of children)
//     End Site { OFFSET x y z }
//   }
//   MOTION
//   Frames: N
//   Frame Time: T          (seconds; "Frames:" and "Frame Time:" may be followed by spaces or TABs)
//   N lines of values, one frame per line, each with exactly the total channel count.
// Line endings may be LF or CRLF; a UTF-8 byte order mark is skipped.
//
// Kinematics (what the channels mean):
// - Rotation channels are in degrees and compose in the order they are listed: "Zrotation
//   Xrotation Yrotation" means R = Rz(z) * Rx(x) * Ry(y), acting on column vectors of the joint's
//   frame, so that v_parent = R * v_joint.
// - Position channels REPLACE the joint's OFFSET on the axes they name (the Bandai Namco files
//   repeat the offset in non-root position channels; adding both would double every bone). For
//   the root this makes its position channels its position, as usual.
// - World pose of joint j with parent p: R_Wj = R_Wp * R_j, p_Wj = p_Wp + R_Wp * t_j, where t_j is
//   the OFFSET with the position channels substituted. The root's parent is the file's world.
//
// Every parse error throws BvhError with one line, "SOURCE:LINE: problem" (1-based line).
// Sizes are checked against the text before anything is allocated for them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace skel::synth {

class BvhError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class BvhChannel : std::uint8_t {
  kXposition,
  kYposition,
  kZposition,
  kXrotation,
  kYrotation,
  kZrotation
};
// "Xposition", ..., "Zrotation": the spelling of the file format.
std::string_view ToString(BvhChannel channel);

struct BvhJoint {
  std::string name;
  int parent = -1;                                   // index into Bvh::joints; -1 for the root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // file units, in the parent's frame
  std::vector<BvhChannel> channels;                  // as listed
  int first_channel = 0;                             // index of channels[0] in a frame's values
  std::vector<Eigen::Vector3d> end_sites;            // OFFSETs of the End Sites under this joint
  int line = 0;                                      // line of its ROOT / JOINT keyword
};

struct Bvh {
  std::string source;            // the file name, for messages
  std::vector<BvhJoint> joints;  // depth-first order of the file; joints[0] is the root
  int channel_count = 0;         // values per frame
  int frame_count = 0;
  double frame_time_s = 0.0;   // as written in the file
  std::vector<double> values;  // frame-major: values[frame * channel_count + channel]

  [[nodiscard]] std::span<const double> frame(int f) const {
    return {values.data() + static_cast<std::size_t>(f) * static_cast<std::size_t>(channel_count),
            static_cast<std::size_t>(channel_count)};
  }
  // Exact, case-sensitive name match.
  [[nodiscard]] std::optional<int> FindJoint(std::string_view name) const;
  // The children of joint j, in file order.
  [[nodiscard]] std::vector<int> Children(int j) const;
};

// Reads a file; throws BvhError ("PATH:LINE: problem", or "PATH: cannot open") on any defect.
Bvh ReadBvh(const std::string& path);
// Parses BVH text; `source` names it in error messages.
Bvh ParseBvh(std::string_view text, const std::string& source);

// World rotation and position of every joint (index as Bvh::joints), in the file's axes.
struct BvhPose {
  std::vector<Eigen::Matrix3d> R_WJ;
  std::vector<Eigen::Vector3d> p_WJ;  // file units times mm_per_unit
};

// The local rotation of joint j for one frame's values (degrees, composed in listed order).
Eigen::Matrix3d LocalRotation(const BvhJoint& joint, std::span<const double> frame_values);

// Forward kinematics of frame f (0-based). Positions are scaled by mm_per_unit (1 keeps file
// units). Throws std::out_of_range for a frame outside [0, frame_count).
BvhPose ForwardKinematics(const Bvh& bvh, int f, double mm_per_unit = 1.0);
// The zero pose: every rotation zero and every translation its OFFSET (position channels
// ignored), so every joint frame is aligned with the file's world.
BvhPose ZeroPose(const Bvh& bvh, double mm_per_unit = 1.0);

}  // namespace skel::synth
