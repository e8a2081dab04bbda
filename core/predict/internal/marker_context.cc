#include "core/predict/internal/marker_context.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>

#include "core/pose/horn.h"

namespace skel::predict::internal {
namespace {

// Tree distance (in joints) from segment `from` to every segment; -1 if unreachable.
std::vector<int> SegmentDistances(const MarkerSet& set, int from) {
  std::vector<int> dist(set.segments().size(), -1);
  std::deque<int> queue{from};
  dist[static_cast<std::size_t>(from)] = 0;
  while (!queue.empty()) {
    const int s = queue.front();
    queue.pop_front();
    for (const Joint& j : set.joints()) {
      const int other = j.parent == s ? j.child : (j.child == s ? j.parent : -1);
      if (other >= 0 && dist[static_cast<std::size_t>(other)] < 0) {
        dist[static_cast<std::size_t>(other)] = dist[static_cast<std::size_t>(s)] + 1;
        queue.push_back(other);
      }
    }
  }
  return dist;
}

bool Finite(const Eigen::Vector3d& p) { return p.allFinite(); }

}  // namespace

MarkerContext::MarkerContext(const MarkerSet& set, const PredictorOptions& options)
    : options_(options) {
  const std::size_t n = set.markers().size();
  clean_.resize(n);
  neighbours_.resize(n);
  nearby_segments_markers_.resize(n);
  for (std::size_t m = 0; m < n; ++m) {
    for (int s : set.marker_segments()[m]) {
      std::vector<Neighbour> list;
      for (int k : set.segments()[static_cast<std::size_t>(s)].markers) {
        if (k == static_cast<int>(m)) continue;
        const auto a = std::min<int>(static_cast<int>(m), k);
        const auto b = std::max<int>(static_cast<int>(m), k);
        auto it = std::find(pairs_.begin(), pairs_.end(), std::pair<int, int>{a, b});
        if (it == pairs_.end()) {
          pairs_.emplace_back(a, b);
          it = pairs_.end() - 1;
        }
        list.push_back({k, static_cast<int>(it - pairs_.begin())});
      }
      neighbours_[m].push_back(std::move(list));
    }
    // Other segments, nearest first in the joint tree (ties in marker-set order).
    std::vector<std::pair<int, int>> order;  // (distance, segment)
    std::vector<int> best(set.segments().size(), -1);
    for (int s : set.marker_segments()[m]) {
      const std::vector<int> d = SegmentDistances(set, s);
      for (std::size_t t = 0; t < d.size(); ++t) {
        if (d[t] > 0 && (best[t] < 0 || d[t] < best[t])) best[t] = d[t];
      }
    }
    for (int s : set.marker_segments()[m]) best[static_cast<std::size_t>(s)] = -1;
    for (std::size_t t = 0; t < best.size(); ++t) {
      if (best[t] > 0) order.emplace_back(best[t], static_cast<int>(t));
    }
    std::stable_sort(order.begin(), order.end());
    for (const auto& [distance, s] : order) {
      std::vector<int> group;
      for (int k : set.segments()[static_cast<std::size_t>(s)].markers) {
        if (k != static_cast<int>(m)) group.push_back(k);
      }
      nearby_segments_markers_[m].push_back(std::move(group));
    }
  }
  distances_.resize(pairs_.size());
  previous_.assign(n, Eigen::Vector3d::Zero());
  previous_measured_.assign(n, 0);
  snapshot_.assign(n * n, Eigen::Vector3d::Zero());
  snapshot_measured_.assign(n * n, 0);
  has_snapshot_.assign(n, 0);
  since_measured_.assign(n, 0.0);
}

bool MarkerContext::BeginFrame(const MarkerFrame& in, PredictorCounters& counters) {
  ++counters.frames;
  const double nominal = 1.0 / options_.rate_hz;
  dt_ = nominal;
  if (have_time_) {
    const double dt = in.time_s - last_time_s_;
    if (std::isfinite(dt) && dt > 0.0 && dt < 10.0) {
      dt_ = dt;
    } else {
      ++counters.bad_frame_times;
    }
  }
  if (std::isfinite(in.time_s)) {
    last_time_s_ = have_time_ && !(in.time_s > last_time_s_) ? last_time_s_ + nominal : in.time_s;
    have_time_ = true;
  }
  const bool right_size = in.markers.size() == clean_.size();
  if (!right_size) ++counters.rejected_frames;
  for (std::size_t m = 0; m < clean_.size(); ++m) {
    MarkerInput& c = clean_[m];
    if (!right_size) {
      c.measured = false;
      c.has_ray = false;
      continue;
    }
    c = in.markers[m];
    if (c.measured &&
        (!Finite(c.p_WM) || c.p_WM.cwiseAbs().maxCoeff() > options_.max_abs_coordinate_mm)) {
      c.measured = false;
      ++counters.invalid_samples;
    }
    if (c.has_ray && (!Finite(c.ray_p_WO) || !Finite(c.ray_u_W) || !(c.ray_u_W.norm() > 1e-9) ||
                      c.ray_p_WO.cwiseAbs().maxCoeff() > options_.max_abs_coordinate_mm)) {
      c.has_ray = false;
      ++counters.invalid_samples;
    }
  }
  // Markers that were measured last frame and are not now: keep where everything was then.
  const std::size_t n = clean_.size();
  for (std::size_t m = 0; m < n; ++m) {
    if (clean_[m].measured) {
      since_measured_[m] = 0.0;
      continue;
    }
    since_measured_[m] += dt_;
    if (previous_measured_[m] == 0) continue;
    std::copy(previous_.begin(), previous_.end(), snapshot_.begin() + static_cast<long>(m * n));
    std::copy(previous_measured_.begin(), previous_measured_.end(),
              snapshot_measured_.begin() + static_cast<long>(m * n));
    has_snapshot_[m] = 1;
  }
  return right_size;
}

void MarkerContext::EndFrame(std::span<const MarkerEstimate> out) {
  for (std::size_t i = 0; i < pairs_.size(); ++i) {
    const auto [a, b] = pairs_[i];
    if (measured(a) && measured(b)) {
      distances_[i].Add((input(a).p_WM - input(b).p_WM).norm());
    }
  }
  for (std::size_t m = 0; m < clean_.size(); ++m) {
    previous_[m] = out[m].p_WM;
    previous_measured_[m] = clean_[m].measured ? 1 : 0;
  }
}

void MarkerContext::ForgetMarker(int marker) {
  const auto m = static_cast<std::size_t>(marker);
  has_snapshot_[m] = 0;
  previous_measured_[m] = 0;
  since_measured_[m] = 0.0;
  for (std::size_t i = 0; i < pairs_.size(); ++i) {
    if (pairs_[i].first == marker || pairs_[i].second == marker) distances_[i] = {};
  }
}

int MarkerContext::MeasuredNeighbours(int m) const {
  int best = 0;
  for (const auto& list : neighbours_[static_cast<std::size_t>(m)]) {
    int count = 0;
    for (const Neighbour& k : list) count += measured(k.marker) ? 1 : 0;
    best = std::max(best, count);
  }
  return best;
}

bool MarkerContext::TransferFrom(int m, std::span<const int> helpers, Eigen::Vector3d* p_WM,
                                 double* rms) const {
  std::array<Eigen::Vector3d, pose::kMaxHornPoints> reference;
  std::array<Eigen::Vector3d, pose::kMaxHornPoints> current;
  int count = 0;
  for (int k : helpers) {
    if (count == pose::kMaxHornPoints) break;
    if (!measured(k) || !snapshot_measured(m, k)) continue;
    reference[static_cast<std::size_t>(count)] = snapshot(m, k);
    current[static_cast<std::size_t>(count)] = input(k).p_WM;
    ++count;
  }
  const pose::HornResult fit =
      pose::AbsoluteOrientation(reference.data(), current.data(), nullptr, count);
  if (!fit.ok) return false;
  *p_WM = fit.Apply(snapshot(m, m));
  *rms = fit.rms_residual_mm;
  return Finite(*p_WM);
}

bool MarkerContext::RigidTransfer(int m, Eigen::Vector3d* p_WM, double* sigma_mm) const {
  if (!has_snapshot(m)) return false;
  const auto& lists = neighbours_[static_cast<std::size_t>(m)];
  std::array<int, pose::kMaxHornPoints> helpers{};
  double best_sigma = 0.0;
  bool found = false;
  for (const auto& list : lists) {
    int count = 0;
    double spread = 0.0;
    for (const Neighbour& k : list) {
      if (count == pose::kMaxHornPoints || !measured(k.marker) || !snapshot_measured(m, k.marker)) {
        continue;
      }
      helpers[static_cast<std::size_t>(count++)] = k.marker;
      spread += distances_[static_cast<std::size_t>(k.pair)].variance();
    }
    if (count < 3) continue;
    Eigen::Vector3d p;
    double rms = 0.0;
    if (!TransferFrom(m, std::span<const int>(helpers.data(), static_cast<std::size_t>(count)), &p,
                      &rms)) {
      continue;
    }
    const double floor = options_.rigid_sigma_floor_mm;
    const double sigma = std::sqrt(rms * rms + spread / count + floor * floor);
    if (!found || sigma < best_sigma) {
      *p_WM = p;
      best_sigma = sigma;
      found = true;
    }
  }
  if (found) *sigma_mm = best_sigma;
  return found;
}

bool MarkerContext::PartialRigidTransfer(int m, Eigen::Vector3d* p_WM) const {
  if (!has_snapshot(m)) return false;
  // The segment with the most usable neighbours: two give the smallest rotation, one a shift.
  int first = -1;
  int second = -1;
  for (const auto& list : neighbours_[static_cast<std::size_t>(m)]) {
    int a = -1;
    int b = -1;
    for (const Neighbour& k : list) {
      if (!measured(k.marker) || !snapshot_measured(m, k.marker)) continue;
      if (a < 0) {
        a = k.marker;
      } else if (b < 0) {
        b = k.marker;
      }
    }
    if (a >= 0 && (first < 0 || (b >= 0 && second < 0))) {
      first = a;
      second = b;
    }
  }
  if (first < 0) return false;
  if (second < 0) {
    *p_WM = snapshot(m, m) + (input(first).p_WM - snapshot(m, first));
    return true;
  }
  const pose::HornResult fit = pose::TwoPointTransfer(snapshot(m, first), snapshot(m, second),
                                                      input(first).p_WM, input(second).p_WM);
  if (!fit.ok) return false;
  *p_WM = fit.Apply(snapshot(m, m));
  return true;
}

int MarkerContext::AddDistanceConstraints(int m, Measurement* z) const {
  // The (up to) kMaxDistanceConstraints measured neighbours, over all of m's segments, with the
  // most rigid known distance to m.
  std::array<const Neighbour*, kMaxDistanceConstraints> chosen{};
  std::array<double, kMaxDistanceConstraints> variance{};
  int count = 0;
  for (const auto& list : neighbours_[static_cast<std::size_t>(m)]) {
    for (const Neighbour& k : list) {
      const RunningDistance& d = distances_[static_cast<std::size_t>(k.pair)];
      if (!measured(k.marker) || d.count < options_.min_distance_samples) continue;
      bool duplicate = false;
      for (int i = 0; i < count; ++i) {
        duplicate = duplicate || chosen[static_cast<std::size_t>(i)]->marker == k.marker;
      }
      if (duplicate) continue;
      const double v = d.variance();
      std::size_t slot = static_cast<std::size_t>(count);
      if (count == kMaxDistanceConstraints) {
        slot = static_cast<std::size_t>(std::max_element(variance.begin(), variance.end()) -
                                        variance.begin());
        if (v >= variance[slot]) continue;
      } else {
        ++count;
      }
      chosen[slot] = &k;
      variance[slot] = v;
    }
  }
  const double floor2 = options_.distance_sigma_floor_mm * options_.distance_sigma_floor_mm;
  const double meas2 = options_.measurement_sigma_mm * options_.measurement_sigma_mm;
  for (int i = 0; i < count; ++i) {
    const Neighbour& k = *chosen[static_cast<std::size_t>(i)];
    const RunningDistance& d = distances_[static_cast<std::size_t>(k.pair)];
    z->AddDistance(input(k.marker).p_WM, d.mean, std::sqrt(d.variance() + floor2 + meas2));
  }
  return count;
}

bool MarkerContext::SkeletonTransfer(int m, Eigen::Vector3d* p_WM) const {
  if (!has_snapshot(m)) return false;
  double rms = 0.0;
  for (const auto& group : nearby_segments_markers_[static_cast<std::size_t>(m)]) {
    if (TransferFrom(m, group, p_WM, &rms)) return true;
  }
  return false;
}

}  // namespace skel::predict::internal

