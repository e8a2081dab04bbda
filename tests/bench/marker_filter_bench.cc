// Per-frame cost of marker prediction: Predict + Update for the 47 markers of one frame.
//
// Each benchmark iteration is one frame. Besides Google Benchmark's mean, every frame is timed
// on its own (steady_clock) and the distribution is reported as counters: median, p90, p99 and
// max microseconds per frame, and heap allocations per frame (tests/support/alloc_counter).
// BM_MachineJitter times a fixed loop the same way, to tell the filter's tail from the
// machine's.
//
//   marker_filter_bench --benchmark_min_time=2
//
// Markers move on periodic circles with a vertical oscillation (0.5 to 3 m/s), with 1 mm noise.
// "Typical" frames: 40 measured markers, 4 filled from two distance constraints plus a rigid
// transfer, 2 with a ray and a distance, 1 with nothing. "Full" frames: every marker with
// the largest stacked measurement (position, two distances, ray: 7 rows).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "core/predict/marker_filter.h"
#include "tests/support/alloc_counter.h"

namespace skel::predict {
namespace {

constexpr int kMarkers = 47;
constexpr double kRateHz = 120.0;
constexpr double kDt = 1.0 / kRateHz;
constexpr int kCycleFrames = 1200;  // every path repeats after 10 s

struct Path {
  Eigen::Vector3d center;
  double radius_mm;
  double omega;      // rad/s, a whole number of turns per cycle
  double bob_mm;     // vertical oscillation amplitude
  double bob_omega;  // rad/s, a whole number of periods per cycle
  double phase;

  [[nodiscard]] Eigen::Vector3d Position(int frame) const {
    const double t = frame * kDt;
    return center + Eigen::Vector3d(radius_mm * std::cos(omega * t + phase),
                                    radius_mm * std::sin(omega * t + phase),
                                    bob_mm * std::sin(bob_omega * t));
  }
};

class Scene {
 public:
  Scene() {
    std::mt19937_64 rng(47);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    constexpr double kCycleS = kCycleFrames * kDt;
    constexpr double kTwoPi = 2.0 * std::numbers::pi;
    for (Path& path : paths_) {
      path.center = Eigen::Vector3d(2000.0 * uniform(rng) - 1000.0, 2000.0 * uniform(rng) - 1000.0,
                                    200.0 + 1500.0 * uniform(rng));
      path.radius_mm = 100.0 + 300.0 * uniform(rng);
      // 0.5 to 3 m/s: pick the turns per cycle that give about that speed.
      const double speed = 500.0 + 2500.0 * uniform(rng);
      const double turns = std::max(1.0, std::round(speed / (kTwoPi * path.radius_mm) * kCycleS));
      path.omega = kTwoPi * turns / kCycleS;
      path.bob_mm = 50.0 * uniform(rng);
      path.bob_omega = kTwoPi * std::round(1.0 + 9.0 * uniform(rng)) / kCycleS;
      path.phase = kTwoPi * uniform(rng);
    }
    // Truth and noise are tabulated so that the timed loop does filtering, not trigonometry.
    noise_.resize(static_cast<std::size_t>(kCycleFrames) * kMarkers);
    truth_.resize(static_cast<std::size_t>(kCycleFrames) * kMarkers);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (Eigen::Vector3d& n : noise_) n = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    for (int k = 0; k < kCycleFrames; ++k) {
      for (int m = 0; m < kMarkers; ++m) {
        truth_[static_cast<std::size_t>(k * kMarkers + m)] =
            paths_[static_cast<std::size_t>(m)].Position(k);
      }
    }
    for (int m = 0; m < kMarkers; ++m) {
      filters_[static_cast<std::size_t>(m)].Initialize(Position(0, m), 1.0);
    }
  }

  [[nodiscard]] const Eigen::Vector3d& Position(int frame, int marker) const {
    return truth_[static_cast<std::size_t>((frame % kCycleFrames) * kMarkers + marker)];
  }

