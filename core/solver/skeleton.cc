#include "core/solver/skeleton.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <queue>
#include <sstream>

namespace skel {
namespace {

std::size_t At(int i) { return static_cast<std::size_t>(i); }

bool Usable(const pose::SegmentPose& p) {
  return p.state == pose::SegmentState::kTracked || p.state == pose::SegmentState::kPredicted;
}

}  // namespace

const char* ToString(WaitingFor what) {
  switch (what) {
    case WaitingFor::kNothing:
      return "initialised";
    case WaitingFor::kMarkers:
      return "waiting for all its markers measured together";
    case WaitingFor::kParentJoint:
      return "waiting for its parent joint (two markers need the joint centre as a third point)";
    case WaitingFor::kSegments:
      return "waiting for its segments";
    case WaitingFor::kMotion:
      break;
  }
  return "waiting for motion";
}

bool SkeletonOptions::IsValid(std::string* why) const {
  std::string problem;
  if (!joint.estimator.IsValid(&problem)) {
    // `problem` names the estimator option.
  } else if (segment.init_frames < 1) {
    problem = "segment.init_frames must be >= 1";
  } else if (segment.reference_frames < 1) {
    problem = "segment.reference_frames must be >= 1";
  } else if (!(segment.measured_weight > 0.0) || !(segment.predicted_weight >= 0.0) ||
             !(segment.extrapolated_weight >= 0.0)) {
    problem = "segment weights must be >= 0 (measured > 0)";
  } else if (!(joint.predicted_frame_weight >= 0.0 && joint.predicted_frame_weight <= 1.0)) {
    problem = "joint.predicted_frame_weight must be in [0, 1]";
  } else if (!(joint.tracked_output_weight > 0.0) || !(joint.predicted_output_weight >= 0.0)) {
    problem = "joint output weights must be >= 0 (tracked > 0)";
  } else if (max_solves_per_frame < 1) {
    problem = "max_solves_per_frame must be >= 1";
  } else if (!(joint_point_weight > 0.0)) {
    problem = "joint_point_weight must be > 0";
  } else if (!(collinear_spread_mm2 >= 0.0)) {
    problem = "collinear_spread_mm2 must be >= 0";
  } else {
    return true;
  }
  if (why != nullptr) *why = problem;
  return false;
}

SkeletonTracker::SkeletonTracker(const MarkerSet& markers, const SkeletonOptions& options)
    : options_(options) {
  const auto& segments = markers.segments();
  const int n = static_cast<int>(segments.size());
  trackers_.reserve(At(n));
  for (const Segment& s : segments) {
    trackers_.emplace_back(s.markers, options.segment);
    for (int m : s.markers) marker_count_ = std::max(marker_count_, At(m) + 1);
  }
  parent_joint_.assign(At(n), -1);
  segment_joints_.resize(At(n));
  const auto& joints = markers.joints();
  joint_trackers_.reserve(joints.size());
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const Joint& joint = joints[j];
    const auto& child_markers = segments[At(joint.child)].markers;
    const auto mode = child_markers.size() < 3 ? joints::JointTracker::Mode::kSphere
                                               : joints::JointTracker::Mode::kTwoPoses;
    joint_trackers_.emplace_back(mode, child_markers, options.joint);
    joint_parent_.push_back(joint.parent);
    joint_child_.push_back(joint.child);
    parent_joint_[At(joint.child)] = static_cast<int>(j);
    segment_joints_[At(joint.parent)].push_back(static_cast<int>(j));
    segment_joints_[At(joint.child)].push_back(static_cast<int>(j));
  }
  // Tree order: roots (no parent joint) first, then breadth first.
  std::vector<char> placed(At(n), 0);
  std::queue<int> queue;
  for (int s = 0; s < n; ++s) {
    if (parent_joint_[At(s)] < 0) queue.push(s);
  }
  while (!queue.empty()) {
    const int s = queue.front();
    queue.pop();
    if (placed[At(s)] != 0) continue;
    placed[At(s)] = 1;
    order_.push_back(s);
    for (int j : segment_joints_[At(s)]) {
      if (joint_parent_[At(j)] == s) queue.push(joint_child_[At(j)]);
    }
  }
  for (int s = 0; s < n; ++s) {
    if (placed[At(s)] == 0) order_.push_back(s);  // a cycle cannot happen; be safe anyway
  }

