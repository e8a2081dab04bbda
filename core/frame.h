// The per-frame data of the solver: what comes in (labelled markers, some missing) and what the
// marker predictor makes of it. Sized once from the marker set; the per-frame path only writes
// into these fixed buffers.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace skel {

// One marker as measured this frame. Positions are in the world frame W, millimetres.
struct MarkerInput {
  Eigen::Vector3d p_WM = Eigen::Vector3d::Zero();
  bool measured = false;  // PhaseSpace cond > 0, C3D residual >= 0
  // When one camera only saw the marker: the line p_WO + s * u_W it lies on.
  bool has_ray = false;
  Eigen::Vector3d ray_p_WO = Eigen::Vector3d::Zero();
  Eigen::Vector3d ray_u_W = Eigen::Vector3d::UnitZ();
};

// Markers in the marker set's order (MarkerSet::markers()).
struct MarkerFrame {
  std::int64_t frame = 0;
  double time_s = 0.0;  // capture time
  std::vector<MarkerInput> markers;
};

// How an output marker position was obtained, best first.
enum class MarkerState : std::uint8_t {
  kMeasured,      // measured this frame
  kRigid,         // missing; transferred rigidly from 3+ measured markers of its segment
  kDistance,      // missing; constrained by distances to 1-2 measured neighbours
  kRay,           // missing; constrained to a single camera's ray
  kSkeleton,      // missing with its whole segment; moved with the nearest tracked segment
  kExtrapolated,  // missing; predicted from its own motion only
  kLost,          // missing for longer than the configured time; still output, never NaN
  kUnknown,       // never seen: no position at all
};
// kUnknown is the last state.
inline constexpr std::size_t kMarkerStateCount =
    static_cast<std::size_t>(MarkerState::kUnknown) + 1;
const char* ToString(MarkerState state);

struct MarkerEstimate {
  Eigen::Vector3d p_WM = Eigen::Vector3d::Zero();
  MarkerState state = MarkerState::kUnknown;
};

// How a joint centre was obtained (DESIGN 3.3, 3.4).
enum class JointState : std::uint8_t {
  kUninitialised,  // its estimator has not converged yet: no position (written as empty cells)
  kEstimated,      // converged; at least one of its segments rests on predicted markers
  kVisible,        // converged, and both segment poses come from measured markers
  kCorrected,      // moved by the skeletal (FABRIK) correction
};
inline constexpr std::size_t kJointStateCount =
    static_cast<std::size_t>(JointState::kCorrected) + 1;
// "uninitialised", "estimated", "visible", "corrected"; the spelling of every output.
const char* ToString(JointState state);

struct JointEstimate {
  Eigen::Vector3d p_WJ = Eigen::Vector3d::Zero();  // mm, world
  JointState state = JointState::kUninitialised;
};

}  // namespace skel
