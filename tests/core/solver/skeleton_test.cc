// The solver's skeleton (segment poses, joint centres, start-up, resets, marker-set replacement,
// joint anchors for hidden segments) on the project's procedural performer, whose joints are
// exact ball joints with known centres.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include "core/solver/solver.h"
#include "core/synth/procedural_performer.h"
#include "tests/support/alloc_counter.h"
#include "tests/support/phasespace_suit.h"

namespace skel {
namespace {

constexpr std::size_t kJoints = kStandardJoints.size();

struct JointErrors {
  std::array<double, kJoints> sum2{};
  std::array<int, kJoints> count{};
  std::array<int, kJoints> uninitialised{};
  [[nodiscard]] double rms(std::size_t j) const {
    return count[j] > 0 ? std::sqrt(sum2[j] / count[j]) : std::nan("");
  }
};

io::PointRecording Performer(const MarkerSet& set, double seconds, int gaps = 0) {
  synth::ProceduralOptions o;
  o.seconds = seconds;
  o.gaps = gaps;
  o.noise_mm = 0.5;
  return synth::MakeProceduralPerformer(set, o);
}

// Runs `solver` over `rec`; `before(f, frame)` may change the input or the solver before frame f;
// errors of the solved joints against the truth count from from_s on.
JointErrors Solve(Solver& solver, const io::PointRecording& rec, double from_s,
                  const std::function<void(int, MarkerFrame&)>& before = {}) {
  const MarkerBinding binding = BindMarkers(solver.markers(), rec.labels);
  MarkerFrame frame;
  JointErrors errors;
  for (int f = 0; f < rec.frame_count; ++f) {
    FillMarkerFrame(rec, binding, f, frame);
    if (before) before(f, frame);
    const SolvedFrame& out = solver.Step(frame);
    const double t = f / rec.rate_hz;
    if (t < from_s) continue;
    const auto truth = synth::ProceduralJointCentres(t);
    for (std::size_t j = 0; j < kJoints; ++j) {
      const JointEstimate& e = out.joints[j];
      if (e.state == JointState::kUninitialised) {
        ++errors.uninitialised[j];
        continue;
      }
      errors.sum2[j] += (e.p_WJ - truth[j]).squaredNorm();
      ++errors.count[j];
    }
  }
  return errors;
}

SolverOptions Options(double rate_hz) {
  SolverOptions options;
  options.prediction.rate_hz = rate_hz;
  return options;
}

TEST(Skeleton, ProceduralJointCentresAreRecovered) {
  const MarkerSet suit = testing::PhaseSpaceSuit();
  const io::PointRecording rec = Performer(suit, 14.0);
  Solver solver(suit, Options(rec.rate_hz));
  const JointErrors e = Solve(solver, rec, 10.0);
  int converged = 0;
  for (std::size_t j = 0; j < kJoints; ++j) {
    std::printf("%-11s %6.2f mm (%d frames uninitialised after 10 s)\n",
                std::string(kStandardJoints[j].name).c_str(), e.rms(j), e.uninitialised[j]);
    if (e.uninitialised[j] == 0) {
      ++converged;
      EXPECT_LT(e.rms(j), 6.0) << kStandardJoints[j].name;
    }
  }
  // Every joint of the performer moves about two axes, so every one converges.
  EXPECT_EQ(converged, 14);
  for (const char* name : {"r_hip", "l_hip", "r_knee", "l_knee", "r_elbow", "r_shoulder"}) {
    const auto j = static_cast<std::size_t>(*suit.FindJoint(name));
    EXPECT_EQ(e.uninitialised[j], 0) << name;
  }
}

TEST(Skeleton, SegmentsWaitForCompleteFramesThenInitialise) {
  const MarkerSet suit = testing::PhaseSpaceSuit();
  const io::PointRecording rec = Performer(suit, 1.0);
  Solver solver(suit, Options(rec.rate_hz));
  const MarkerBinding binding = BindMarkers(suit, rec.labels);
  const int head = *suit.FindSegment("head");
  MarkerFrame frame;
  for (int f = 0; f < 10; ++f) {
    FillMarkerFrame(rec, binding, f, frame);
    // The head's first marker is missing in frames 0-4.
    if (f < 5)
      frame.markers[static_cast<std::size_t>(suit.segments()[head].markers[0])].measured = false;
    const SolvedFrame& out = solver.Step(frame);
    const WaitingFor w = solver.skeleton().segment_waiting(head);
    if (f < 7) {  // complete from frame 5 on: initialises at the third complete frame (7)
      EXPECT_EQ(w, WaitingFor::kMarkers) << f;
      EXPECT_EQ(out.segments[static_cast<std::size_t>(head)].state, pose::SegmentState::kWaiting);
    } else {
      EXPECT_EQ(w, WaitingFor::kNothing) << f;
      EXPECT_EQ(out.segments[static_cast<std::size_t>(head)].state, pose::SegmentState::kTracked);
    }
    // Another segment never missed anything and is up from the third frame.
    EXPECT_EQ(solver.skeleton().segment_waiting(*suit.FindSegment("chest")),
              f >= 2 ? WaitingFor::kNothing : WaitingFor::kMarkers);
  }
  const int neck = *suit.FindJoint("neck");
  EXPECT_EQ(solver.skeleton().joint_waiting(neck), WaitingFor::kMotion);
  const std::vector<std::string> lines = solver.skeleton().Describe();
  ASSERT_EQ(lines.size(), suit.segments().size() + suit.joints().size());
  EXPECT_NE(lines[suit.segments().size() + static_cast<std::size_t>(neck)].find("motion"),
            std::string::npos);
}

TEST(Skeleton, AHeldPoseNeverConverges) {
  const MarkerSet suit = testing::PhaseSpaceSuit();
  // The performer's first frame, held for 5 s with fresh noise each frame.
  synth::ProceduralOptions o;
  o.seconds = 5.0;
  o.gaps = 0;
  o.noise_mm = 0.5;
  const io::PointRecording moving = synth::MakeProceduralPerformer(suit, o);
  io::PointRecording held = moving;
  const std::size_t stride = static_cast<std::size_t>(held.point_count()) * 3;
  for (int f = 1; f < held.frame_count; ++f) {
    for (std::size_t i = 0; i < stride; ++i) {
      // Frame 0 plus the noise difference between frame f and f-1's motion is not needed: the
      // noise of frame 0 alone, shifted by a small per-frame jitter.
      held.xyz[static_cast<std::size_t>(f) * stride + i] =
          held.xyz[i] +
          0.5F * static_cast<float>(std::sin(0.37 * f + 1.3 * static_cast<double>(i)));
    }
  }
  Solver solver(suit, Options(held.rate_hz));
  const JointErrors e = Solve(solver, held, 0.0);
  for (std::size_t j = 0; j < kJoints; ++j) {
    EXPECT_EQ(e.count[j], 0) << kStandardJoints[j].name << " converged on a held pose";
    EXPECT_EQ(solver.skeleton().joint_waiting(static_cast<int>(j)), WaitingFor::kMotion);
  }
  // Once it moves, the joints converge.
  Solver moving_solver(suit, Options(moving.rate_hz));
  const JointErrors m = Solve(moving_solver, moving, 4.0);
  EXPECT_GT(m.count[static_cast<std::size_t>(*suit.FindJoint("r_knee"))], 0);
}

TEST(Skeleton, ResetsClearOnlyWhatTheyName) {
  const MarkerSet suit = testing::PhaseSpaceSuit();
  const io::PointRecording rec = Performer(suit, 20.0);
  Solver solver(suit, Options(rec.rate_hz));
  const int lower_arm = *suit.FindSegment("r_lower_arm");
  const int elbow = *suit.FindJoint("r_elbow");
  const int wrist = *suit.FindJoint("r_wrist");
  const int knee = *suit.FindJoint("l_knee");
  const int hip = *suit.FindJoint("l_hip");
  const int reset_segment_at = static_cast<int>(10.0 * rec.rate_hz);
  const int reset_joint_at = reset_segment_at + 10;
  const MarkerBinding binding = BindMarkers(suit, rec.labels);
  MarkerFrame frame;
  for (int f = 0; f < rec.frame_count; ++f) {
    if (f == reset_segment_at) {
      for (int j : {elbow, wrist, knee, hip}) {
        ASSERT_NE(solver.last().joints[static_cast<std::size_t>(j)].state,
                  JointState::kUninitialised)
            << suit.joints()[static_cast<std::size_t>(j)].name << " before the reset";
      }
      testing::AllocationCounter counter;
      solver.ResetSegment(lower_arm);
      if (testing::CountsMalloc()) {
        EXPECT_EQ(counter.count(), 0U);
      }
    }
    if (f == reset_joint_at) solver.ResetJoint(knee);
    FillMarkerFrame(rec, binding, f, frame);
    const SolvedFrame& out = solver.Step(frame);
    if (f == reset_segment_at) {
      EXPECT_EQ(out.segments[static_cast<std::size_t>(lower_arm)].state,
                pose::SegmentState::kWaiting);
      EXPECT_EQ(out.joints[static_cast<std::size_t>(elbow)].state, JointState::kUninitialised);
      EXPECT_EQ(out.joints[static_cast<std::size_t>(wrist)].state, JointState::kUninitialised);
      EXPECT_NE(out.joints[static_cast<std::size_t>(knee)].state, JointState::kUninitialised);
    }
    if (f == reset_joint_at) {
      EXPECT_EQ(out.joints[static_cast<std::size_t>(knee)].state, JointState::kUninitialised);
      EXPECT_NE(out.joints[static_cast<std::size_t>(hip)].state, JointState::kUninitialised);
    }
  }
  // They re-initialise on their own.
  EXPECT_EQ(solver.skeleton().segment_waiting(lower_arm), WaitingFor::kNothing);
  EXPECT_NE(solver.last().joints[static_cast<std::size_t>(elbow)].state,
            JointState::kUninitialised);
  EXPECT_NE(solver.last().joints[static_cast<std::size_t>(knee)].state, JointState::kUninitialised);
}

// The suit with the right hand's markers listed in another order (an operator re-assigning
// them): the hand counts as changed.
MarkerSet ReassignedSuit() {
  MarkerSetSpec spec;
  const MarkerSet base = testing::PhaseSpaceSuit();
  spec.name = "phasespace-47-reassigned";
  for (const Segment& s : base.segments()) {
    MarkerSetSpec::SegmentSpec seg{s.name, {}};
    for (int m : s.markers) seg.markers.push_back(base.markers()[static_cast<std::size_t>(m)]);
    spec.segments.push_back(seg);
  }
  auto& hand = spec.segments[static_cast<std::size_t>(*base.FindSegment("r_hand"))];
  std::reverse(hand.markers.begin(), hand.markers.end());
  for (const Joint& j : base.joints()) {
    spec.joints.push_back({j.name, base.segments()[static_cast<std::size_t>(j.parent)].name,
                           base.segments()[static_cast<std::size_t>(j.child)].name});
  }
  return MarkerSet::Build(spec);
}

TEST(Skeleton, MarkerSetReplacementKeepsUnchangedSegments) {
  const MarkerSet suit = testing::PhaseSpaceSuit();
  const io::PointRecording rec = Performer(suit, 12.0);
  Solver solver(suit, Options(rec.rate_hz));
  const int switch_at = static_cast<int>(10.0 * rec.rate_hz);
  const MarkerSet reassigned = ReassignedSuit();
  std::vector<JointEstimate> before;
  std::optional<MarkerBinding> binding = BindMarkers(suit, rec.labels);
  MarkerFrame frame;
  for (int f = 0; f < rec.frame_count; ++f) {
    if (f == switch_at) {
      before = solver.last().joints;
      solver.ReplaceMarkerSet(reassigned);
      binding = BindMarkers(reassigned, rec.labels);
    }
    FillMarkerFrame(rec, *binding, f, frame);
    const SolvedFrame& out = solver.Step(frame);
    if (f != switch_at) continue;
    for (std::size_t j = 0; j < kJoints; ++j) {
      const std::string& name = reassigned.joints()[j].name;
      const bool touches_changed = name == "r_wrist";
      if (touches_changed) {
        EXPECT_EQ(out.joints[j].state, JointState::kUninitialised) << name;
      } else if (before[j].state != JointState::kUninitialised) {
        EXPECT_NE(out.joints[j].state, JointState::kUninitialised) << name << " lost its state";
        EXPECT_LT((out.joints[j].p_WJ - before[j].p_WJ).norm(), 30.0) << name;
      }
    }
    // Every marker, kept under its key, keeps its filter: nothing is unknown.
    for (const MarkerEstimate& m : out.markers) EXPECT_NE(m.state, MarkerState::kUnknown);
  }
  EXPECT_EQ(solver.skeleton().segment_waiting(*reassigned.FindSegment("r_hand")),
            WaitingFor::kNothing);
}

TEST(Skeleton, JointAnchorsHoldAHiddenSegmentOnItsJoints) {
  const MarkerSet suit = testing::PhaseSpaceSuit();
  const io::PointRecording rec = Performer(suit, 14.0);
  const int lower_arm = *suit.FindSegment("r_lower_arm");
  const auto& hidden = suit.segments()[static_cast<std::size_t>(lower_arm)].markers;
  const int from = static_cast<int>(10.0 * rec.rate_hz);
  const int to = static_cast<int>(12.0 * rec.rate_hz);
  const MarkerBinding binding = BindMarkers(suit, rec.labels);
  auto run = [&](bool anchors, std::array<int, kMarkerStateCount>* states) {
    SolverOptions options = Options(rec.rate_hz);
    options.joint_anchors = anchors;
    Solver solver(suit, options);
    MarkerFrame frame;
    double sum2 = 0.0;
    int n = 0;
    std::vector<JointEstimate> initialised_before;
    for (int f = 0; f < rec.frame_count; ++f) {
      FillMarkerFrame(rec, binding, f, frame);
      MarkerFrame truth = frame;
      if (f >= from && f < to) {
        for (int m : hidden) frame.markers[static_cast<std::size_t>(m)].measured = false;
      }
      const SolvedFrame& out = solver.Step(frame);
      if (f < from || f >= to) continue;
      for (int m : hidden) {
        sum2 += (out.markers[static_cast<std::size_t>(m)].p_WM -
                 truth.markers[static_cast<std::size_t>(m)].p_WM)
                    .squaredNorm();
        ++n;
        ++(*states)[static_cast<std::size_t>(out.markers[static_cast<std::size_t>(m)].state)];
      }
      if (f == from) initialised_before = out.joints;
      for (std::size_t j = 0; j < kJoints; ++j) {
        if (initialised_before[j].state == JointState::kUninitialised) continue;
        EXPECT_NE(out.joints[j].state, JointState::kUninitialised)
            << kStandardJoints[j].name << " was lost at frame " << f;
      }
    }
    return std::sqrt(sum2 / n);
  };
  std::array<int, kMarkerStateCount> with_states{}, without_states{};
  const double with = run(true, &with_states);
  const double without = run(false, &without_states);
  std::printf("hidden lower arm, 2 s: marker RMSE %.1f mm with joint anchors, %.1f without\n", with,
              without);
  EXPECT_LT(with, 0.5 * without);
  EXPECT_LT(with, 25.0);
  EXPECT_GT(with_states[static_cast<std::size_t>(MarkerState::kSkeleton)], 0);
}

// A set whose thighs have two markers each (like the CMU set): the hip is found by a sphere fit
// in the pelvis frame, and the thigh is posed from its two markers and that centre.
MarkerSet TwoMarkerThighs() {
  const MarkerSet base = testing::PhaseSpaceSuit();
  MarkerSetSpec spec;
  spec.name = "two-marker-thighs";
  for (const Segment& s : base.segments()) {
    MarkerSetSpec::SegmentSpec seg{s.name, {}};
    for (int m : s.markers) seg.markers.push_back(base.markers()[static_cast<std::size_t>(m)]);
    if (s.name.ends_with("upper_leg")) seg.markers.pop_back();
    spec.segments.push_back(seg);
  }
  for (const Joint& j : base.joints()) {
    spec.joints.push_back({j.name, base.segments()[static_cast<std::size_t>(j.parent)].name,
                           base.segments()[static_cast<std::size_t>(j.child)].name});
  }
  return MarkerSet::Build(spec);
}

TEST(Skeleton, TwoMarkerSegmentsArePosedWithTheirParentJoint) {
  const MarkerSet set = TwoMarkerThighs();
  const io::PointRecording rec = Performer(set, 14.0);
  Solver solver(set, Options(rec.rate_hz));
  const JointErrors e = Solve(solver, rec, 10.0);
  for (const char* name : {"r_hip", "l_hip", "r_knee", "l_knee"}) {
    const auto j = static_cast<std::size_t>(*set.FindJoint(name));
    std::printf("%s with two-marker thighs: %.2f mm\n", name, e.rms(j));
    EXPECT_EQ(e.uninitialised[j], 0) << name;
    EXPECT_LT(e.rms(j), 10.0) << name;
    EXPECT_EQ(solver.skeleton().joint_tracker(static_cast<int>(j)).mode(),
              std::string_view(name).ends_with("hip") ? joints::JointTracker::Mode::kSphere
                                                      : joints::JointTracker::Mode::kTwoPoses);
  }
  EXPECT_EQ(solver.skeleton().segment_waiting(*set.FindSegment("r_upper_leg")),
            WaitingFor::kNothing);
}

TEST(Skeleton, TheWholeSolverAllocatesNothingPerFrame) {
  const MarkerSet suit = testing::PhaseSpaceSuit();
  const io::PointRecording rec = Performer(suit, 12.0, 60);
  Solver solver(suit, Options(rec.rate_hz));
  const MarkerBinding binding = BindMarkers(suit, rec.labels);
  MarkerFrame frame;
  FillMarkerFrame(rec, binding, 0, frame);
  solver.Step(frame);
  const auto& hidden =
      suit.segments()[static_cast<std::size_t>(*suit.FindSegment("l_lower_leg"))].markers;
  testing::AllocationCounter counter;
  for (int f = 1; f < rec.frame_count; ++f) {
    FillMarkerFrame(rec, binding, f, frame);
    if (f > 1100 && f < 1300) {  // a whole segment hidden: the anchor path
      for (int m : hidden) frame.markers[static_cast<std::size_t>(m)].measured = false;
    }
    if (f == 1320) solver.ResetJoint(3);
    if (f == 1330) solver.ResetSegment(5);
    solver.Step(frame);
  }
  EXPECT_EQ(counter.count(), 0U);
}

}  // namespace
}  // namespace skel