  poses_.resize(At(n));
  joints_.resize(joints.size());
  pending_solve_.assign(joints.size(), 0);
  has_joint_point_.assign(At(n), 0);
  needs_joint_point_.assign(At(n), 0);
  collinear_checked_.assign(At(n), 0);
  for (int s = 0; s < n; ++s) {
    needs_joint_point_[At(s)] = parent_joint_[At(s)] >= 0 && trackers_[At(s)].markers().size() < 3;
  }
  joint_point_S_.assign(At(n), Eigen::Vector3d::Zero());
  joint_point_revision_.assign(At(n), 0);
  std::size_t anchor_capacity = 0;
  for (int s = 0; s < n; ++s) {
    anchor_capacity += trackers_[At(s)].markers().size() * segment_joints_[At(s)].size();
  }
  anchors_.reserve(anchor_capacity);
  prepared_.assign(At(n), 0);
  hidden_lead_.assign(At(n), -1);
  hidden_R_S_.assign(At(n), Eigen::Matrix3d::Identity());
  hidden_R_N_.assign(At(n), Eigen::Matrix3d::Identity());
  prepared_pose_.resize(At(n));
}

void SkeletonTracker::PosePrepared(int segment, const MarkerFrame& in) {
  char& state = prepared_[At(segment)];
  if (state != 0) return;
  state = 2;
  const pose::SegmentTracker& tracker = trackers_[At(segment)];
  if (needs_joint_point_[At(segment)] == 0) {
    prepared_pose_[At(segment)] = tracker.FitMeasured(in.markers);
  } else {
    // Posed with its parent joint's centre: from the parent's own measured pose (the tree is
    // finite and acyclic, so this recursion ends).
    const int j = parent_joint_[At(segment)];
    if (has_joint_point_[At(segment)] == 0 || !joint_trackers_[At(j)].converged()) return;
    const int parent = joint_parent_[At(j)];
    PosePrepared(parent, in);
    if (prepared_[At(parent)] != 1) return;
    const Eigen::Vector3d c_W = prepared_pose_[At(parent)].Apply(joint_trackers_[At(j)].c_parent());
    prepared_pose_[At(segment)] =
        tracker.FitMeasured(in.markers, &joint_point_S_[At(segment)], &c_W);
  }
  if (prepared_pose_[At(segment)].ok) state = 1;
}

