// skel synth: a synthetic C3D recording, from real BVH motion (with exact joint-centre truth) or
// from the built-in procedural performer.
//   skel synth IN.bvh --markerset FILE --out OUT.c3d --truth-joints T.csv [--truth-markers M.csv]
//              [--fps F] [--noise-mm S] [--skin-mm S] [--occlude SPEC] [--seed N]
//              [--mapping MAP.toml] [--joint-model rigid|bvh] [--start-s A] [--seconds D]
//   skel synth --procedural walk --markerset FILE --out OUT.c3d [--seconds D] [--fps F]
//              [--noise-mm S] [--gaps N] [--seed N]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/io/c3d.h"
#include "core/io/joint_csv.h"
#include "core/io/marker_csv.h"
#include "core/synth/bvh.h"
#include "core/synth/bvh_performer.h"
#include "core/synth/procedural_performer.h"
#include "daemon/config/bvh_mapping_loader.h"
#include "daemon/config/markerset_loader.h"
#include "tools/skel/commands.h"

namespace skel::tools {
namespace {

struct SynthOptions {
  std::string bvh;
  std::string procedural;
  std::string markerset = SKEL_DEFAULT_MARKERSET;
  std::string out;
  std::string truth_joints;
  std::string truth_markers;
  std::string mapping;
  std::string joint_model = "rigid";
  std::string rest = "mean";
  std::string occlude;
  double fps = 0.0;
  double seconds = 0.0;
  double start_s = 0.0;
  double noise_mm = 0.0;
  double skin_mm = 3.0;
  double lead_in_s = 1.0;
  int gaps = 20;
  std::uint64_t seed = 1;
  // Which options were given (defaults differ between the two sources).
  CLI::Option* fps_option = nullptr;
  CLI::Option* seconds_option = nullptr;
  CLI::Option* noise_option = nullptr;
  std::vector<CLI::Option*> bvh_only;
  CLI::Option* gaps_option = nullptr;
};

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f != nullptr) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

File OpenForWriting(const std::string& path) {
  File f(std::fopen(path.c_str(), "w"));
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  return f;
}

void CloseChecked(File f, const std::string& path) {
  const bool failed = std::ferror(f.get()) != 0;
  if (std::fclose(f.release()) != 0 || failed) throw std::runtime_error(path + ": write error");
}

void RunProcedural(const SynthOptions& o) {
  for (const CLI::Option* opt : o.bvh_only) {
    if (opt->count() > 0) {
      throw std::runtime_error(opt->get_name() + " needs a BVH input, not --procedural");
    }
  }
  synth::ProceduralOptions p;
  if (o.fps_option->count() > 0) p.fps = o.fps;
  if (o.seconds_option->count() > 0) p.seconds = o.seconds;
  if (o.noise_option->count() > 0) p.noise_mm = o.noise_mm;
  p.gaps = o.gaps;
  p.seed = o.seed;
  const MarkerSet markers = config::LoadMarkerSet(o.markerset);
  const io::PointRecording rec = synth::MakeProceduralPerformer(markers, p);
  io::WriteC3d(o.out, rec);
  std::printf("wrote %s: %d frames at %g Hz, %d markers (%s)\n", o.out.c_str(), rec.frame_count,
              rec.rate_hz, rec.point_count(), markers.name().c_str());
}

void WriteTruthJoints(const synth::PerformerMotion& motion, const std::string& path) {
  File f = OpenForWriting(path);
  std::vector<std::string> names;
  for (const StandardJoint& j : kStandardJoints) names.emplace_back(j.name);
  io::JointCsvWriter writer(f.get(), names);
  std::vector<JointEstimate> row(synth::kJointCount);
  for (int n = 0; n < motion.frame_count; ++n) {
    for (std::size_t j = 0; j < synth::kJointCount; ++j) {
      row[j] = {motion.joint(n, j), JointState::kVisible};
    }
    writer.WriteRow(1 + n, n / motion.rate_hz, row);
  }
  CloseChecked(std::move(f), path);
}

void WriteTruthMarkers(const synth::SynthRecording& rec, const std::string& path) {
  File f = OpenForWriting(path);
  io::MarkerCsvWriter writer(f.get(), rec.measured.labels);
  const auto points = static_cast<std::size_t>(rec.measured.point_count());
  std::vector<MarkerEstimate> row(points);
  for (int n = 0; n < rec.measured.frame_count; ++n) {
    for (std::size_t p = 0; p < points; ++p) {
      row[p] = {rec.truth[static_cast<std::size_t>(n) * points + p], MarkerState::kMeasured};
    }
    writer.WriteRow(1 + n, n / rec.measured.rate_hz, row);
  }
  CloseChecked(std::move(f), path);
}

void RunBvh(const SynthOptions& o) {
  if (o.gaps_option->count() > 0) {
    throw std::runtime_error("--gaps is for --procedural; use --occlude with a BVH input");
  }
  if (o.truth_joints.empty())
    throw std::runtime_error("--truth-joints is required with a BVH input");
  // Parse everything cheap first, so that a bad option fails before the work.
  const synth::OcclusionSpec occlusion = [&] {
    try {
      return synth::ParseOcclusionSpec(o.occlude);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("--occlude: ") + e.what());
    }
  }();
  const MarkerSet markers = config::LoadMarkerSet(o.markerset);
  std::optional<synth::BvhMapping> given;
  if (!o.mapping.empty()) given = config::LoadBvhMapping(o.mapping);
  const synth::Bvh bvh = synth::ReadBvh(o.bvh);
  const std::optional<synth::BvhMapping> mapping = given ? given : synth::DetectBvhMapping(bvh);
  if (!mapping) {
    throw std::runtime_error(o.bvh +
                             ": the skeleton is none of the built-in families (CMU "
                             "MotionBuilder 2010/2008, CMU 3dsMax, Bandai Namco); give --mapping");
  }

