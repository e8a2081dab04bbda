// The solver's skeleton (segment poses, joint centres, start-up, resets, marker-set replacement)
// on the project's procedural performer, whose joints are exact ball joints with known centres.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/solver/solver.h"
#include "core/synth/procedural_performer.h"
#include "tests/support/alloc_counter.h"
#include "tests/support/phasespace_suit.h"

namespace skel {
namespace {

struct JointErrors {
  // Per joint: squared error sums and counts over t >= from_s, and whether it was ever lost.
  std::array<double, kStandardJoints.size()> sum2{};
  std::array<int, kStandardJoints.size()> count{};
  std::array<int, kStandardJoints.size()> uninitialised_after{};
  double rms(std::size_t j) const { return count[j] > 0 ? std::sqrt(sum2[j] / count[j]) : NAN; }
  double median() const {
    std::array<double, kStandardJoints.size()> r;
    for (std::size_t j = 0; j < r.size(); ++j) r[j] = rms(j);
    std::sort(r.begin(), r.end());
    return 0.5 * (r[6] + r[7]);
  }
  double worst() const {
    double w = 0;
    for (std::size_t j = 0; j < count.size(); ++j) w = std::max(w, rms(j));
    return w;
  }
};

JointErrors SolveProcedural(const MarkerSet& suit, const synth::ProceduralOptions& o, double from_s,
                    Solver* solver_out = nullptr) {
  const io::PointRecording rec = synth::MakeProceduralPerformer(suit, o);
  const MarkerBinding binding = BindMarkers(suit, rec.labels);
  SolverOptions options;
  options.prediction.rate_hz = rec.rate_hz;
  Solver local(suit, options);
  Solver& solver = solver_out != nullptr ? *solver_out : local;
  MarkerFrame frame;
  JointErrors run;
  for (int f = 0; f < rec.frame_count; ++f) {
    FillMarkerFrame(rec, binding, f, frame);
    const SolvedFrame& out = solver.Step(frame);
    const double t = f / rec.rate_hz;
    if (t < from_s) continue;
    const auto truth = synth::ProceduralJointCentres(t);
    for (std::size_t j = 0; j < truth.size(); ++j) {
      const JointEstimate& e = out.joints[j];
      if (e.state == JointState::kUninitialised) {
        ++run.uninitialised_after[j];
        continue;
      }
      run.sum2[j] += (e.p_WJ - truth[j]).squaredNorm();
      ++run.count[j];
    }
  }
  return run;
}

TEST(Skeleton, ProceduralJointCentresAreRecovered) {
  const MarkerSet suit = testing::PhaseSpaceSuit();
  synth::ProceduralOptions o;
  o.seconds = 12;
  o.gaps = 0;
  o.noise_mm = 0.5;
  const JointErrors after2 = SolveProcedural(suit, o, 2.0);
  const JointErrors after10 = SolveProcedural(suit, o, 10.0);
  for (std::size_t j = 0; j < kStandardJoints.size(); ++j) {
    std::printf("%-11s after 2 s %6.2f mm (uninit %d)   after 10 s %6.2f mm\n",
                std::string(kStandardJoints[j].name).c_str(), after2.rms(j),
                after2.uninitialised_after[j], after10.rms(j));
  }
  std::printf("median after 2 s %.2f, after 10 s %.2f; worst %.2f / %.2f\n", after2.median(),
              after10.median(), after2.worst(), after10.worst());
  EXPECT_LT(after2.median(), 10.0);
  EXPECT_LT(after10.median(), 5.0);
}

}  // namespace
}  // namespace skel
