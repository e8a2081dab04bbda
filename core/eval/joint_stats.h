// Joint-centre statistics over whole takes, for `skel joints`: errors against a ground truth
// (the joints CSV of `skel synth --truth-joints`) and the spread of the bone lengths of DESIGN
// section 4 (the baseline that skeletal control must improve).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "core/io/joint_csv.h"

namespace skel::eval {

// Per joint, per start time: RMSE and maximum error over the frames from that many seconds of
// motion on (time measured from the truth's first row) in which the solved joint is initialised;
// frames in which it is not are counted apart.
struct JointErrorRow {
  std::string joint;
  std::vector<double> rmse_mm;  // NaN when no frame was compared
  std::vector<double> max_mm;
  std::vector<int> compared;
  std::vector<int> uninitialised;
};

struct JointErrorTable {
  std::vector<double> after_s;
  std::vector<JointErrorRow> rows;  // the joints both tracks have, in the solved track's order
  // Over joints, per start time; a joint with no compared frame counts as infinitely wrong.
  std::vector<double> median_rmse_mm;
  std::vector<double> worst_rmse_mm;
  int matched_frames = 0;  // solved rows whose frame number the truth has
};

// Rows are matched by frame number. Throws std::invalid_argument when the tracks share no joint
// or no frame, or an after_s is negative or not finite.
JointErrorTable CompareJoints(const io::JointTrack& solved, const io::JointTrack& truth,
                              std::span<const double> after_s);

// A bone of DESIGN section 4 over the frames in which both of its joints are initialised, from
// `after_convergence_s` seconds after the first such frame on.
struct BoneLength {
  std::string from, to;
  int frames = 0;
  double mean_mm = 0.0, sd_mm = 0.0, min_mm = 0.0, max_mm = 0.0;
  double first_s = -1.0;  // time of the first frame with both joints initialised; -1 if none
};

// Bones whose joints are both in the track, in kStandardBones order.
std::vector<BoneLength> BoneLengths(const io::JointTrack& track, double after_convergence_s);

}  // namespace skel::eval
