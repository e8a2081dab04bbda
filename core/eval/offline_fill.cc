#include "core/eval/offline_fill.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace skel::eval {
namespace {

struct Knots {
  std::vector<double> t;  // frame index relative to the gap's start frame
  std::vector<Eigen::Vector3d> p;
  int before = 0;  // the first `before` knots are before the gap
  int after = 0;
};

Eigen::Vector3d Position(const io::PointRecording& rec, int frame, int point) {
  const float* xyz = rec.position(frame, point);
  return {xyz[0], xyz[1], xyz[2]};
}

void CheckGap(const io::PointRecording& rec, int point, int start_frame, int length_frames) {
  if (rec.residual.size() !=
          static_cast<std::size_t>(std::max(rec.frame_count, 0)) * rec.labels.size() ||
      rec.xyz.size() != rec.residual.size() * 3) {
    throw std::invalid_argument("recording: xyz/residual sizes do not match its frames and points");
  }
  if (point < 0 || point >= rec.point_count()) {
    throw std::invalid_argument("point " + std::to_string(point) + " is not in [0, " +
                                std::to_string(rec.point_count()) + ")");
  }
  if (length_frames <= 0 || start_frame < 0 || start_frame + length_frames > rec.frame_count) {
    throw std::invalid_argument("gap frames [" + std::to_string(start_frame) + ", " +
                                std::to_string(start_frame + length_frames) +
                                ") are empty or not inside [0, " + std::to_string(rec.frame_count) +
                                ")");
  }
}

// Up to `per_side` measured samples on each side of [start, end), nearest first, in time order.
Knots CollectKnots(const io::PointRecording& rec, int point, int start, int end, int per_side) {
  Knots k;
  std::vector<int> before;
  for (int f = start - 1; f >= 0 && static_cast<int>(before.size()) < per_side; --f) {
    if (!rec.missing(f, point)) before.push_back(f);
  }
  std::reverse(before.begin(), before.end());
  std::vector<int> after;
  for (int f = end; f < rec.frame_count && static_cast<int>(after.size()) < per_side; ++f) {
    if (!rec.missing(f, point)) after.push_back(f);
  }
  for (const int f : before) {
    k.t.push_back(f - start);
    k.p.push_back(Position(rec, f, point));
  }
  for (const int f : after) {
    k.t.push_back(f - start);
    k.p.push_back(Position(rec, f, point));
  }
  k.before = static_cast<int>(before.size());
  k.after = static_cast<int>(after.size());
  return k;
}

// The edge cases shared by both fills; returns false when the knots straddle the gap.
bool FillEdge(const Knots& k, int length_frames, FillResult* result) {
  result->knots_before = k.before;
  result->knots_after = k.after;
  Eigen::Vector3d held = Eigen::Vector3d::Zero();
  if (k.before > 0 && k.after > 0) {
    result->status = FillStatus::kInterpolated;
    return false;
  }
  if (k.before > 0) {
    result->status = FillStatus::kHeldLast;
    held = k.p[k.before - 1];
  } else if (k.after > 0) {
    result->status = FillStatus::kHeldNext;
    held = k.p.front();
  } else {
    result->status = FillStatus::kNoData;
  }
  result->positions.assign(static_cast<std::size_t>(length_frames), held);
  return true;
}

// Second derivatives M of the natural cubic spline through (t_i, p_i), per axis: M_0 = M_last =
// 0 and, for the interior knots, with h_i = t_{i+1} - t_i,
//   h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1}
//       = 6 ((p_{i+1} - p_i) / h_i - (p_i - p_{i-1}) / h_{i-1}).
// The system is tridiagonal and diagonally dominant: the Thomas algorithm needs no pivoting.
std::vector<Eigen::Vector3d> NaturalSplineCurvatures(const Knots& k) {
  const std::size_t n = k.t.size();
  std::vector<Eigen::Vector3d> m(n, Eigen::Vector3d::Zero());
  if (n < 3) return m;
  std::vector<double> c_prime(n, 0.0);
  std::vector<Eigen::Vector3d> d_prime(n, Eigen::Vector3d::Zero());
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double h0 = k.t[i] - k.t[i - 1];
    const double h1 = k.t[i + 1] - k.t[i];
    const Eigen::Vector3d rhs = 6.0 * ((k.p[i + 1] - k.p[i]) / h1 - (k.p[i] - k.p[i - 1]) / h0);
    const double a = (i == 1) ? 0.0 : h0;  // M_0 = 0 is known
    const double denominator = 2.0 * (h0 + h1) - a * c_prime[i - 1];
    c_prime[i] = (i + 2 == n) ? 0.0 : h1 / denominator;  // M_{n-1} = 0 is known
    d_prime[i] = (rhs - a * d_prime[i - 1]) / denominator;
  }
  for (std::size_t i = n - 2; i >= 1; --i) {
    m[i] = d_prime[i] - c_prime[i] * m[i + 1];
  }
  return m;
}

}  // namespace

