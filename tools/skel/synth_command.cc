// skel synth --procedural walk --out OUT.c3d: a recording made by the project itself.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/io/c3d.h"
#include "core/synth/procedural_performer.h"
#include "daemon/config/markerset_loader.h"
#include "tools/skel/commands.h"

namespace skel::tools {
namespace {

struct SynthOptions {
  std::string procedural;
  std::string markerset = SKEL_DEFAULT_MARKERSET;
  std::string out;
  synth::ProceduralOptions performer;
};

}  // namespace

void RegisterSynth(CLI::App& app) {
  auto opts = std::make_shared<SynthOptions>();
  CLI::App* cmd = app.add_subcommand(
      "synth",
      "Write a synthetic C3D recording: a procedural performer (walking, arm swing, a kick and a "
      "crouch) wearing a marker set, with measurement noise and occlusion gaps");
  cmd->add_option("--procedural", opts->procedural, "Built-in motion to perform (walk)")
      ->required()
      ->check(CLI::IsMember({"walk"}));
  cmd->add_option("--markerset", opts->markerset, "Marker-set file (TOML)")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  cmd->add_option("--out", opts->out, "Output C3D file")->required();
  cmd->add_option("--seconds", opts->performer.seconds, "Duration in seconds")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  cmd->add_option("--fps", opts->performer.fps, "Frames per second")
      ->check(CLI::Range(1.0, 10000.0))
      ->capture_default_str();
  cmd->add_option("--noise-mm", opts->performer.noise_mm, "Measurement noise (SD per axis, mm)")
      ->check(CLI::Range(0.0, 50.0))
      ->capture_default_str();
  cmd->add_option("--gaps", opts->performer.gaps, "Number of single-marker occlusion gaps")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd->add_option("--seed", opts->performer.seed, "Random seed")->capture_default_str();
  cmd->callback([opts] {
    const MarkerSet markers = config::LoadMarkerSet(opts->markerset);
    const io::PointRecording rec = synth::MakeProceduralPerformer(markers, opts->performer);
    io::WriteC3d(opts->out, rec);
    std::printf("wrote %s: %d frames at %g Hz, %d markers (%s)\n", opts->out.c_str(),
                rec.frame_count, rec.rate_hz, rec.point_count(), markers.name().c_str());
  });
}

}  // namespace skel::tools
