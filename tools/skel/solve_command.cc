// skel solve IN.c3d --markerset FILE [--markers-out M.csv] [--joints-out J.csv]
//   [--segments-out S.csv] [--c3d-out OUT.c3d] [--predictor NAME]: the per-frame solver over a
// recording, frame by frame, exactly as the daemon runs it.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "core/io/c3d.h"
#include "core/io/joint_csv.h"
#include "core/io/marker_csv.h"
#include "core/io/segment_csv.h"
#include "core/solver/solver.h"
#include "daemon/config/markerset_loader.h"
#include "tools/skel/commands.h"
#include "tools/skel/predictor_flags.h"
#include "tools/skel/progress.h"

namespace skel::tools {
namespace {

struct SolveOptions {
  std::string in;
  std::string markerset;
  std::string markers_out;
  std::string joints_out;
  std::string segments_out;
  std::string c3d_out;
  std::string predictor = "ukf";
  std::vector<std::string> settings;
};

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f != nullptr) std::fclose(f);
  }
};

using CsvFile = std::unique_ptr<std::FILE, FileCloser>;

CsvFile OpenForWriting(const std::string& path) {
  if (path.empty()) return nullptr;
  CsvFile f(std::fopen(path.c_str(), "w"));
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  return f;
}

void Finish(const CsvFile& f, const std::string& path) {
  if (f && (std::fflush(f.get()) != 0 || std::ferror(f.get()) != 0)) {
    throw std::runtime_error(path + ": write failed");
  }
}

void Run(const SolveOptions& o) {
  const io::C3dFile file = io::ReadC3d(o.in);
  const io::PointRecording& rec = file.points;
  const MarkerSet markers = config::LoadMarkerSet(o.markerset);
  const MarkerBinding binding = BindMarkers(markers, rec.labels);
  if (binding.unbound.size() == markers.markers().size()) {
    throw std::runtime_error(o.in + ": none of the markers of " + o.markerset +
                             " is among the recording's labels");
  }
  for (int m : binding.unbound) {
    std::fprintf(stderr, "warning: marker %s of %s is not in %s; it is reported unknown\n",
                 markers.markers()[static_cast<std::size_t>(m)].ToString().c_str(),
                 markers.name().c_str(), o.in.c_str());
  }
  SolverOptions options;
  options.predictor = o.predictor;
  options.prediction.rate_hz = rec.rate_hz;
  ApplyPredictorSettings(o.settings, options.prediction);
  Solver solver(markers, options);

  std::vector<std::string> labels;
  for (const auto& k : markers.markers()) labels.push_back(k.ToString());
  std::vector<std::string> joint_names;
  for (const auto& j : markers.joints()) joint_names.push_back(j.name);
  std::vector<std::string> segment_names;
  for (const auto& s : markers.segments()) segment_names.push_back(s.name);
  const CsvFile marker_csv = OpenForWriting(o.markers_out);
  const CsvFile joint_csv = OpenForWriting(o.joints_out);
  const CsvFile segment_csv = OpenForWriting(o.segments_out);
  std::optional<io::MarkerCsvWriter> marker_writer;
  std::optional<io::JointCsvWriter> joint_writer;
  std::optional<io::SegmentCsvWriter> segment_writer;
  if (marker_csv) marker_writer.emplace(marker_csv.get(), labels);
  if (joint_csv) joint_writer.emplace(joint_csv.get(), joint_names);
  if (segment_csv) segment_writer.emplace(segment_csv.get(), segment_names);

  io::PointRecording filled;
  if (!o.c3d_out.empty()) {
    filled.rate_hz = rec.rate_hz;
    filled.first_frame = rec.first_frame;
    filled.labels = labels;
    filled.Allocate(rec.frame_count);
  }
  std::array<long long, kMarkerStateCount> state_counts{};
  std::array<long long, kJointStateCount> joint_state_counts{};
  std::vector<double> first_initialised(markers.joints().size(), -1.0);
  std::vector<double> step_us;
  step_us.reserve(static_cast<std::size_t>(rec.frame_count));
  MarkerFrame frame;
  Progress progress("solving", rec.frame_count);
  for (int f = 0; f < rec.frame_count; ++f) {
    FillMarkerFrame(rec, binding, f, frame);
    const auto t0 = std::chrono::steady_clock::now();
    const SolvedFrame& out = solver.Step(frame);
    const auto t1 = std::chrono::steady_clock::now();
    step_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    if (marker_writer) marker_writer->WriteRow(out.frame, out.time_s, out.markers);
    if (joint_writer) joint_writer->WriteRow(out.frame, out.time_s, out.joints);
    if (segment_writer) segment_writer->WriteRow(out.frame, out.time_s, out.segments);
    for (const JointEstimate& j : out.joints)
      ++joint_state_counts[static_cast<std::size_t>(j.state)];
    for (std::size_t j = 0; j < out.joints.size(); ++j) {
      if (first_initialised[j] < 0 && out.joints[j].state != JointState::kUninitialised) {
        first_initialised[j] = out.time_s;
      }
    }
    for (std::size_t m = 0; m < out.markers.size(); ++m) {
      const MarkerEstimate& e = out.markers[m];
      ++state_counts[static_cast<std::size_t>(e.state)];
      if (o.c3d_out.empty() || e.state == MarkerState::kUnknown) continue;
      float* p = filled.position(f, static_cast<int>(m));
      for (int a = 0; a < 3; ++a) p[a] = static_cast<float>(e.p_WM[a]);
      // Residual 0 marks a computed (gap-filled) sample, as C3D writers do.
      const int point = binding.point_of_marker[m];
      filled.residual[static_cast<std::size_t>(f) * labels.size() + m] =
          e.state == MarkerState::kMeasured && point >= 0
              ? rec.residual[static_cast<std::size_t>(f) * rec.labels.size() +
                             static_cast<std::size_t>(point)]
              : 0.0F;
    }
    progress.Update(f + 1);
  }
  progress.Done();
  Finish(marker_csv, o.markers_out);
  Finish(joint_csv, o.joints_out);
  Finish(segment_csv, o.segments_out);
  if (!o.c3d_out.empty()) io::WriteC3d(o.c3d_out, filled);

  std::sort(step_us.begin(), step_us.end());
  const auto pct = [&](double q) {
    return step_us.empty() ? 0.0 : step_us[static_cast<std::size_t>(q * (step_us.size() - 1))];
  };
  const predict::PredictorCounters& c = solver.predictor().counters();
  std::printf("%s: %d frames, %zu markers, predictor %s\n", o.in.c_str(), rec.frame_count,
              markers.markers().size(), solver.predictor().name());
  std::printf("samples:");
  for (std::size_t s = 0; s < state_counts.size(); ++s) {
    if (state_counts[s] > 0) {
      std::printf(" %s %lld", ToString(static_cast<MarkerState>(s)), state_counts[s]);
    }
  }
  std::printf(
      "\ncounters: gated %lld, reinitialised %lld, filter resets %lld, invalid samples %lld\n",
      static_cast<long long>(c.gated), static_cast<long long>(c.reinitialised),
      static_cast<long long>(c.filter_resets), static_cast<long long>(c.invalid_samples));
  if (!markers.joints().empty()) {
    std::printf("joint samples:");
    for (std::size_t s = 0; s < joint_state_counts.size(); ++s) {
      if (joint_state_counts[s] > 0) {
        std::printf(" %s %lld", ToString(static_cast<JointState>(s)), joint_state_counts[s]);
      }
    }
    std::printf("\njoints initialised at (s):");
    for (std::size_t j = 0; j < joint_names.size(); ++j) {
      if (first_initialised[j] >= 0) {
        std::printf(" %s %.2f", joint_names[j].c_str(), first_initialised[j]);
      } else {
        std::printf(" %s never", joint_names[j].c_str());
      }
    }
    std::printf("\n");
    // What is still waiting at the end, and why.
    const std::vector<std::string> lines = solver.skeleton().Describe();
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const bool segment = i < segment_names.size();
      const WaitingFor w =
          segment ? solver.skeleton().segment_waiting(static_cast<int>(i))
                  : solver.skeleton().joint_waiting(static_cast<int>(i - segment_names.size()));
      if (w == WaitingFor::kNothing) continue;
      std::printf("at the end, %s %s: %s\n", segment ? "segment" : "joint",
                  (segment ? segment_names[i] : joint_names[i - segment_names.size()]).c_str(),
                  lines[i].c_str());
    }
  }
  std::printf("time per frame: median %.1f us, p99 %.1f us, max %.1f us\n", pct(0.5), pct(0.99),
              step_us.empty() ? 0.0 : step_us.back());
}

}  // namespace

