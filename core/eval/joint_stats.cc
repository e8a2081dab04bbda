#include "core/eval/joint_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include "core/markerset/markerset.h"

namespace skel::eval {
namespace {

int IndexOf(const std::vector<std::string>& names, std::string_view name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

JointErrorTable CompareJoints(const io::JointTrack& solved, const io::JointTrack& truth,
                              std::span<const double> after_s) {
  for (double a : after_s) {
    if (!std::isfinite(a) || a < 0.0) {
      throw std::invalid_argument("start times must be finite and >= 0 s");
    }
  }
  JointErrorTable table;
  table.after_s.assign(after_s.begin(), after_s.end());
  const std::size_t n_after = after_s.size();
  std::vector<std::pair<int, int>> pairs;  // (solved column, truth column)
  for (std::size_t j = 0; j < solved.joints.size(); ++j) {
    const int t = IndexOf(truth.joints, solved.joints[j]);
    if (t < 0) continue;
    pairs.emplace_back(static_cast<int>(j), t);
    JointErrorRow row;
    row.joint = solved.joints[j];
    row.rmse_mm.assign(n_after, 0.0);
    row.max_mm.assign(n_after, 0.0);
    row.compared.assign(n_after, 0);
    row.uninitialised.assign(n_after, 0);
    table.rows.push_back(std::move(row));
  }
  if (pairs.empty()) throw std::invalid_argument("the two joint tracks share no joint");
  std::unordered_map<std::int64_t, std::size_t> truth_row;
  for (std::size_t i = 0; i < truth.frame.size(); ++i) truth_row.emplace(truth.frame[i], i);
  const double t0 = truth.time_s.empty() ? 0.0 : truth.time_s.front();
  for (std::size_t i = 0; i < solved.frame.size(); ++i) {
    const auto it = truth_row.find(solved.frame[i]);
    if (it == truth_row.end()) continue;
    ++table.matched_frames;
    const double t = truth.time_s[it->second] - t0;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const JointEstimate& s = solved.rows[i][static_cast<std::size_t>(pairs[k].first)];
      const JointEstimate& g = truth.rows[it->second][static_cast<std::size_t>(pairs[k].second)];
      if (g.state == JointState::kUninitialised) continue;  // no truth for this frame
      JointErrorRow& row = table.rows[k];
      for (std::size_t a = 0; a < n_after; ++a) {
        if (t + 1e-9 < after_s[a]) continue;
        if (s.state == JointState::kUninitialised) {
          ++row.uninitialised[a];
          continue;
        }
        const double e = (s.p_WJ - g.p_WJ).norm();
        row.rmse_mm[a] += e * e;
        row.max_mm[a] = std::max(row.max_mm[a], e);
        ++row.compared[a];
      }
    }
  }
  if (table.matched_frames == 0) throw std::invalid_argument("the two joint tracks share no frame");
  table.median_rmse_mm.assign(n_after, 0.0);
  table.worst_rmse_mm.assign(n_after, 0.0);
  for (std::size_t a = 0; a < n_after; ++a) {
    std::vector<double> values;
    for (JointErrorRow& row : table.rows) {
      row.rmse_mm[a] =
          row.compared[a] > 0 ? std::sqrt(row.rmse_mm[a] / row.compared[a]) : std::nan("");
      values.push_back(std::isnan(row.rmse_mm[a]) ? std::numeric_limits<double>::infinity()
                                                  : row.rmse_mm[a]);
    }
    table.median_rmse_mm[a] = Median(values);
    table.worst_rmse_mm[a] = *std::max_element(values.begin(), values.end());
  }
  return table;
}

std::vector<BoneLength> BoneLengths(const io::JointTrack& track, double after_convergence_s) {
  std::vector<BoneLength> bones;
  for (const StandardBone& b : kStandardBones) {
    const int a = IndexOf(track.joints, b.from);
    const int c = IndexOf(track.joints, b.to);
    if (a < 0 || c < 0) continue;
    BoneLength bone;
    bone.from = std::string(b.from);
    bone.to = std::string(b.to);
    double sum = 0.0, sum2 = 0.0;
    for (std::size_t i = 0; i < track.frame.size(); ++i) {
      const JointEstimate& ja = track.rows[i][static_cast<std::size_t>(a)];
      const JointEstimate& jc = track.rows[i][static_cast<std::size_t>(c)];
      if (ja.state == JointState::kUninitialised || jc.state == JointState::kUninitialised) {
        continue;
      }
      if (bone.first_s < 0.0) bone.first_s = track.time_s[i];
      if (track.time_s[i] + 1e-9 < bone.first_s + after_convergence_s) continue;
      const double l = (ja.p_WJ - jc.p_WJ).norm();
      if (bone.frames == 0) bone.min_mm = bone.max_mm = l;
      bone.min_mm = std::min(bone.min_mm, l);
      bone.max_mm = std::max(bone.max_mm, l);
      sum += l;
      sum2 += l * l;
      ++bone.frames;
    }
    if (bone.frames > 0) {
      bone.mean_mm = sum / bone.frames;
      const double var =
          bone.frames > 1 ? (sum2 - sum * sum / bone.frames) / (bone.frames - 1) : 0.0;
      bone.sd_mm = std::sqrt(std::max(0.0, var));
    }
    bones.push_back(bone);
  }
  return bones;
}

}  // namespace skel::eval