  synth::MotionOptions motion_options;
  motion_options.fps = o.fps;
  motion_options.start_s = o.start_s;
  motion_options.seconds = o.seconds;
  motion_options.joint_model =
      o.joint_model == "bvh" ? synth::JointModel::kBvh : synth::JointModel::kRigid;
  motion_options.rest = o.rest == "zero" ? synth::RestPose::kZero : synth::RestPose::kMean;
  synth::RenderOptions render;
  render.noise_mm = o.noise_option->count() > 0 ? o.noise_mm : 1.0;
  render.skin_mm = o.skin_mm;
  render.occlusion = occlusion;
  render.occlusion_options.lead_in_s = o.lead_in_s;
  render.seed = o.seed;

  synth::PerformerMotion motion;
  synth::SynthRecording rec;
  try {
    motion = synth::MakePerformerMotion(bvh, *mapping, motion_options);
    const auto attachments = synth::AttachMarkers(markers, motion, o.seed);
    rec = synth::RenderMarkers(motion, markers, attachments, render);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(o.bvh + ": " + e.what());
  }
  io::WriteC3d(o.out, rec.measured);
  WriteTruthJoints(motion, o.truth_joints);
  if (!o.truth_markers.empty()) WriteTruthMarkers(rec, o.truth_markers);
  std::string skipped = "none";
  if (motion.skipped_frames > 0) {
    skipped = std::to_string(motion.skipped_frames) +
              (motion.skipped_tpose ? " (synthetic T-pose)" : " (mapping)");
  }
  std::printf(
      "wrote %s: %d frames at %g Hz, %d markers (%s), family %s, BVH frames skipped %s, "
      "occluded frames %.1f %%\n",
      o.out.c_str(), rec.measured.frame_count, rec.measured.rate_hz, rec.measured.point_count(),
      markers.name().c_str(), motion.family.c_str(), skipped.c_str(),
      100.0 * rec.occluded_frame_fraction);
}

}  // namespace