void RegisterSolve(CLI::App& app) {
  auto o = std::make_shared<SolveOptions>();
  CLI::App* cmd = app.add_subcommand(
      "solve",
      "Run the per-frame solver over a C3D recording, frame by frame with no look-ahead (as the "
      "daemon does), and write the gap-free markers, the segment poses and the joint centres");
  cmd->add_option("in", o->in, "Input C3D file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--markerset", o->markerset, "Marker-set file (TOML)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--markers-out", o->markers_out,
                  "Markers CSV: frame,time_s,<label>_x,_y,_z,_state per marker (mm)");
  cmd->add_option("--joints-out", o->joints_out,
                  "Joints CSV: frame,time_s,<joint>_x,_y,_z,_state per joint (mm; empty while "
                  "uninitialised)");
  cmd->add_option("--segments-out", o->segments_out,
                  "Segments CSV: frame,time_s,<segment>_x,_y,_z,_qw,_qx,_qy,_qz,_state,"
                  "_measured,_residual_mm per segment (pose of the segment frame, mm)");
  cmd->add_option("--c3d-out", o->c3d_out, "Write the gap-filled markers as C3D");
  std::vector<std::string> names;
  for (auto n : predict::PredictorNames()) names.emplace_back(n);
  cmd->add_option("--predictor", o->predictor, "Marker predictor")
      ->check(CLI::IsMember(names))
      ->capture_default_str();
  AddPredictorSettingFlags(cmd, &o->settings);
  cmd->callback([o] { Run(*o); });
}

}  // namespace skel::tools
