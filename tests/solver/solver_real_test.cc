// The solver on whole recordings: the real ones in ../shared/data/mocap (skipped when absent)
// and the project's own procedural performer. Proves that the per-frame path allocates nothing
// across thousands of frames, and that real occlusions (03_rolling) are bridged.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>

#include "core/io/c3d.h"
#include "core/solver/solver.h"
#include "core/synth/procedural_performer.h"
#include "daemon/config/markerset_loader.h"
#include "tests/support/alloc_counter.h"

namespace skel {
namespace {

const std::filesystem::path kMocap = std::filesystem::path(SKEL_SHARED_DATA_DIR) / "mocap";
const std::string kSets = std::string(SKEL_CONFIG_DIR) + "/markersets/";

// Runs the solver over every frame; returns allocations made after the first frame.
std::uint64_t AllocationsAfterFirstFrame(const io::PointRecording& rec, const MarkerSet& set,
                                         const std::string& predictor) {
  const MarkerBinding binding = BindMarkers(set, rec.labels);
  SolverOptions options;
  options.predictor = predictor;
  options.prediction.rate_hz = rec.rate_hz;
  Solver solver(set, options);
  MarkerFrame frame;
  FillMarkerFrame(rec, binding, 0, frame);
  solver.Step(frame);
  testing::AllocationCounter counter;
  for (int f = 1; f < rec.frame_count; ++f) {
    FillMarkerFrame(rec, binding, f, frame);
    solver.Step(frame);
  }
  return counter.count();
}

TEST(SolverRecordings, NoAllocationOnTheProceduralPerformer) {
  const MarkerSet suit = config::LoadMarkerSet(kSets + "phasespace-47.toml");
  synth::ProceduralOptions o;
  o.seconds = 30;
  o.gaps = 200;
  const io::PointRecording rec = synth::MakeProceduralPerformer(suit, o);
  for (auto name : predict::PredictorNames()) {
    EXPECT_EQ(AllocationsAfterFirstFrame(rec, suit, std::string(name)), 0U) << name;
  }
}

TEST(SolverRecordings, NoAllocationOnARealRecordingWithRealGaps) {
  const auto path = kMocap / "03_rolling.c3d";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent (../shared not here)";
  const io::C3dFile file = io::ReadC3d(path.string());
  const MarkerSet set = config::LoadMarkerSet(kSets + "qualisys-rolling-68.toml");
  EXPECT_EQ(AllocationsAfterFirstFrame(file.points, set, "ukf"), 0U);
}

TEST(SolverRecordings, RollingGapsAreBridgedWhereNeighboursRemain) {
  const auto path = kMocap / "03_rolling.c3d";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent (../shared not here)";
  const io::C3dFile file = io::ReadC3d(path.string());
  const io::PointRecording& rec = file.points;
  const MarkerSet set = config::LoadMarkerSet(kSets + "qualisys-rolling-68.toml");
  const MarkerBinding binding = BindMarkers(set, rec.labels);
  ASSERT_TRUE(binding.unbound.empty());
  SolverOptions options;
  options.prediction.rate_hz = rec.rate_hz;
  Solver solver(set, options);
  MarkerFrame frame;
  std::vector<char> seen(set.markers().size(), 0);
  std::array<long long, kMarkerStateCount> states{};
  long long bridged = 0;
  for (int f = 0; f < rec.frame_count; ++f) {
    FillMarkerFrame(rec, binding, f, frame);
    const SolvedFrame& out = solver.Step(frame);
    for (std::size_t m = 0; m < out.markers.size(); ++m) {
      const MarkerEstimate& e = out.markers[m];
      ASSERT_TRUE(e.p_WM.allFinite()) << f << " " << m;
      ++states[static_cast<std::size_t>(e.state)];
      if (frame.markers[m].measured) {
        seen[m] = 1;
        continue;
      }
      // A missing marker that has been seen and has a measured neighbour on one of its
      // segments must be constrained by them, never lost.
      bool neighbour = false;
      for (int s : set.marker_segments()[m]) {
        for (int k : set.segments()[static_cast<std::size_t>(s)].markers) {
          neighbour = neighbour || (k != static_cast<int>(m) &&
                                    frame.markers[static_cast<std::size_t>(k)].measured);
        }
      }
      if (seen[m] && neighbour) {
        ++bridged;
        EXPECT_NE(e.state, MarkerState::kLost) << "frame " << f << " marker " << m;
        EXPECT_NE(e.state, MarkerState::kUnknown) << "frame " << f << " marker " << m;
      }
    }
  }
  EXPECT_GT(bridged, 20000);  // SOURCES: 35,965 missing samples
  for (std::size_t s = 0; s < states.size(); ++s) {
    if (states[s] > 0)
      std::printf("  %-12s %lld\n", ToString(static_cast<MarkerState>(s)), states[s]);
  }
}

}  // namespace
}  // namespace skel