  // One frame: Predict and Update every marker. Returns the rows fused (to keep the work alive).
  int Step(bool full) {
    ++frame_;
    int rows = 0;
    for (int m = 0; m < kMarkers; ++m) {
      MarkerFilter& filter = filters_[static_cast<std::size_t>(m)];
      const Eigen::Vector3d& truth = Position(frame_, m);
      const Eigen::Vector3d z =
          truth + noise_[static_cast<std::size_t>((frame_ % kCycleFrames) * kMarkers + m)];
      const int neighbour_a = (m + 1) % kMarkers;
      const int neighbour_b = (m + 2) % kMarkers;
      const Eigen::Vector3d& p_a = Position(frame_, neighbour_a);
      const Eigen::Vector3d& p_b = Position(frame_, neighbour_b);
      Measurement measurement;
      const int kind = full ? 0 : (m + frame_) % kMarkers;
      if (full) {
        measurement.SetPosition(z, 1.0);
        measurement.AddDistance(p_a, (truth - p_a).norm(), 2.0);
        measurement.AddDistance(p_b, (truth - p_b).norm(), 2.0);
        measurement.SetRay(truth + Eigen::Vector3d(-3000.0, 500.0, 2000.0),
                           Eigen::Vector3d(3000.0, -500.0, -2000.0), 2.0);
      } else if (kind < 40) {
        measurement.SetPosition(z, 1.0);
      } else if (kind < 44) {
        measurement.SetPosition(z, 4.0);  // a rigid-transfer prediction
        measurement.AddDistance(p_a, (truth - p_a).norm(), 2.0);
        measurement.AddDistance(p_b, (truth - p_b).norm(), 2.0);
      } else if (kind < 46) {
        measurement.SetRay(truth + Eigen::Vector3d(-3000.0, 500.0, 2000.0),
                           Eigen::Vector3d(3000.0, -500.0, -2000.0), 2.0);
        measurement.AddDistance(p_a, (truth - p_a).norm(), 2.0);
      }  // else nothing: pure prediction
      filter.Predict(kDt);
      rows += filter.Update(measurement).rows_fused;
    }
    return rows;
  }