std::span<const predict::JointAnchor> SkeletonTracker::PrepareAnchors(const MarkerFrame& in) {
  anchors_.clear();
  std::fill(prepared_.begin(), prepared_.end(), 0);
  if (in.markers.size() < marker_count_) return {};
  // Parents first, so that a hidden segment next to another hidden one can take that one's
  // prior pose of this frame (state 3) as its neighbour's pose: a hidden hand on a hidden
  // forearm still hangs on the elbow.
  for (const int segment : order_) {
    const std::size_t s = At(segment);
    const pose::SegmentTracker& tracker = trackers_[s];
    if (!tracker.initialized()) continue;
    const auto& markers = trackers_[s].markers();
    bool any_measured = false;
    for (int m : markers) any_measured = any_measured || in.markers[At(m)].measured;
    if (any_measured) {
      hidden_lead_[s] = -1;
      continue;
    }
    // The segment's joints to neighbours posed from measured markers: centre in the hidden
    // segment's frame (c_S; unknown for a sphere-fitted joint) and in the world now (c_W).
    struct Found {
      int joint;
      int neighbour;
      Eigen::Vector3d c_S, c_W;
    };
    std::array<Found, 2> found{};
    int count = 0;
    const std::size_t first_anchor = anchors_.size();
    for (int j : segment_joints_[s]) {
      const joints::JointTracker& jt = joint_trackers_[At(j)];
      if (!jt.converged()) continue;
      const bool hidden_is_child = joint_child_[At(j)] == static_cast<int>(s);
      const bool sphere = jt.mode() == joints::JointTracker::Mode::kSphere;
      if (sphere && !hidden_is_child) continue;
      const int neighbour = hidden_is_child ? joint_parent_[At(j)] : joint_child_[At(j)];
      PosePrepared(neighbour, in);
      if (prepared_[At(neighbour)] != 1 && prepared_[At(neighbour)] != 3) continue;
      const pose::HornResult& pose = prepared_pose_[At(neighbour)];
      const Eigen::Vector3d c_W = pose.Apply(hidden_is_child ? jt.c_parent() : jt.c_child());
      if (!sphere && count < 2) {
        found[At(count++)] = {j, neighbour, hidden_is_child ? jt.c_child() : jt.c_parent(), c_W};
      } else if (sphere && count < 2 && has_joint_point_[s] != 0) {
        found[At(count++)] = {j, neighbour, joint_point_S_[s], c_W};
      }
      for (std::size_t k = 0; k < markers.size(); ++k) {
        double distance = -1.0;
        if (!sphere) {
          const Eigen::Vector3d& c_S = hidden_is_child ? jt.c_child() : jt.c_parent();
          distance = (tracker.reference(static_cast<int>(k)) - c_S).norm();
        } else {
          for (int i = 0; i < jt.sphere_marker_count(); ++i) {
            if (jt.sphere_marker(i) == markers[k]) distance = jt.sphere_radius(i);
          }
        }
        if (distance > 0.0 && anchors_.size() < anchors_.capacity()) {
          anchors_.push_back({markers[k], c_W, distance, false, Eigen::Vector3d::Zero()});
        }
      }
    }
    // The prior: the segment's last pose, moved so that its joint centres land where they are
    // now.
    // First the rotation of the neighbour across the parent joint (else the other one) since the
    // segment was hidden, as if the joint had not moved; then, with two centres, the smallest
    // rotation that turns the line between them onto where it is now. The rotations are taken
    // from a snapshot of the last frame before the segment was hidden (or before the lead
    // neighbour changed), never from the segment's own predicted poses since: those rest on
    // this prior, and chaining them would let the prediction drift away with itself.
    if (count == 0) continue;
    const int lead = count == 2 && found[1].joint == parent_joint_[s] ? 1 : 0;
    const int lead_neighbour = found[At(lead)].neighbour;
    if (hidden_lead_[s] != found[At(lead)].joint) {
      const pose::SegmentPose& last = poses_[s];
      const pose::SegmentPose& neighbour_last = poses_[At(lead_neighbour)];
      if (!Usable(last) || !Usable(neighbour_last)) continue;
      hidden_lead_[s] = found[At(lead)].joint;
      hidden_R_S_[s] = last.R_WS;
      hidden_R_N_[s] = neighbour_last.R_WS;
    }
    Eigen::Matrix3d R =
        prepared_pose_[At(lead_neighbour)].R_CA * hidden_R_N_[s].transpose() * hidden_R_S_[s];
    if (count == 2) {
      const Eigen::Vector3d before = R * (found[1].c_S - found[0].c_S);
      const Eigen::Vector3d now = found[1].c_W - found[0].c_W;
      if (before.norm() > 1e-6 && now.norm() > 1e-6) {
        R = Eigen::Quaterniond::FromTwoVectors(before, now).toRotationMatrix() * R;
      }
    }
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int i = 0; i < count; ++i) p += found[At(i)].c_W - R * found[At(i)].c_S;
    p /= count;
    prepared_[s] = 3;
    prepared_pose_[s].ok = true;
    prepared_pose_[s].R_CA = R;
    prepared_pose_[s].t = p;
    for (std::size_t a = first_anchor; a < anchors_.size(); ++a) {
      for (std::size_t k = 0; k < markers.size(); ++k) {
        if (markers[k] != anchors_[a].marker) continue;
        anchors_[a].has_prior = true;
        anchors_[a].prior_W = R * tracker.reference(static_cast<int>(k)) + p;
      }
    }
  }
  // Insertion sort by marker: a handful of entries, and no allocation.
  for (std::size_t i = 1; i < anchors_.size(); ++i) {
    for (std::size_t k = i; k > 0 && anchors_[k].marker < anchors_[k - 1].marker; --k) {
      std::swap(anchors_[k], anchors_[k - 1]);
    }
  }
  return anchors_;
}

