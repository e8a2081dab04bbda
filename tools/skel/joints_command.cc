// skel joints J.csv [--truth T.csv] [--after S ...] [--bones-after S] [--json OUT]: statistics of
// a joints CSV (from `skel solve --joints-out`): the length of every bone of DESIGN section 4
// over the take (mean, SD, range), and, given the truth of `skel synth --truth-joints`, each
// joint's error after S seconds of motion.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/eval/joint_stats.h"
#include "core/io/joint_csv.h"
#include "tools/skel/commands.h"
#include "tools/skel/json_writer.h"

namespace skel::tools {
namespace {

struct JointsOptions {
  std::string in;
  std::string truth;
  std::vector<double> after_s = {2.0, 10.0};
  double bones_after_s = 2.0;
  std::string json;
};

std::string Cell(double v) {
  if (std::isnan(v)) return "n/a";
  if (std::isinf(v)) return "inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

void Run(const JointsOptions& o) {
  const io::JointTrack solved = io::ReadJointCsv(o.in);
  const std::vector<eval::BoneLength> bones = eval::BoneLengths(solved, o.bones_after_s);
  std::printf("%s: %zu frames, %zu joints\n", o.in.c_str(), solved.frame.size(),
              solved.joints.size());
  std::printf("\nbone lengths (mm), from %g s after both joints are initialised\n",
              o.bones_after_s);
  std::printf("%-24s %8s %8s %8s %8s %8s %10s\n", "bone", "frames", "mean", "sd", "min", "max",
              "first (s)");
  for (const eval::BoneLength& b : bones) {
    const std::string name = b.from + "-" + b.to;
    if (b.frames == 0) {
      std::printf("%-24s %8d %8s %8s %8s %8s %10s\n", name.c_str(), 0, "n/a", "n/a", "n/a", "n/a",
                  b.first_s < 0 ? "never" : Cell(b.first_s).c_str());
      continue;
    }
    std::printf("%-24s %8d %8.1f %8.2f %8.1f %8.1f %10.2f\n", name.c_str(), b.frames, b.mean_mm,
                b.sd_mm, b.min_mm, b.max_mm, b.first_s);
  }

  std::optional<eval::JointErrorTable> table;
  if (!o.truth.empty()) {
    const io::JointTrack truth = io::ReadJointCsv(o.truth);
    table = eval::CompareJoints(solved, truth, o.after_s);
    std::printf(
        "\njoint-centre error against %s (%d frames matched): RMSE (mm) over the frames "
        "from S seconds of motion on; 'uninit' counts frames the joint was not yet "
        "initialised\n",
        o.truth.c_str(), table->matched_frames);
    std::printf("%-12s", "joint");
    for (double a : table->after_s)
      std::printf(" %9s %7s", ("after " + Cell(a) + "s").c_str(), "uninit");
    std::printf("\n");
    for (const eval::JointErrorRow& row : table->rows) {
      std::printf("%-12s", row.joint.c_str());
      for (std::size_t a = 0; a < table->after_s.size(); ++a) {
        std::printf(" %9s %7d", Cell(row.rmse_mm[a]).c_str(), row.uninitialised[a]);
      }
      std::printf("\n");
    }
    std::printf("%-12s", "median");
    for (std::size_t a = 0; a < table->after_s.size(); ++a) {
      std::printf(" %9s %7s", Cell(table->median_rmse_mm[a]).c_str(), "");
    }
    std::printf("\n%-12s", "worst");
    for (std::size_t a = 0; a < table->after_s.size(); ++a) {
      std::printf(" %9s %7s", Cell(table->worst_rmse_mm[a]).c_str(), "");
    }
    std::printf("\n");
  }

  if (o.json.empty()) return;
  std::ofstream out(o.json);
  if (!out) throw std::runtime_error(o.json + ": cannot open for writing");
  JsonWriter j(out);
  const auto array = [&j](const char* key, const auto& values) {
    j.Key(key).BeginArray();
    for (const auto v : values) j.Value(static_cast<double>(v));
    j.EndArray();
  };
  j.BeginObject();
  j.Key("joints_csv").Value(o.in);
  j.Key("bones_after_s").Value(o.bones_after_s);
  j.Key("bones").BeginArray();
  for (const eval::BoneLength& b : bones) {
    j.BeginObject();
    j.Key("from").Value(b.from);
    j.Key("to").Value(b.to);
    j.Key("frames").Value(static_cast<double>(b.frames));
    j.Key("mean_mm").Value(b.mean_mm);
    j.Key("sd_mm").Value(b.sd_mm);
    j.Key("min_mm").Value(b.min_mm);
    j.Key("max_mm").Value(b.max_mm);
    j.Key("first_s").Value(b.first_s);
    j.EndObject();
  }
  j.EndArray();
  if (table) {
    j.Key("truth_csv").Value(o.truth);
    j.Key("matched_frames").Value(static_cast<double>(table->matched_frames));
    array("after_s", table->after_s);
    array("median_rmse_mm", table->median_rmse_mm);
    array("worst_rmse_mm", table->worst_rmse_mm);
    j.Key("joints").BeginArray();
    for (const eval::JointErrorRow& row : table->rows) {
      j.BeginObject();
      j.Key("joint").Value(row.joint);
      array("rmse_mm", row.rmse_mm);
      array("max_mm", row.max_mm);
      array("compared", row.compared);
      array("uninitialised", row.uninitialised);
      j.EndObject();
    }
    j.EndArray();
  }
  j.EndObject();
  out << "\n";
  if (!out) throw std::runtime_error(o.json + ": write failed");
}

}  // namespace

void RegisterJoints(CLI::App& app) {
  auto o = std::make_shared<JointsOptions>();
  CLI::App* cmd = app.add_subcommand(
      "joints",
      "Statistics of a joints CSV (skel solve --joints-out): bone-length mean and spread over "
      "the take, and with --truth each joint's RMSE against the true centres");
  cmd->add_option("in", o->in, "Joints CSV")->required()->check(CLI::ExistingFile);
  cmd->add_option("--truth", o->truth, "True joints CSV (skel synth --truth-joints)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--after", o->after_s,
                  "Seconds of motion after which errors are counted (repeatable)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--bones-after", o->bones_after_s,
                  "Bone lengths count from this long after both joints are initialised (s)")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  cmd->add_option("--json", o->json, "Also write the results as JSON");
  cmd->callback([o] { Run(*o); });
}

}  // namespace skel::tools
