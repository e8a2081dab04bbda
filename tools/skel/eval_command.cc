// skel eval IN.c3d --markerset FILE [--seed S] [--gaps SPEC] [--json OUT]: hides seeded gaps in
// a complete recording, runs the solver's predictor and every baseline side by side over the
// same passes (causally, as live), and reports the error over exactly the hidden samples, next
// to offline interpolation that sees the end of each gap.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/eval/error_stats.h"
#include "core/eval/gap_injection.h"
#include "core/eval/offline_fill.h"
#include "core/io/c3d.h"
#include "core/solver/solver.h"
#include "daemon/config/markerset_loader.h"
#include "tools/skel/commands.h"
#include "tools/skel/json_writer.h"
#include "tools/skel/predictor_flags.h"
#include "tools/skel/progress.h"

namespace skel::tools {
namespace {

struct EvalOptions {
  std::string in;
  std::string markerset;
  std::uint64_t seed = 1;
  std::string gaps = std::string(eval::kDefaultGapSpec);
  std::string json;
  std::vector<std::string> predictors;
  std::vector<std::string> settings;
  bool per_gap = false;
  bool no_joint_anchors = false;
};

// Per gap and method: sum of squared errors and count, for --per-gap.
struct GapError {
  double sum2 = 0.0;
  int count = 0;
};

struct Timing {
  double median_us = 0, p99_us = 0, max_us = 0;
};

Timing Summarise(std::vector<double> us) {
  if (us.empty()) return {};
  std::sort(us.begin(), us.end());
  return {us[us.size() / 2],
          us[static_cast<std::size_t>(0.99 * static_cast<double>(us.size() - 1))], us.back()};
}

void PrintTable(const eval::ErrorStats& stats, const std::vector<std::string>& methods,
                const char* title, double eval::ErrorSummary::*field) {
  std::printf("\n%s (mm) over the hidden samples\n%-9s %-9s %8s", title, "kind", "length",
              "samples");
  for (const auto& m : methods) std::printf(" %14s", m.c_str());
  std::printf("\n");
  for (const eval::ErrorRow& row : stats.Rows()) {
    if (row.key.method != methods.front()) continue;
    std::printf("%-9s %-9s %8zu", row.key.kind.c_str(), row.key.bucket.c_str(), row.summary.count);
    for (const auto& m : methods) {
      const auto s = stats.Find(m, row.key.kind, row.key.bucket);
      std::printf(" %14.2f", s ? (*s).*field : std::nan(""));
    }
    std::printf("\n");
  }
}

void WriteJson(const std::string& path, const EvalOptions& o, const eval::ErrorStats& stats,
               const eval::InjectionPlan& plan, const Timing& timing, std::size_t hidden) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  JsonWriter j(out);
  j.BeginObject();
  j.Field("file", o.in);
  j.Field("markerset", o.markerset);
  j.Field("seed", static_cast<long long>(o.seed));
  j.Field("gaps", o.gaps);
  j.Field("passes", static_cast<int>(plan.passes.size()));
  j.Field("gaps_placed", static_cast<long long>(plan.placed()));
  j.Field("gaps_dropped", static_cast<int>(plan.dropped.size()));
  j.Field("hidden_samples", static_cast<long long>(hidden));
  j.Key("solver_time_us").BeginObject();
  j.Field("median", timing.median_us).Field("p99", timing.p99_us).Field("max", timing.max_us);
  j.EndObject();
  j.Key("rows").BeginArray();
  for (const eval::ErrorRow& row : stats.Rows()) {
    j.BeginObject();
    j.Field("method", row.key.method).Field("kind", row.key.kind).Field("length", row.key.bucket);
    j.Field("count", static_cast<long long>(row.summary.count));
    j.Field("nonfinite", static_cast<long long>(row.summary.nonfinite));
    j.Field("rmse", row.summary.rmse).Field("median", row.summary.median);
    j.Field("p95", row.summary.p95).Field("max", row.summary.max);
    j.EndObject();
  }
  j.EndArray();
  j.EndObject();
  out << "\n";
}

void Run(EvalOptions o) {
  const io::C3dFile file = io::ReadC3d(o.in);
  const io::PointRecording& rec = file.points;
  const MarkerSet markers = config::LoadMarkerSet(o.markerset);
  const MarkerBinding binding = BindMarkers(markers, rec.labels);
  if (binding.unbound.size() == markers.markers().size()) {
    throw std::runtime_error(o.in + ": none of the markers of " + o.markerset + " is in the file");
  }
  const eval::GapSpec spec = eval::ParseGapSpec(o.gaps);
  const eval::InjectionPlan plan =
      eval::PlanGaps(rec, markers, binding.point_of_marker, rec.rate_hz, spec, o.seed);
  if (o.predictors.empty()) {
    for (auto n : predict::PredictorNames()) o.predictors.emplace_back(n);
  }
  std::printf("%s: %d frames at %g Hz; %zu gaps in %zu passes (%zu dropped), seed %llu\n",
              o.in.c_str(), rec.frame_count, rec.rate_hz, static_cast<std::size_t>(plan.placed()),
              plan.passes.size(), plan.dropped.size(), static_cast<unsigned long long>(o.seed));
  for (const auto& d : plan.dropped) std::printf("  dropped: %s\n", d.reason.c_str());

  eval::ErrorStats stats;
  std::vector<std::string> methods = o.predictors;
  methods.emplace_back("offline-linear");
  methods.emplace_back("offline-spline");
  // per_gap_errors[pass][gap][method]
  std::vector<std::vector<std::vector<GapError>>> per_gap_errors(plan.passes.size());
  std::vector<double> ukf_us;
  std::size_t hidden_total = 0;
  MarkerFrame frame;
  Progress progress("evaluating", static_cast<long long>(plan.passes.size()));
  for (std::size_t pass = 0; pass < plan.passes.size(); ++pass) {
    const auto& gaps = plan.passes[pass];
    const eval::OccludedRecording occluded = eval::ApplyPass(rec, gaps);
    auto& gap_errors = per_gap_errors[pass];
    gap_errors.assign(gaps.size(), std::vector<GapError>(methods.size()));
    hidden_total += occluded.mask.hidden_count();
    for (std::size_t method = 0; method < o.predictors.size(); ++method) {
      const std::string& name = o.predictors[method];
      SolverOptions options;
      options.predictor = name;
      options.prediction.rate_hz = rec.rate_hz;
      ApplyPredictorSettings(o.settings, options.prediction);
      // The baselines ignore joint anchors: their markers do not depend on the skeleton.
      options.solve_skeleton = name == "ukf";
      options.joint_anchors = !o.no_joint_anchors;
      Solver solver(markers, options);
      const bool timed = name == o.predictors.front();
      for (int f = 0; f < rec.frame_count; ++f) {
        FillMarkerFrame(occluded.recording, binding, f, frame);
        const auto t0 = std::chrono::steady_clock::now();
        const SolvedFrame& out = solver.Step(frame);
        if (timed) {
          ukf_us.push_back(
              std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0)
                  .count());
        }
        for (std::size_t m = 0; m < out.markers.size(); ++m) {
          const int point = binding.point_of_marker[m];
          if (point < 0 || !occluded.mask.hidden(f, point)) continue;
          const auto g = static_cast<std::size_t>(occluded.mask.gap(f, point));
          const eval::Gap& gap = gaps[g];
          const float* truth = rec.position(f, point);
          const MarkerEstimate& e = out.markers[m];
          const double error =
              e.state == MarkerState::kUnknown
                  ? std::nan("")
                  : (e.p_WM - Eigen::Vector3d(truth[0], truth[1], truth[2])).norm();
          stats.Add(name, eval::ToString(gap.kind),
                    eval::LengthBucketLabel(gap.length_frames, rec.rate_hz), error);
          gap_errors[g][method].sum2 += error * error;
          ++gap_errors[g][method].count;
        }
      }
    }
    // Offline references, which see both ends of each gap.
    for (std::size_t g = 0; g < gaps.size(); ++g) {
      const eval::Gap& gap = gaps[g];
      for (int point : gap.points) {
        for (auto method : {eval::FillMethod::kLinear, eval::FillMethod::kCubicSpline}) {
          GapError& ge =
              gap_errors[g][o.predictors.size() + (method == eval::FillMethod::kLinear ? 0 : 1)];
          const eval::FillResult fill = eval::FillOffline(method, occluded.recording, point,
                                                          gap.start_frame, gap.length_frames);
          for (int i = 0; i < gap.length_frames; ++i) {
            const float* truth = rec.position(gap.start_frame + i, point);
            const double error = (fill.positions[static_cast<std::size_t>(i)] -
                                  Eigen::Vector3d(truth[0], truth[1], truth[2]))
                                     .norm();
            stats.Add(std::string("offline-") + std::string(eval::ToString(method)),
                      eval::ToString(gap.kind),
                      eval::LengthBucketLabel(gap.length_frames, rec.rate_hz), error);
            ge.sum2 += error * error;
            ++ge.count;
          }
        }
      }
    }
    progress.Update(static_cast<long long>(pass + 1));
  }
  progress.Done();
  if (o.per_gap) {
    std::printf("\nRMSE per gap (mm)\n%-4s %-8s %-7s %6s %-28s", "pass", "kind", "start", "frames",
                "markers");
    for (const auto& m : methods) std::printf(" %14s", m.c_str());
    std::printf("\n");
    for (std::size_t pass = 0; pass < plan.passes.size(); ++pass) {
      for (std::size_t g = 0; g < plan.passes[pass].size(); ++g) {
        const eval::Gap& gap = plan.passes[pass][g];
        std::string names;
        for (int m : gap.markers)
          names += (names.empty() ? "" : ",") +
                   markers.markers()[static_cast<std::size_t>(m)].ToString();
        std::printf("%-4zu %-8s %-7d %6d %-28s", pass,
                    std::string(eval::ToString(gap.kind)).c_str(), gap.start_frame,
                    gap.length_frames, names.substr(0, 28).c_str());
        for (const GapError& e : per_gap_errors[pass][g]) {
          std::printf(" %14.2f", e.count > 0 ? std::sqrt(e.sum2 / e.count) : std::nan(""));
        }
        std::printf("\n");
      }
    }
  }
  std::printf("%zu hidden samples; methods: causal %zu, offline 2 (see the future)\n", hidden_total,
              o.predictors.size());
  PrintTable(stats, methods, "RMSE", &eval::ErrorSummary::rmse);
  PrintTable(stats, methods, "median", &eval::ErrorSummary::median);
  PrintTable(stats, methods, "95th percentile", &eval::ErrorSummary::p95);
  const Timing timing = Summarise(ukf_us);
  std::printf("\n%s time per frame (%zu markers): median %.1f us, p99 %.1f us, max %.1f us\n",
              o.predictors.front().c_str(), markers.markers().size(), timing.median_us,
              timing.p99_us, timing.max_us);
  if (!o.json.empty()) WriteJson(o.json, o, stats, plan, timing, hidden_total);
}

}  // namespace

