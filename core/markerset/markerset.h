// Marker sets: which markers sit on which body segment, and which joints connect the segments.
//
// A marker set names segments (rigid bodies), the markers on each (by label, e.g. "LFHD", or by
// numeric id, e.g. 12), and joints (a parent and a child segment). It is read from
// config/markersets/*.toml by the loader in daemon/config; this header holds the model, its
// validation and the binding of markers to the points of a recording.
//
// The skeleton is the 15-segment, 14-joint model of DESIGN section 4: segment and joint names
// must come from that model (kSegmentNames, kJointNames) and each joint must connect the
// segments the model says it connects. A marker set may describe a subset (an upper body, one
// rigid body), but never a different topology.
#pragma once

#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace skel {

inline constexpr std::array<std::string_view, 15> kSegmentNames = {
    "head",        "chest",       "pelvis",      "r_upper_arm", "r_lower_arm",
    "r_hand",      "l_upper_arm", "l_lower_arm", "l_hand",      "r_upper_leg",
    "r_lower_leg", "r_foot",      "l_upper_leg", "l_lower_leg", "l_foot"};

struct StandardJoint {
  std::string_view name;
  std::string_view parent;
  std::string_view child;
};

// J1..J14 of the report, in its numbering.
inline constexpr std::array<StandardJoint, 14> kStandardJoints = {{
    {"neck", "chest", "head"},
    {"root", "pelvis", "chest"},
    {"r_shoulder", "chest", "r_upper_arm"},
    {"r_elbow", "r_upper_arm", "r_lower_arm"},
    {"r_wrist", "r_lower_arm", "r_hand"},
    {"l_shoulder", "chest", "l_upper_arm"},
    {"l_elbow", "l_upper_arm", "l_lower_arm"},
    {"l_wrist", "l_lower_arm", "l_hand"},
    {"r_hip", "pelvis", "r_upper_leg"},
    {"r_knee", "r_upper_leg", "r_lower_leg"},
    {"r_ankle", "r_lower_leg", "r_foot"},
    {"l_hip", "pelvis", "l_upper_leg"},
    {"l_knee", "l_upper_leg", "l_lower_leg"},
    {"l_ankle", "l_lower_leg", "l_foot"},
}};

// The bones of DESIGN section 4: pairs of standard joints whose distance is constant.
struct StandardBone {
  std::string_view from;
  std::string_view to;
};
inline constexpr std::array<StandardBone, 15> kStandardBones = {{
    {"root", "neck"},
    {"root", "r_shoulder"},
    {"root", "l_shoulder"},
    {"r_shoulder", "l_shoulder"},
    {"r_shoulder", "r_elbow"},
    {"r_elbow", "r_wrist"},
    {"l_shoulder", "l_elbow"},
    {"l_elbow", "l_wrist"},
    {"root", "r_hip"},
    {"root", "l_hip"},
    {"r_hip", "l_hip"},
    {"r_hip", "r_knee"},
    {"r_knee", "r_ankle"},
    {"l_hip", "l_knee"},
    {"l_knee", "l_ankle"},
}};

// A marker is named by a label or by a numeric id (a PhaseSpace LED id, or a C3D point number).
struct MarkerKey {
  std::optional<int> id;  // set for numeric markers
  std::string label;      // set for labelled markers

  [[nodiscard]] std::string ToString() const { return id ? std::to_string(*id) : label; }
  friend bool operator==(const MarkerKey&, const MarkerKey&) = default;
};

struct Segment {
  std::string name;
  std::vector<int> markers;  // indices into MarkerSet::markers
};

struct Joint {
  std::string name;
  int parent = -1;  // segment index
  int child = -1;   // segment index
};

// Marker sets as written in a file, before validation. Keys name where each value came from,
// e.g. "segments[2].markers[1]", so that errors can point at it.
struct MarkerSetSpec {
  struct SegmentSpec {
    std::string name;
    std::vector<MarkerKey> markers;
  };
  struct JointSpec {
    std::string name, parent, child;
  };
  std::string name;
  int version = 1;
  std::string description;
  std::vector<SegmentSpec> segments;
  std::vector<JointSpec> joints;
};

// A validation failure: `key` is where in the file, `problem` what is wrong with it.
class MarkerSetError : public std::runtime_error {
 public:
  MarkerSetError(std::string key, const std::string& problem)
      : std::runtime_error(key + ": " + problem), key_(std::move(key)) {}
  [[nodiscard]] const std::string& key() const { return key_; }

 private:
  std::string key_;
};

class MarkerSet {
 public:
  // Validates a spec; throws MarkerSetError naming the key and the problem.
  static MarkerSet Build(const MarkerSetSpec& spec);

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] int version() const { return version_; }
  [[nodiscard]] const std::string& description() const { return description_; }
  // Each distinct marker once, in order of first appearance.
  [[nodiscard]] const std::vector<MarkerKey>& markers() const { return markers_; }
  [[nodiscard]] const std::vector<Segment>& segments() const { return segments_; }
  [[nodiscard]] const std::vector<Joint>& joints() const { return joints_; }
  // Segments each marker belongs to (one, or two adjacent ones for a marker on a joint).
  [[nodiscard]] const std::vector<std::vector<int>>& marker_segments() const {
    return marker_segments_;
  }

  [[nodiscard]] std::optional<int> FindSegment(std::string_view name) const;
  [[nodiscard]] std::optional<int> FindJoint(std::string_view name) const;
  // Segment with no parent joint (pelvis in a full skeleton); nullopt without joints.
  [[nodiscard]] std::optional<int> RootSegment() const;

 private:
  std::string name_;
  int version_ = 1;
  std::string description_;
  std::vector<MarkerKey> markers_;
  std::vector<Segment> segments_;
  std::vector<Joint> joints_;
  std::vector<std::vector<int>> marker_segments_;
};

// How the markers of a set map onto the points of a recording.
struct MarkerBinding {
  std::vector<int> point_of_marker;  // per marker: point index, or -1 when not found
  std::vector<int> unbound;          // markers with no point
};

// Labels match with or without a "Subject:" prefix, ignoring case. A numeric id binds to a
// point labelled with that number (with or without prefix), else to the point at that index.
MarkerBinding BindMarkers(const MarkerSet& set, const std::vector<std::string>& point_labels);

}  // namespace skel
