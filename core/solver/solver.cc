#include "core/solver/solver.h"

#include <algorithm>
#include <stdexcept>

namespace skel {

namespace {

const SkeletonOptions& Checked(const SkeletonOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("skeleton options: " + why);
  return options;
}

void SizeOutput(const MarkerSet& markers, SolvedFrame& out) {
  out.markers.assign(markers.markers().size(), {});
  out.segments.assign(markers.segments().size(), {});
  out.joints.assign(markers.joints().size(), {});
}

}  // namespace

Solver::Solver(const MarkerSet& markers, const SolverOptions& options)
    : options_(options),
      markers_(markers),
      predictor_(predict::MakePredictor(options.predictor, markers_, options.prediction)),
      skeleton_(markers_, Checked(options.skeleton)) {
  SizeOutput(markers_, out_);
}

const SolvedFrame& Solver::Step(const MarkerFrame& in) {
  out_.frame = in.frame;
  out_.time_s = in.time_s;
  if (!options_.solve_skeleton) {
    predictor_->Step(in, out_.markers);
    return out_;
  }
  if (options_.joint_anchors) predictor_->SetAnchors(skeleton_.PrepareAnchors(in));
  predictor_->Step(in, out_.markers);
  predictor_->SetAnchors({});
  skeleton_.Update(out_.markers);
  std::copy(skeleton_.segments().begin(), skeleton_.segments().end(), out_.segments.begin());
  std::copy(skeleton_.joints().begin(), skeleton_.joints().end(), out_.joints.begin());
  return out_;
}

void Solver::Reset() {
  predictor_->Reset();
  skeleton_.Reset();
}

void Solver::ResetSegment(int segment) {
  if (segment < 0 || static_cast<std::size_t>(segment) >= markers_.segments().size()) return;
  for (int m : markers_.segments()[static_cast<std::size_t>(segment)].markers) {
    predictor_->ResetMarker(m);
  }
  skeleton_.ResetSegment(segment);
}

void Solver::ResetJoint(int joint) { skeleton_.ResetJoint(joint); }

void Solver::ReplaceMarkerSet(const MarkerSet& markers) {
  auto predictor = predict::MakePredictor(options_.predictor, markers, options_.prediction);
  SkeletonTracker skeleton(markers, options_.skeleton);
  skeleton.TakeStateFrom(skeleton_, markers_, markers);
  std::vector<int> old_of_new(markers.markers().size(), -1);
  for (std::size_t m = 0; m < markers.markers().size(); ++m) {
    const auto& old = markers_.markers();
    const auto it = std::find(old.begin(), old.end(), markers.markers()[m]);
    if (it != old.end()) old_of_new[m] = static_cast<int>(it - old.begin());
  }
  predictor->TakeMarkerStates(*predictor_, old_of_new);
  markers_ = markers;
  predictor_ = std::move(predictor);
  skeleton_ = std::move(skeleton);
  SizeOutput(markers_, out_);
}

void FillMarkerFrame(const io::PointRecording& recording, const MarkerBinding& binding, int f,
                     MarkerFrame& frame) {
  frame.markers.resize(binding.point_of_marker.size());
  frame.frame = recording.first_frame + f;
  frame.time_s = f / recording.rate_hz;
  for (std::size_t m = 0; m < binding.point_of_marker.size(); ++m) {
    MarkerInput& in = frame.markers[m];
    const int point = binding.point_of_marker[m];
    in.has_ray = false;
    in.measured = point >= 0 && !recording.missing(f, point);
    if (in.measured) {
      const float* p = recording.position(f, point);
      in.p_WM = Eigen::Vector3d(p[0], p[1], p[2]);
    }
  }
}

}  // namespace skel