void RegisterEval(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand(
      "eval",
      "Hide seeded occlusions (single markers, pairs on a segment, whole segments; 0.1-4 s) in a "
      "complete recording and compare the solver's marker prediction with every baseline and "
      "with offline interpolation, over exactly the hidden samples");
  cmd->add_option("in", o->in, "Complete C3D recording")->required()->check(CLI::ExistingFile);
  cmd->add_option("--markerset", o->markerset, "Marker-set file (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--seed", o->seed, "Random seed of the gaps")->capture_default_str();
  cmd->add_option("--gaps", o->gaps,
                  "Gaps to hide: comma-separated KIND:MIN-MAX:COUNT with KIND single, pair or "
                  "segment and lengths in seconds")
      ->capture_default_str();
  cmd->add_option("--json", o->json, "Also write the results as JSON");
  cmd->add_flag("--per-gap", o->per_gap, "Also print the RMSE of every gap for every method");
  cmd->add_flag("--no-joint-anchors", o->no_joint_anchors,
                "Do not give the UKF the joint centres of hidden segments (an ablation)");
  std::vector<std::string> names;
  for (auto n : predict::PredictorNames()) names.emplace_back(n);
  cmd->add_option("--predictors", o->predictors,
                  "Predictors to compare (default: all, solver first)")
      ->check(CLI::IsMember(names))
      ->delimiter(',');
  AddPredictorSettingFlags(cmd, &o->settings);
  cmd->callback([o] { Run(*o); });
}

}  // namespace skel::tools