namespace skel::predict::internal {

void MarkerContext::TakeFrom(const MarkerContext& from, std::span<const int> old_of_new) {
  const std::size_t n = clean_.size();
  const std::size_t old_n = from.clean_.size();
  const auto old = [&](std::size_t m) { return m < old_of_new.size() ? old_of_new[m] : -1; };
  dt_ = from.dt_;
  last_time_s_ = from.last_time_s_;
  have_time_ = from.have_time_;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const int a = old(static_cast<std::size_t>(pairs_[p].first));
    const int b = old(static_cast<std::size_t>(pairs_[p].second));
    if (a < 0 || b < 0) continue;
    const std::pair<int, int> key{std::min(a, b), std::max(a, b)};
    const auto it = std::find(from.pairs_.begin(), from.pairs_.end(), key);
    if (it != from.pairs_.end())
      distances_[p] = from.distances_[static_cast<std::size_t>(it - from.pairs_.begin())];
  }
  for (std::size_t m = 0; m < n; ++m) {
    const int a = old(m);
    if (a < 0 || static_cast<std::size_t>(a) >= old_n) continue;
    const auto oa = static_cast<std::size_t>(a);
    previous_[m] = from.previous_[oa];
    previous_measured_[m] = from.previous_measured_[oa];
    has_snapshot_[m] = from.has_snapshot_[oa];
    since_measured_[m] = from.since_measured_[oa];
    for (std::size_t k = 0; k < n; ++k) {
      const int b = old(k);
      const bool ok = b >= 0 && static_cast<std::size_t>(b) < old_n;
      snapshot_[m * n + k] =
          ok ? from.snapshot_[oa * old_n + static_cast<std::size_t>(b)] : Eigen::Vector3d::Zero();
      snapshot_measured_[m * n + k] =
          ok ? from.snapshot_measured_[oa * old_n + static_cast<std::size_t>(b)] : 0;
    }
  }
}

}  // namespace skel::predict::internal