void RegisterSynth(CLI::App& app) {
  auto opts = std::make_shared<SynthOptions>();
  CLI::App* cmd = app.add_subcommand(
      "synth",
      "Write a synthetic C3D recording: a marker set worn by a performer whose motion comes from "
      "a BVH file (with the exact joint centres as truth) or from the built-in procedural "
      "performer (walking, arm swing, a kick and a crouch), with skin motion, measurement noise "
      "and occlusion gaps");
  cmd->add_option("bvh", opts->bvh, "Input BVH motion (CMU, Bandai Namco, or any with --mapping)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--procedural", opts->procedural, "Built-in motion instead of a BVH (walk)")
      ->check(CLI::IsMember({"walk"}));
  cmd->add_option("--markerset", opts->markerset, "Marker-set file (TOML)")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  cmd->add_option("--out", opts->out, "Output C3D file")->required();
  auto& bvh_only = opts->bvh_only;
  bvh_only.push_back(cmd->add_option(
      "--truth-joints", opts->truth_joints,
      "True joint centres (CSV: frame,time_s,<joint>_x,_y,_z,_state, mm); required with a BVH"));
  bvh_only.push_back(cmd->add_option("--truth-markers", opts->truth_markers,
                                     "True marker positions without skin motion and noise (CSV)"));
  opts->fps_option = cmd->add_option("--fps", opts->fps,
                                     "Frames per second (default: the BVH's rate; procedural 120)")
                         ->check(CLI::Range(1.0, 10000.0));
  opts->seconds_option =
      cmd->add_option("--seconds", opts->seconds,
                      "Duration in seconds (default: to the end of the BVH; procedural 10)")
          ->check(CLI::Range(0.001, 3600.0));
  bvh_only.push_back(
      cmd->add_option("--start-s", opts->start_s, "Start, seconds into the BVH's motion")
          ->check(CLI::Range(0.0, 1e6)));
  opts->noise_option =
      cmd->add_option("--noise-mm", opts->noise_mm,
                      "Measurement noise, SD per axis in mm (default 1; procedural 0.5)")
          ->check(CLI::Range(0.0, 50.0));
  bvh_only.push_back(
      cmd->add_option("--skin-mm", opts->skin_mm, "Slow skin motion per marker, SD per axis in mm")
          ->check(CLI::Range(0.0, 50.0))
          ->capture_default_str());
  bvh_only.push_back(cmd->add_option("--occlude", opts->occlude,
                                     "Occlusion gaps KIND:MIN-MAX:COUNT[,...], KIND single|pair|"
                                     "segment, lengths in s, COUNT a number or a percentage of "
                                     "frames, e.g. segment:0.5-2:30%"));
  bvh_only.push_back(
      cmd->add_option("--lead-in-s", opts->lead_in_s, "No occlusion gap starts before this time")
          ->check(CLI::Range(0.0, 3600.0))
          ->capture_default_str());
  opts->gaps_option =
      cmd->add_option("--gaps", opts->gaps, "Procedural only: number of single-marker gaps")
          ->check(CLI::Range(0, 100000))
          ->capture_default_str();
  cmd->add_option("--seed", opts->seed, "Random seed")->capture_default_str();
  bvh_only.push_back(cmd->add_option("--mapping", opts->mapping,
                                     "BVH mapping file (TOML) for skeletons of other families")
                         ->check(CLI::ExistingFile));
  bvh_only.push_back(cmd->add_option("--joint-model", opts->joint_model,
                                     "rigid: exact ball joints with fixed centres; bvh: the BVH's "
                                     "own joint positions (centres drift with spine and clavicles)")
                         ->check(CLI::IsMember({"rigid", "bvh"}))
                         ->capture_default_str());
  bvh_only.push_back(cmd->add_option("--rest", opts->rest,
                                     "Where the rigid model's joint centres come from: mean (the "
                                     "best fixed centre over the motion) or zero (the BVH's "
                                     "zero-rotation pose)")
                         ->check(CLI::IsMember({"mean", "zero"}))
                         ->capture_default_str());
  cmd->callback([opts] {
    const bool has_bvh = !opts->bvh.empty();
    const bool has_procedural = !opts->procedural.empty();
    if (has_bvh == has_procedural) {
      throw std::runtime_error("give exactly one of IN.bvh or --procedural");
    }
    if (has_bvh) {
      RunBvh(*opts);
    } else {
      RunProcedural(*opts);
    }
  });
}

}  // namespace skel::tools
