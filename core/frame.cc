#include "core/frame.h"

namespace skel {

const char* ToString(MarkerState state) {
  switch (state) {
    case MarkerState::kMeasured:
      return "measured";
    case MarkerState::kRigid:
      return "rigid";
    case MarkerState::kDistance:
      return "distance";
    case MarkerState::kRay:
      return "ray";
    case MarkerState::kSkeleton:
      return "skeleton";
    case MarkerState::kExtrapolated:
      return "extrapolated";
    case MarkerState::kLost:
      return "lost";
    case MarkerState::kUnknown:
      break;
  }
  return "unknown";
}

const char* ToString(JointState state) {
  switch (state) {
    case JointState::kEstimated:
      return "estimated";
    case JointState::kVisible:
      return "visible";
    case JointState::kCorrected:
      return "corrected";
    case JointState::kUninitialised:
      break;
  }
  return "uninitialised";
}

}  // namespace skel