void SkeletonTracker::UpdateJointPoint(int segment, std::span<const MarkerEstimate> estimates) {
  pose::SegmentTracker& tracker = trackers_[At(segment)];
  const int j = parent_joint_[At(segment)];
  if (j < 0 || needs_joint_point_[At(segment)] == 0) return;
  const joints::JointTracker& jt = joint_trackers_[At(j)];
  const pose::SegmentPose& parent = poses_[At(joint_parent_[At(j)])];
  if (!jt.converged() || !Usable(parent)) {
    tracker.SetExtraPoint(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.0);
    return;
  }
  const Eigen::Vector3d c_W = parent.R_WS * jt.c_parent() + parent.p_WS;
  if (has_joint_point_[At(segment)] == 0) {
    // Fix the centre in the segment's frame once, from a frame in which both markers are
    // measured and the parent is tracked: the smallest rotation of the two-marker reference
    // onto the markers sets the roll about their line that the third point then keeps.
    // The two measured markers farthest apart in the reference.
    const auto& markers = trackers_[At(segment)].markers();
    if (markers.size() < 2 || !tracker.initialized() ||
        parent.state != pose::SegmentState::kTracked) {
      tracker.SetExtraPoint(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.0);
      return;
    }
    int a = -1, b = -1;
    double widest = 0.0;
    for (std::size_t i = 0; i < markers.size(); ++i) {
      if (estimates[At(markers[i])].state != MarkerState::kMeasured) continue;
      for (std::size_t k = i + 1; k < markers.size(); ++k) {
        if (estimates[At(markers[k])].state != MarkerState::kMeasured) continue;
        const double d =
            (tracker.reference(static_cast<int>(i)) - tracker.reference(static_cast<int>(k)))
                .norm();
        if (d > widest) {
          widest = d;
          a = static_cast<int>(i);
          b = static_cast<int>(k);
        }
      }
    }
    if (a < 0) {
      tracker.SetExtraPoint(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.0);
      return;
    }
    const pose::HornResult two = pose::TwoPointTransfer(tracker.reference(a), tracker.reference(b),
                                                        estimates[At(markers[At(a)])].p_WM,
                                                        estimates[At(markers[At(b)])].p_WM);
    if (!two.ok) {
      tracker.SetExtraPoint(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.0);
      return;
    }
    joint_point_S_[At(segment)] = two.R_CA.transpose() * (c_W - two.t);
    joint_point_revision_[At(segment)] = jt.revision();
    has_joint_point_[At(segment)] = 1;
  }
  if (joint_point_revision_[At(segment)] != jt.revision()) RefreshJointPoint(segment);
  tracker.SetExtraPoint(joint_point_S_[At(segment)], c_W, options_.joint_point_weight);
}

// The parent joint re-solved: move the centre's position in the segment's frame to the new
// sphere radii of the two sphere markers, keeping its angle about the line through them (the
// roll that fixed the frame).
void SkeletonTracker::RefreshJointPoint(int segment) {
  const joints::JointTracker& jt = joint_trackers_[At(parent_joint_[At(segment)])];
  joint_point_revision_[At(segment)] = jt.revision();
  if (jt.mode() != joints::JointTracker::Mode::kSphere || jt.sphere_marker_count() < 2) return;
  const pose::SegmentTracker& tracker = trackers_[At(segment)];
  const Eigen::Vector3d a = tracker.reference(jt.sphere_slot(0));
  const Eigen::Vector3d b = tracker.reference(jt.sphere_slot(1));
  const double ra = jt.sphere_radius(0);
  const double rb = jt.sphere_radius(1);
  const Eigen::Vector3d axis = b - a;
  const double length = axis.norm();
  if (!(length > 1.0) || !(ra > 0.0) || !(rb > 0.0)) return;
  const Eigen::Vector3d u = axis / length;
  const double along = (ra * ra - rb * rb + length * length) / (2.0 * length);
  const double h2 = ra * ra - along * along;
  Eigen::Vector3d old = joint_point_S_[At(segment)] - a;
  Eigen::Vector3d perpendicular = old - old.dot(u) * u;
  if (!(h2 > 0.0) || !(perpendicular.norm() > 1e-6)) return;  // spheres do not meet: keep
  perpendicular.normalize();
  joint_point_S_[At(segment)] = a + along * u + std::sqrt(h2) * perpendicular;
}

