// skel inspect FILE.c3d [--json]: what a recording holds and how much of it is missing.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "core/io/c3d.h"
#include "core/io/recording_stats.h"
#include "tools/skel/commands.h"
#include "tools/skel/json_writer.h"

namespace skel::tools {
namespace {

struct InspectOptions {
  std::string path;
  bool json = false;
};

void PrintJson(const io::C3dFile& file, const io::RecordingStats& stats) {
  const io::PointRecording& rec = file.points;
  JsonWriter j(std::cout);
  j.BeginObject();
  j.Field("file", file.path);
  j.Field("processor", std::string(io::ToString(file.processor)));
  j.Field("float_data", file.float_data);
  j.Field("rate", rec.rate_hz);
  j.Field("first_frame", rec.first_frame);
  j.Field("last_frame", rec.last_frame());
  j.Field("frames", rec.frame_count);
  j.Field("duration_s", rec.rate_hz > 0 ? rec.frame_count / rec.rate_hz : 0.0);
  j.Field("units", file.units);
  j.Field("point_count", rec.point_count());
  const std::vector<std::string> labels = io::SubjectFreeLabels(rec.labels);
  j.Key("labels").BeginArray();
  for (const auto& l : labels) j.Value(l);
  j.EndArray();
  j.Key("labels_in_file").BeginArray();
  for (const auto& l : rec.labels) j.Value(l);
  j.EndArray();
  j.Field("samples", stats.samples);
  j.Field("missing_samples", stats.missing_samples);
  j.Field("frames_with_gaps", stats.frames_with_gaps);
  j.Field("points_with_gaps", stats.points_with_gaps);
  j.Key("missing_by_label").BeginObject();
  for (int p = 0; p < rec.point_count(); ++p) {
    j.Field(labels[static_cast<std::size_t>(p)],
            stats.points[static_cast<std::size_t>(p)].missing_samples);
  }
  j.EndObject();
  j.Key("points").BeginArray();
  for (int p = 0; p < rec.point_count(); ++p) {
    const auto& s = stats.points[static_cast<std::size_t>(p)];
    j.BeginObject();
    j.Field("label", labels[static_cast<std::size_t>(p)]);
    j.Field("missing", s.missing_samples);
    j.Field("gaps", s.gaps);
    j.Field("longest_gap", s.longest_gap);
    j.EndObject();
  }
  j.EndArray();
  j.Key("longest_gap").BeginObject();
  j.Field("frames", stats.longest_gap);
  j.Field("label", stats.longest_gap_point >= 0
                       ? labels[static_cast<std::size_t>(stats.longest_gap_point)]
                       : std::string());
  j.EndObject();
  j.EndObject();
  std::cout << "\n";
}

void PrintText(const io::C3dFile& file, const io::RecordingStats& stats) {
  const io::PointRecording& rec = file.points;
  std::printf("file         %s\n", file.path.c_str());
  std::printf("format       %s, %s data\n", std::string(io::ToString(file.processor)).c_str(),
              file.float_data ? "float" : "integer");
  std::printf("rate         %g Hz\n", rec.rate_hz);
  std::printf("frames       %d (%d..%d), %.2f s\n", rec.frame_count, rec.first_frame,
              rec.last_frame(), rec.rate_hz > 0 ? rec.frame_count / rec.rate_hz : 0.0);
  std::printf("units        %s (shown in mm)\n", file.units.c_str());
  std::printf("points       %d\n", rec.point_count());
  std::printf("analog       %d values per frame (skipped)\n", file.analog_samples_per_frame);
  const double pct = stats.samples > 0 ? 100.0 * static_cast<double>(stats.missing_samples) /
                                             static_cast<double>(stats.samples)
                                       : 0.0;
  std::printf("missing      %lld of %lld samples (%.1f %%); %d frames and %d points with gaps\n",
              stats.missing_samples, stats.samples, pct, stats.frames_with_gaps,
              stats.points_with_gaps);
  if (stats.longest_gap_point >= 0) {
    std::printf("longest gap  %d frames (%.2f s) on %s\n", stats.longest_gap,
                rec.rate_hz > 0 ? stats.longest_gap / rec.rate_hz : 0.0,
                rec.labels[static_cast<std::size_t>(stats.longest_gap_point)].c_str());
  } else {
    std::printf("longest gap  none\n");
  }
  std::printf("\n%-4s %-24s %8s %5s %8s\n", "#", "label", "missing", "gaps", "longest");
  for (int p = 0; p < rec.point_count(); ++p) {
    const auto& s = stats.points[static_cast<std::size_t>(p)];
    const std::string& label = rec.labels[static_cast<std::size_t>(p)];
    std::printf("%-4d %-24s %8d %5d %8d\n", p, label.empty() ? "(unlabelled)" : label.c_str(),
                s.missing_samples, s.gaps, s.longest_gap);
  }
}

}  // namespace

void RegisterInspect(CLI::App& app) {
  auto opts = std::make_shared<InspectOptions>();
  CLI::App* cmd = app.add_subcommand(
      "inspect",
      "Show a C3D recording's rate, frames, units, point labels, and its missing samples per "
      "marker and in total, with the longest gap");
  cmd->add_option("file", opts->path, "C3D file")->required()->check(CLI::ExistingFile);
  cmd->add_flag("--json", opts->json, "Print one JSON object instead of a table");
  cmd->callback([opts] {
    const io::C3dFile file = io::ReadC3d(opts->path);
    const io::RecordingStats stats = io::ComputeStats(file.points);
    if (opts->json) {
      PrintJson(file, stats);
    } else {
      PrintText(file, stats);
    }
  });
}

}  // namespace skel::tools