 private:
  std::array<Path, kMarkers> paths_;
  std::array<MarkerFilter, kMarkers> filters_;
  std::vector<Eigen::Vector3d> noise_;
  std::vector<Eigen::Vector3d> truth_;
  int frame_ = 0;
};

void RunFrames(benchmark::State& state, bool full) {
  Scene scene;
  for (int k = 0; k < 240; ++k) scene.Step(full);  // converge (2 s)
  std::vector<double> frame_us;
  frame_us.reserve(1 << 22);
  std::uint64_t allocations = 0;
  for (auto _ : state) {
    const skel::testing::AllocationCounter counter;
    const auto start = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(scene.Step(full));
    const auto stop = std::chrono::steady_clock::now();
    allocations += counter.count();
    if (frame_us.size() < frame_us.capacity()) {
      frame_us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
    }
  }
  std::sort(frame_us.begin(), frame_us.end());
  auto percentile = [&](double p) {
    if (frame_us.empty()) return 0.0;
    const auto index = static_cast<std::size_t>(p * static_cast<double>(frame_us.size() - 1));
    return frame_us[index];
  };
  state.counters["median_us"] = percentile(0.5);
  state.counters["p90_us"] = percentile(0.90);
  state.counters["p99_us"] = percentile(0.99);
  state.counters["max_us"] = frame_us.empty() ? 0.0 : frame_us.back();
  state.counters["allocs_per_frame"] =
      static_cast<double>(allocations) /
      static_cast<double>(std::max<std::int64_t>(1, static_cast<std::int64_t>(state.iterations())));
  state.counters["markers"] = kMarkers;
}

void BM_Frame47Typical(benchmark::State& state) { RunFrames(state, false); }
void BM_Frame47Full(benchmark::State& state) { RunFrames(state, true); }

// One marker, one measured position: the unit cost.
void BM_SingleMarkerPosition(benchmark::State& state) {
  MarkerFilter filter;
  filter.Initialize(Eigen::Vector3d::Zero(), 1.0);
  int k = 0;
  for (auto _ : state) {
    ++k;
    const double t = k * kDt;
    Measurement m;
    m.SetPosition(Eigen::Vector3d(300.0 * std::cos(6.0 * t), 300.0 * std::sin(6.0 * t), 0.0), 1.0);
    filter.Predict(kDt);
    benchmark::DoNotOptimize(filter.Update(m).rows_fused);
  }
}

// Predict alone and Update alone (a measured position), on one converged marker.

// A filter that has tracked a 300 mm circle at 6 rad/s for two seconds.
MarkerFilter ConvergedOnACircle() {
  MarkerFilter filter;
  filter.Initialize(Eigen::Vector3d::Zero(), 1.0);
  for (int k = 1; k < 240; ++k) {
    const double t = k * kDt;
    Measurement m;
    m.SetPosition(Eigen::Vector3d(300.0 * std::cos(6.0 * t), 300.0 * std::sin(6.0 * t), 0.0), 1.0);
    filter.Predict(kDt);
    filter.Update(m);
  }
  return filter;
}

void BM_SingleMarkerPredictOnly(benchmark::State& state) {
  MarkerFilter filter = ConvergedOnACircle();
  const StateVector x = filter.state();
  const StateCovariance P = filter.covariance();
  for (auto _ : state) {
    filter.SetState(x, P);
    benchmark::DoNotOptimize(filter.Predict(kDt).predicted);
  }
}

void BM_SingleMarkerUpdateOnly(benchmark::State& state) {
  MarkerFilter filter = ConvergedOnACircle();
  filter.Predict(kDt);
  const StateVector x = filter.state();
  const StateCovariance P = filter.covariance();
  Measurement m;
  m.SetPosition(x.segment<3>(0) + Eigen::Vector3d(0.5, -0.3, 0.2), 1.0);
  for (auto _ : state) {
    filter.SetState(x, P);
    benchmark::DoNotOptimize(filter.Update(m).rows_fused);
  }
}

// Update alone with a rigid-transfer position and two distances (5 rows, the general path).
void BM_SingleMarkerUpdateConstraintsOnly(benchmark::State& state) {
  MarkerFilter filter = ConvergedOnACircle();
  filter.Predict(kDt);
  const StateVector x = filter.state();
  const StateCovariance P = filter.covariance();
  const Eigen::Vector3d p = x.segment<3>(0);
  Measurement m;
  m.SetPosition(p + Eigen::Vector3d(0.5, -0.3, 0.2), 4.0);
  m.AddDistance(p + Eigen::Vector3d(200.0, 0.0, 0.0), 201.0, 2.0);
  m.AddDistance(p + Eigen::Vector3d(0.0, 150.0, 0.0), 149.0, 2.0);
  for (auto _ : state) {
    filter.SetState(x, P);
    benchmark::DoNotOptimize(filter.Update(m).rows_fused);
  }
}

// The machine's own jitter, for reading the p99 of the frames above: a fixed arithmetic loop of
// about one typical frame's duration (no memory traffic, no allocation), timed the same way. On
// a virtual machine its p99 shows the stalls that every frame pays, whatever it computes.
void BM_MachineJitter(benchmark::State& state) {
  std::vector<double> loop_us;
  loop_us.reserve(1 << 22);
  double x = 1.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < 7000; ++i) x = x * 1.0000001 + 1e-9;
    benchmark::DoNotOptimize(x);
    const auto stop = std::chrono::steady_clock::now();
    if (loop_us.size() < loop_us.capacity()) {
      loop_us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
    }
  }
  std::sort(loop_us.begin(), loop_us.end());
  if (loop_us.empty()) return;
  state.counters["median_us"] = loop_us[loop_us.size() / 2];
  state.counters["p90_us"] = loop_us[static_cast<std::size_t>(0.90 * (loop_us.size() - 1))];
  state.counters["p99_us"] = loop_us[static_cast<std::size_t>(0.99 * (loop_us.size() - 1))];
  state.counters["max_us"] = loop_us.back();
}

BENCHMARK(BM_Frame47Typical)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Frame47Full)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SingleMarkerPosition)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_SingleMarkerPredictOnly)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_SingleMarkerUpdateOnly)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_SingleMarkerUpdateConstraintsOnly)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_MachineJitter)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace skel::predict

BENCHMARK_MAIN();