void SkeletonTracker::CheckCollinear(int segment) {
  collinear_checked_[At(segment)] = 1;
  const auto& markers = trackers_[At(segment)].markers();
  const int j = parent_joint_[At(segment)];
  if (j < 0 || markers.size() < 3 || needs_joint_point_[At(segment)] != 0) return;
  const pose::SegmentTracker& tracker = trackers_[At(segment)];
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (int k = 0; k < tracker.marker_count(); ++k) {
    scatter += tracker.reference(k) * tracker.reference(k).transpose();  // centred already
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(scatter / static_cast<double>(markers.size()), Eigen::EigenvaluesOnly);
  if (!(eigen.eigenvalues()(1) < options_.collinear_spread_mm2)) return;
  joints::JointTracker& jt = joint_trackers_[At(j)];
  if (jt.converged()) return;  // a converged estimate (a replaced marker set) stays
  needs_joint_point_[At(segment)] = 1;
  // Sphere-fit the two markers farthest from the parent's origin: the largest spheres.
  const pose::SegmentPose& parent = poses_[At(joint_parent_[At(j)])];
  std::array<int, 2> slots = {static_cast<int>(markers.size()) - 2,
                              static_cast<int>(markers.size()) - 1};
  if (Usable(parent)) {
    std::array<double, 2> far = {-1.0, -1.0};
    for (int k = 0; k < tracker.marker_count(); ++k) {
      const Eigen::Vector3d p_W =
          poses_[At(segment)].R_WS * tracker.reference(k) + poses_[At(segment)].p_WS;
      const double d = (p_W - parent.p_WS).norm();
      if (d > far[0]) {
        far[1] = far[0];
        slots[1] = slots[0];
        far[0] = d;
        slots[0] = k;
      } else if (d > far[1]) {
        far[1] = d;
        slots[1] = k;
      }
    }
  }
  jt.UseSphere(slots);
  pending_solve_[At(j)] = 0;
}

void SkeletonTracker::Update(std::span<const MarkerEstimate> estimates) {
  for (int s : order_) {
    UpdateJointPoint(s, estimates);
    poses_[At(s)] = trackers_[At(s)].Update(estimates);
    if (collinear_checked_[At(s)] == 0 && trackers_[At(s)].initialized()) CheckCollinear(s);
    // Without its joint's centre the pose of such a segment is undetermined about its line.
    if (needs_joint_point_[At(s)] != 0 && has_joint_point_[At(s)] == 0 &&
        poses_[At(s)].state != pose::SegmentState::kWaiting) {
      poses_[At(s)].state = pose::SegmentState::kUnposed;
    }
  }
  const int joint_count = static_cast<int>(joint_trackers_.size());
  for (int j = 0; j < joint_count; ++j) {
    if (joint_trackers_[At(j)].Observe(poses_[At(joint_parent_[At(j)])],
                                       poses_[At(joint_child_[At(j)])], estimates)) {
      pending_solve_[At(j)] = 1;
    }
  }
  int solved = 0;
  for (int i = 0; i < joint_count && solved < options_.max_solves_per_frame; ++i) {
    const int j = (solve_cursor_ + i) % joint_count;
    if (pending_solve_[At(j)] == 0) continue;
    joint_trackers_[At(j)].Solve();
    pending_solve_[At(j)] = 0;
    ++solved;
    if (solved == options_.max_solves_per_frame) solve_cursor_ = (j + 1) % joint_count;
  }
  for (int j = 0; j < joint_count; ++j) {
    joint_trackers_[At(j)].Output(poses_[At(joint_parent_[At(j)])], poses_[At(joint_child_[At(j)])],
                                  joints_[At(j)]);
  }
}

void SkeletonTracker::Reset() {
  for (std::size_t s = 0; s < trackers_.size(); ++s) ResetSegment(static_cast<int>(s));
}

void SkeletonTracker::ResetSegment(int segment) {
  if (segment < 0 || At(segment) >= trackers_.size()) return;
  trackers_[At(segment)].Reset();
  poses_[At(segment)] = {};
  hidden_lead_[At(segment)] = -1;
  has_joint_point_[At(segment)] = 0;
  // A segment made to need its joint's centre by collinear markers is checked again.
  const int parent = parent_joint_[At(segment)];
  if (collinear_checked_[At(segment)] != 0 && needs_joint_point_[At(segment)] != 0 &&
      trackers_[At(segment)].markers().size() >= 3 && parent >= 0) {
    needs_joint_point_[At(segment)] = 0;
    joint_trackers_[At(parent)].UseTwoPoses();
  }
  collinear_checked_[At(segment)] = 0;
  for (int j : segment_joints_[At(segment)]) ResetJoint(j);
}

void SkeletonTracker::ResetJoint(int joint) {
  if (joint < 0 || At(joint) >= joint_trackers_.size()) return;
  joint_trackers_[At(joint)].Reset();
  joints_[At(joint)] = {};
  pending_solve_[At(joint)] = 0;
  // A two-marker child loses its third point, and with it the roll of its frame: the other
  // joints of that child were estimated in the old frame.
  const int child = joint_child_[At(joint)];
  if (has_joint_point_[At(child)] != 0 && parent_joint_[At(child)] == joint) {
    has_joint_point_[At(child)] = 0;
    for (int other : segment_joints_[At(child)]) {
      if (other == joint) continue;
      joint_trackers_[At(other)].Reset();
      joints_[At(other)] = {};
      pending_solve_[At(other)] = 0;
    }
  }
}

WaitingFor SkeletonTracker::segment_waiting(int s) const {
  if (!trackers_[At(s)].initialized()) return WaitingFor::kMarkers;
  if (needs_joint_point_[At(s)] != 0 && has_joint_point_[At(s)] == 0) {
    return WaitingFor::kParentJoint;
  }
  return WaitingFor::kNothing;
}

WaitingFor SkeletonTracker::joint_waiting(int j) const {
  const joints::JointTracker& jt = joint_trackers_[At(j)];
  if (jt.converged()) return WaitingFor::kNothing;
  const bool parent_ready = segment_waiting(joint_parent_[At(j)]) == WaitingFor::kNothing;
  const bool child_ready = jt.mode() == joints::JointTracker::Mode::kSphere
                               ? trackers_[At(joint_child_[At(j)])].initialized()
                               : segment_waiting(joint_child_[At(j)]) == WaitingFor::kNothing;
  return parent_ready && child_ready ? WaitingFor::kMotion : WaitingFor::kSegments;
}

std::vector<std::string> SkeletonTracker::Describe() const {
  // Names are not kept here (the marker set has them); callers prefix them. One line each,
  // segments first, then joints.
  std::vector<std::string> lines;
  for (std::size_t s = 0; s < trackers_.size(); ++s) {
    std::ostringstream line;
    const WaitingFor w = segment_waiting(static_cast<int>(s));
    line << ToString(w);
    if (w == WaitingFor::kMarkers) {
      line << " (" << trackers_[s].complete_frames() << " of " << options_.segment.init_frames
           << " complete frames)";
    } else {
      line << " (" << pose::ToString(poses_[s].state) << ", " << poses_[s].measured << " of "
           << trackers_[s].markers().size() << " markers measured, residual "
           << poses_[s].residual_mm << " mm)";
    }
    lines.push_back(line.str());
  }
  for (std::size_t j = 0; j < joint_trackers_.size(); ++j) {
    std::ostringstream line;
    const joints::JointTracker& jt = joint_trackers_[j];
    const WaitingFor w = joint_waiting(static_cast<int>(j));
    line << ToString(w) << " (" << joints::ToString(jt.mode()) << ", convergence "
         << jt.convergence() << ", " << jt.frames_added() << " frames added)";
    lines.push_back(line.str());
  }
  return lines;
}

void SkeletonTracker::TakeStateFrom(const SkeletonTracker& from, const MarkerSet& from_markers,
                                    const MarkerSet& markers) {
  const auto& old_segments = from_markers.segments();
  const auto& new_segments = markers.segments();
  std::vector<int> old_of_new(new_segments.size(), -1);
  for (std::size_t s = 0; s < new_segments.size(); ++s) {
    const auto old = from_markers.FindSegment(new_segments[s].name);
    if (!old) continue;
    const auto& a = old_segments[At(*old)].markers;
    const auto& b = new_segments[s].markers;
    bool same = a.size() == b.size();
    for (std::size_t k = 0; same && k < a.size(); ++k) {
      same = from_markers.markers()[At(a[k])] == markers.markers()[At(b[k])];
    }
    if (!same) continue;
    old_of_new[s] = *old;
    trackers_[s].CopyStateFrom(from.trackers_[At(*old)]);
    poses_[s] = from.poses_[At(*old)];
    has_joint_point_[s] = from.has_joint_point_[At(*old)];
    needs_joint_point_[s] = from.needs_joint_point_[At(*old)];
    collinear_checked_[s] = from.collinear_checked_[At(*old)];
    joint_point_S_[s] = from.joint_point_S_[At(*old)];
    joint_point_revision_[s] = from.joint_point_revision_[At(*old)];
  }
  for (std::size_t j = 0; j < joint_trackers_.size(); ++j) {
    const int p = old_of_new[At(joint_parent_[j])];
    const int c = old_of_new[At(joint_child_[j])];
    const auto old = from_markers.FindJoint(markers.joints()[j].name);
    if (p < 0 || c < 0 || !old) {
      // The segment lost its third point's joint? Then it cannot keep the point either.
      const int child = joint_child_[j];
      if (parent_joint_[At(child)] == static_cast<int>(j)) has_joint_point_[At(child)] = 0;
      continue;
    }
    if (from.joint_parent_[At(*old)] != p || from.joint_child_[At(*old)] != c) continue;
    joint_trackers_[j].CopyStateFrom(from.joint_trackers_[At(*old)]);
    joints_[j] = from.joints_[At(*old)];
  }
}

}  // namespace skel
