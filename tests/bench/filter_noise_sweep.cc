// The sweep behind the marker filter's process-noise defaults (see marker_filter.cc): on real
// recordings, every marker alternates 1 s measured (with added Gaussian noise) and a gap of
// --gap seconds of pure prediction; for each (q_a, q_w) it prints the RMSE over the gaps, next
// to holding the last value, and how often clean measurements were gated.
//   build/release/tests/filter_noise_sweep --gap 0.25 ../shared/data/mocap/85_12.c3d ...
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "core/io/c3d.h"
#include "core/predict/marker_filter.h"

namespace {

using skel::predict::Fusion;
using skel::predict::MarkerFilter;
using skel::predict::Measurement;

struct Totals {
  double filter_sq = 0.0, hold_sq = 0.0;
  long samples = 0, measured = 0, gated = 0;
};

void Sweep(const std::vector<skel::io::C3dFile>& files, double gap_s, double noise_mm, double qa,
           double qw) {
  MarkerFilter::Options o;
  o.acceleration_psd = qa;
  o.turn_rate_psd = qw;
  Totals t;
  for (const auto& file : files) {
    const auto& rec = file.points;
    const double dt = 1.0 / rec.rate_hz;
    const int gap = static_cast<int>(std::lround(gap_s * rec.rate_hz));
    const int period = gap + static_cast<int>(rec.rate_hz);
    for (int m = 0; m < rec.point_count(); ++m) {
      std::mt19937_64 rng(1234 + static_cast<unsigned>(m));
      std::normal_distribution<double> noise(0.0, noise_mm);
      MarkerFilter filter(o);
      Eigen::Vector3d last = Eigen::Vector3d::Zero();
      const int phase = (m * 37) % period;  // stagger the gaps across markers
      for (int f = 0; f < rec.frame_count; ++f) {
        if (rec.missing(f, m)) {
          filter.Clear();
          continue;
        }
        const float* p = rec.position(f, m);
        const Eigen::Vector3d truth(p[0], p[1], p[2]);
        const bool in_gap = f > 200 && (f + phase) % period >= period - gap;
        filter.Predict(dt);
        if (in_gap && filter.initialized()) {
          t.filter_sq += (filter.position() - truth).squaredNorm();
          t.hold_sq += (last - truth).squaredNorm();
          ++t.samples;
          continue;
        }
        Measurement z;
        z.SetPosition(truth + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)), 1.0);
        last = z.p_WM;
        t.gated += filter.Update(z).position == Fusion::kGated ? 1 : 0;
        ++t.measured;
      }
    }
  }
  std::printf("q_a %8.0e  q_w %6.1f  gap RMSE %7.2f mm  hold %7.2f mm  gated %.4f %%\n", qa, qw,
              std::sqrt(t.filter_sq / static_cast<double>(t.samples)),
              std::sqrt(t.hold_sq / static_cast<double>(t.samples)),
              100.0 * static_cast<double>(t.gated) / static_cast<double>(t.measured));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  double gap_s = 0.25;
  double noise_mm = 0.5;
  std::vector<skel::io::C3dFile> files;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--gap" && i + 1 < argc) {
      gap_s = std::atof(argv[++i]);
    } else if (arg == "--noise-mm" && i + 1 < argc) {
      noise_mm = std::atof(argv[++i]);
    } else {
      files.push_back(skel::io::ReadC3d(arg));
    }
  }
  if (files.empty() || !(gap_s > 0.0)) {
    std::fprintf(stderr, "usage: filter_noise_sweep [--gap S] [--noise-mm S] FILE.c3d...\n");
    return 2;
  }
  std::printf("gap %.3f s, noise %.2f mm, %zu files\n", gap_s, noise_mm, files.size());
  for (double qa : {1e6, 3e6, 1e7, 3e7, 1e8}) Sweep(files, gap_s, noise_mm, qa, 64.0);
  for (double qw : {0.0, 16.0, 256.0}) Sweep(files, gap_s, noise_mm, 1e7, qw);
  return 0;
}
