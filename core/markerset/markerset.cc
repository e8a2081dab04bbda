#include "core/markerset/markerset.h"

#include <algorithm>
#include <cctype>

#include "core/io/c3d.h"

namespace skel {
namespace {

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string Quoted(std::string_view s) { return "'" + std::string(s) + "'"; }

std::string SegmentList() {
  std::string out;
  for (auto n : kSegmentNames) out += (out.empty() ? "" : " ") + std::string(n);
  return out;
}

const StandardJoint* FindStandardJoint(std::string_view name) {
  for (const auto& j : kStandardJoints) {
    if (j.name == name) return &j;
  }
  return nullptr;
}

// Markers compare by id, or by label ignoring case and subject prefix.
bool SameMarker(const MarkerKey& a, const MarkerKey& b) {
  if (a.id || b.id) return a.id == b.id;
  return Lower(io::StripSubjectPrefix(a.label)) == Lower(io::StripSubjectPrefix(b.label));
}

}  // namespace

MarkerSet MarkerSet::Build(const MarkerSetSpec& spec) {
  MarkerSet set;
  if (spec.name.empty()) throw MarkerSetError("name", "missing or empty");
  if (spec.version < 1) throw MarkerSetError("version", "must be 1 or more");
  set.name_ = spec.name;
  set.version_ = spec.version;
  set.description_ = spec.description;
  if (spec.segments.empty()) throw MarkerSetError("segments", "no segments defined");

  for (std::size_t s = 0; s < spec.segments.size(); ++s) {
    const auto& seg = spec.segments[s];
    const std::string key = "segments[" + std::to_string(s) + "]";
    if (std::find(kSegmentNames.begin(), kSegmentNames.end(), seg.name) == kSegmentNames.end()) {
      throw MarkerSetError(key + ".name", "unknown segment " + Quoted(seg.name) +
                                              " (expected one of: " + SegmentList() + ")");
    }
    if (set.FindSegment(seg.name)) {
      throw MarkerSetError(key + ".name", "segment " + Quoted(seg.name) + " is defined twice");
    }
    if (seg.markers.empty()) {
      throw MarkerSetError(key + ".markers", "segment " + Quoted(seg.name) + " has no markers");
    }
    Segment out{seg.name, {}};
    for (std::size_t m = 0; m < seg.markers.size(); ++m) {
      const MarkerKey& marker = seg.markers[m];
      const std::string mkey = key + ".markers[" + std::to_string(m) + "]";
      if (marker.id && *marker.id < 0) {
        throw MarkerSetError(mkey, "marker id " + std::to_string(*marker.id) + " is negative");
      }
      if (!marker.id && io::StripSubjectPrefix(marker.label).empty()) {
        throw MarkerSetError(mkey, "empty marker label");
      }
      auto it = std::find_if(set.markers_.begin(), set.markers_.end(),
                             [&](const MarkerKey& k) { return SameMarker(k, marker); });
      int index = static_cast<int>(it - set.markers_.begin());
      if (it == set.markers_.end()) {
        set.markers_.push_back(marker);
        set.marker_segments_.emplace_back();
      }
      if (std::find(out.markers.begin(), out.markers.end(), index) != out.markers.end()) {
        throw MarkerSetError(mkey, "marker " + marker.ToString() + " is listed twice in segment " +
                                       Quoted(seg.name));
      }
      auto& owners = set.marker_segments_[static_cast<std::size_t>(index)];
      if (owners.size() == 2) {
        throw MarkerSetError(mkey, "marker " + marker.ToString() +
                                       " is on more than two segments (a marker on a joint may "
                                       "serve the two segments it joins, no more)");
      }
      owners.push_back(static_cast<int>(s));
      out.markers.push_back(index);
    }
    set.segments_.push_back(std::move(out));
  }

  std::vector<int> parent_joint(set.segments_.size(), -1);
  for (std::size_t j = 0; j < spec.joints.size(); ++j) {
    const auto& js = spec.joints[j];
    const std::string key = "joints[" + std::to_string(j) + "]";
    const StandardJoint* standard = FindStandardJoint(js.name);
    if (standard == nullptr) {
      throw MarkerSetError(key + ".name", "unknown joint " + Quoted(js.name) +
                                              " (expected a joint of DESIGN section 4: neck, "
                                              "root, r_shoulder, r_elbow, ... l_ankle)");
    }
    if (set.FindJoint(js.name)) {
      throw MarkerSetError(key + ".name", "joint " + Quoted(js.name) + " is defined twice");
    }
    if (js.parent != standard->parent || js.child != standard->child) {
      throw MarkerSetError(key, "joint " + Quoted(js.name) + " must connect parent " +
                                    Quoted(standard->parent) + " to child " +
                                    Quoted(standard->child) + ", not " + Quoted(js.parent) +
                                    " to " + Quoted(js.child));
    }
    const auto parent = set.FindSegment(js.parent);
    const auto child = set.FindSegment(js.child);
    if (!parent)
      throw MarkerSetError(key + ".parent", "segment " + Quoted(js.parent) + " is not defined");
    if (!child)
      throw MarkerSetError(key + ".child", "segment " + Quoted(js.child) + " is not defined");
    parent_joint[static_cast<std::size_t>(*child)] = static_cast<int>(j);
    set.joints_.push_back({js.name, *parent, *child});
  }

  // The standard topology is a tree, so the joints of a subset form a forest; a marker shared by
  // two segments must sit on the joint between them.
  for (std::size_t m = 0; m < set.marker_segments_.size(); ++m) {
    const auto& owners = set.marker_segments_[m];
    if (owners.size() < 2) continue;
    const bool adjacent = std::any_of(set.joints_.begin(), set.joints_.end(), [&](const Joint& j) {
      return (j.parent == owners[0] && j.child == owners[1]) ||
             (j.parent == owners[1] && j.child == owners[0]);
    });
    if (!adjacent) {
      throw MarkerSetError("segments", "marker " + set.markers_[m].ToString() + " is on " +
                                           Quoted(set.segments_[owners[0]].name) + " and " +
                                           Quoted(set.segments_[owners[1]].name) +
                                           ", which no joint connects");
    }
  }
  return set;
}

std::optional<int> MarkerSet::FindSegment(std::string_view name) const {
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    if (segments_[i].name == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::optional<int> MarkerSet::FindJoint(std::string_view name) const {
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    if (joints_[i].name == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::optional<int> MarkerSet::RootSegment() const {
  if (joints_.empty()) return std::nullopt;
  for (std::size_t s = 0; s < segments_.size(); ++s) {
    const bool is_child = std::any_of(joints_.begin(), joints_.end(), [&](const Joint& j) {
      return j.child == static_cast<int>(s);
    });
    const bool is_parent = std::any_of(joints_.begin(), joints_.end(), [&](const Joint& j) {
      return j.parent == static_cast<int>(s);
    });
    if (is_parent && !is_child) return static_cast<int>(s);
  }
  return std::nullopt;
}

MarkerBinding BindMarkers(const MarkerSet& set, const std::vector<std::string>& point_labels) {
  std::vector<std::string> stripped = io::SubjectFreeLabels(point_labels);
  for (auto& l : stripped) l = Lower(l);

  MarkerBinding binding;
  binding.point_of_marker.assign(set.markers().size(), -1);
  for (std::size_t m = 0; m < set.markers().size(); ++m) {
    const MarkerKey& key = set.markers()[m];
    const std::string wanted =
        key.id ? std::to_string(*key.id) : Lower(io::StripSubjectPrefix(key.label));
    auto it = std::find(stripped.begin(), stripped.end(), wanted);
    int point = it == stripped.end() ? -1 : static_cast<int>(it - stripped.begin());
    if (point < 0 && key.id && *key.id < static_cast<int>(point_labels.size())) point = *key.id;
    binding.point_of_marker[m] = point;
    if (point < 0) binding.unbound.push_back(static_cast<int>(m));
  }
  return binding;
}

}  // namespace skel