std::string_view ToString(FillMethod method) {
  switch (method) {
    case FillMethod::kLinear:
      return "linear";
    case FillMethod::kCubicSpline:
      return "spline";
  }
  return "unknown";
}

std::string_view ToString(FillStatus status) {
  switch (status) {
    case FillStatus::kInterpolated:
      return "interpolated";
    case FillStatus::kHeldLast:
      return "held_last";
    case FillStatus::kHeldNext:
      return "held_next";
    case FillStatus::kNoData:
      return "no_data";
  }
  return "unknown";
}

FillResult FillLinear(const io::PointRecording& recording, int point, int start_frame,
                      int length_frames) {
  CheckGap(recording, point, start_frame, length_frames);
  const Knots k =
      CollectKnots(recording, point, start_frame, start_frame + length_frames, /*per_side=*/1);
  FillResult result;
  if (FillEdge(k, length_frames, &result)) return result;
  const double t0 = k.t[0];
  const double t1 = k.t[1];
  result.positions.reserve(static_cast<std::size_t>(length_frames));
  for (int i = 0; i < length_frames; ++i) {
    const double u = (i - t0) / (t1 - t0);
    result.positions.push_back((1.0 - u) * k.p[0] + u * k.p[1]);
  }
  return result;
}

FillResult FillCubicSpline(const io::PointRecording& recording, int point, int start_frame,
                           int length_frames, const FillOptions& options) {
  if (options.support < 1) {
    throw std::invalid_argument("spline support " + std::to_string(options.support) +
                                " must be at least 1");
  }
  CheckGap(recording, point, start_frame, length_frames);
  const Knots k =
      CollectKnots(recording, point, start_frame, start_frame + length_frames, options.support);
  FillResult result;
  if (FillEdge(k, length_frames, &result)) return result;
  const std::vector<Eigen::Vector3d> m = NaturalSplineCurvatures(k);
  // Every gap frame lies in the knot interval [j, j + 1] that spans the gap.
  const std::size_t j = static_cast<std::size_t>(k.before) - 1;
  const double t0 = k.t[j];
  const double t1 = k.t[j + 1];
  const double h = t1 - t0;
  result.positions.reserve(static_cast<std::size_t>(length_frames));
  for (int i = 0; i < length_frames; ++i) {
    const double a = t1 - i;  // distance to the right knot
    const double b = i - t0;  // distance to the left knot
    result.positions.push_back((m[j] * a * a * a + m[j + 1] * b * b * b) / (6.0 * h) +
                               (k.p[j] / h - m[j] * h / 6.0) * a +
                               (k.p[j + 1] / h - m[j + 1] * h / 6.0) * b);
  }
  return result;
}

FillResult FillOffline(FillMethod method, const io::PointRecording& recording, int point,
                       int start_frame, int length_frames, const FillOptions& options) {
  switch (method) {
    case FillMethod::kLinear:
      return FillLinear(recording, point, start_frame, length_frames);
    case FillMethod::kCubicSpline:
      return FillCubicSpline(recording, point, start_frame, length_frames, options);
  }
  throw std::invalid_argument("unknown fill method");
}

}  // namespace skel::eval
