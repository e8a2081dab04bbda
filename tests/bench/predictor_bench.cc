// Per-frame marker prediction for the 47-marker PhaseSpace suit (DESIGN 3.1 target: under 30 us
// per frame), on the procedural performer with occlusion gaps, for every predictor; and the whole
// solver (prediction, segment poses, joint centres; target under 50 us). Reports Google
// Benchmark's mean plus the median, p99 and max of the individual frame times.
//   build/release/tests/predictor_bench --benchmark_repetitions=3
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>

#include "core/solver/solver.h"
#include "core/synth/procedural_performer.h"
#include "tests/support/phasespace_suit.h"

namespace skel {
namespace {

MarkerSet Suit() { return testing::PhaseSpaceSuit(); }

void BM_Frame(benchmark::State& state, const char* predictor, bool skeleton) {
  const MarkerSet suit = Suit();
  synth::ProceduralOptions o;
  o.seconds = 60;
  o.gaps = 400;  // about 10 % of the samples missing, in gaps of 0.1-1 s
  const io::PointRecording rec = synth::MakeProceduralPerformer(suit, o);
  const MarkerBinding binding = BindMarkers(suit, rec.labels);
  std::vector<MarkerFrame> frames(static_cast<std::size_t>(rec.frame_count));
  for (int f = 0; f < rec.frame_count; ++f)
    FillMarkerFrame(rec, binding, f, frames[static_cast<std::size_t>(f)]);
  SolverOptions options;
  options.predictor = predictor;
  options.solve_skeleton = skeleton;
  Solver solver(suit, options);
  std::vector<double> ns;
  ns.reserve(1 << 20);
  std::size_t f = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(solver.Step(frames[f]));
    const auto t1 = std::chrono::steady_clock::now();
    if (ns.size() < ns.capacity())
      ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    if (++f == frames.size()) {
      f = 0;
      solver.Reset();
    }
  }
  std::sort(ns.begin(), ns.end());
  if (!ns.empty()) {
    state.counters["median_us"] = ns[ns.size() / 2] / 1000.0;
    state.counters["p99_us"] =
        ns[static_cast<std::size_t>(0.99 * static_cast<double>(ns.size() - 1))] / 1000.0;
    state.counters["max_us"] = ns.back() / 1000.0;
  }
  state.counters["markers"] = static_cast<double>(suit.markers().size());
}

void BM_PredictFrame(benchmark::State& state, const char* predictor) {
  BM_Frame(state, predictor, false);
}
void BM_SolveFrame(benchmark::State& state, const char* predictor) {
  BM_Frame(state, predictor, true);
}

BENCHMARK_CAPTURE(BM_SolveFrame, ukf, "ukf")->MinTime(2.0);
BENCHMARK_CAPTURE(BM_PredictFrame, ukf, "ukf")->MinTime(2.0);
BENCHMARK_CAPTURE(BM_PredictFrame, hold, "hold")->MinTime(0.5);
BENCHMARK_CAPTURE(BM_PredictFrame, cv, "cv")->MinTime(0.5);
BENCHMARK_CAPTURE(BM_PredictFrame, rigid, "rigid")->MinTime(0.5);
BENCHMARK_CAPTURE(BM_PredictFrame, skeleton_rigid, "skeleton-rigid")->MinTime(0.5);

}  // namespace
}  // namespace skel

BENCHMARK_MAIN();
