#include "core/solver/solver.h"

namespace skel {

Solver::Solver(const MarkerSet& markers, const SolverOptions& options)
    : markers_(markers),
      predictor_(predict::MakePredictor(options.predictor, markers_, options.prediction)) {
  out_.markers.resize(markers_.markers().size());
}

const SolvedFrame& Solver::Step(const MarkerFrame& in) {
  out_.frame = in.frame;
  out_.time_s = in.time_s;
  predictor_->Step(in, out_.markers);
  return out_;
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
