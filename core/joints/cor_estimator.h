// Joint centre of rotation, estimated sequentially (DESIGN section 3.3).
//
// Two modes, independent of each other, in one object per joint:
//
// 1. Both segments have a pose (the usual case). Parent A has pose (R_WA, p_WA) and child B has
//    pose (R_WB, p_WB) in the world W. The joint centre is a point fixed in both local frames:
//        R_WA c_A + p_WA = R_WB c_B + p_WB.
//    Each frame gives three linear equations in x = (c_A, c_B):
//        [R_WA, -R_WB] x = p_WB - p_WA,
//    the symmetric (SCoRE, Ehrig et al. 2006) form of the sequential estimator of Cameron &
//    Lasenby (2005). AddFrame accumulates the 6x6 normal equations N x = g in running sums (with
//    a weight per frame and an optional forgetting factor); Solve solves them in the eigenbasis
//    of N; Centre maps the estimate into the world each frame.
//
//    Which directions of x the data determine depends only on the relative rotation
//    R_AB = R_WA^T R_WB, never on how the parent moves in the world: one frame's block has the 3D
//    null space {(R_AB c, c)}, and N's null space is the intersection of those over the added
//    frames. It is 3D while R_AB has not changed (a held pose), 1D when R_AB has only turned
//    about one axis n (a hinge: the centre may slide along the axis, null vector (n_A, n_B)), and
//    empty once R_AB has turned about two axes. Real near-hinges (knees, elbows) make the smallest
//    eigenvalue small rather than zero; Solve detects that and fixes the point on the axis by a
//    stable rule (see Solve).
//
// 2. Only A has a pose (sphere fit, Gamage & Lasenby 2002). A marker M on B, expressed in A's
//    frame, moves on a sphere about c_A. AddPoint accumulates the algebraic sphere fit in running
//    sums; SolveSphere returns centre and radius.
//
// Units: positions in mm, rotations as proper rotation matrices. The eigenvalues of N are
// dimensionless "frame weight": each fully weighted frame adds a block with eigenvalues
// 0,0,0,2,2,2.
//
// Real-time safety: AddFrame, Solve, Centre, AddPoint, SolveSphere and Reset are real-time safe:
// fixed-size Eigen, no heap allocation, no exceptions, no logging. Bad data (non-finite poses,
// weights outside [0, 1]) is reported through AddResult, never thrown. Options are checked once
// with Options::IsValid, which is the only function that may allocate (it writes the message).
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <string>

namespace skel::joints {

class CorEstimator {
 public:
  struct Options {
    // A frame joins the sums only when R_AB has turned by at least this angle (rad) since the
    // last added frame. Removes the bias of long held poses (the T-pose of the report's first two
    // seconds) and keeps N from being dominated by one pose. >= 0.
    double min_rotation_change_rad = 0.05;
    // Forgetting factor lambda in (0, 1], applied to the sums once per *added* frame (so a held
    // pose forgets nothing). 1 = remember everything; 0.95 ~ the last 20 added frames.
    double forgetting_factor = 1.0;
    // Convergence: every direction Solve treats as observed must have an eigenvalue of N at least
    // this large (units of frame weight; 1 ~ half a fully weighted, well-spread frame). > 0.
    double min_eigenvalue = 1.0;
    // ... except the weakest direction, which may be this weak (the data's estimate along it is
    // then rough, a few times the per-frame noise) or hinge-like. In (0, min_eigenvalue].
    double min_weak_eigenvalue = 0.05;
    // Near-hinge: the smallest eigenvalue is below hinge_ratio times the second smallest, or
    // below min_weak_eigenvalue while the second smallest is above min_eigenvalue. Its direction is then treated as
    // unobserved (taken from the prior). In (0, 1).
    double hinge_ratio = 0.02;
    // Directions with eigenvalue <= unobserved_ratio * largest eigenvalue are unobserved
    // (numerically zero). In (0, hinge_ratio).
    double unobserved_ratio = 1e-6;
    // Sphere mode: a point joins the sums only when it is at least this far (mm, in A's frame)
    // from the last added point. >= 0.
    double min_point_spacing_mm = 2.0;
    // Sphere mode convergence: smallest eigenvalue of the weighted point scatter (mm^2; the
    // variance of the points along their thinnest direction) must reach this. > 0.
    double sphere_min_eigenvalue_mm2 = 25.0;

    // False, with a message naming the field, its value and the rule, when an option is invalid.
    // `why` may be null. Not real-time safe (formats a string).
    bool IsValid(std::string* why) const;
  };

  enum class AddResult {
    kAdded,
    kSkippedSmallRotation,  // R_AB (or the point) has not changed enough since the last addition
    kSkippedZeroWeight,     // weight == 0: nothing changes
    kRejected,              // non-finite input or weight outside [0, 1]: nothing changes
  };

  struct Summary {
    int frames_added = 0;
    // Eigenvalues of N, ascending (units of frame weight).
    double smallest_eigenvalue = 0.0;
    double second_eigenvalue = 0.0;
    double largest_eigenvalue = 0.0;
    // smallest / second smallest: the hinge measure (0 for an exact hinge, ~1 for a ball joint).
    double hinge_measure = 0.0;
    // largest / smallest observed eigenvalue (0 when nothing is observed).
    double condition = 0.0;
    int unobserved_directions = 6;  // directions set from the prior instead of the data
    bool converged = false;         // "not yet initialised" until true
    bool hinge_like = false;
    Eigen::Vector3d hinge_axis_A = Eigen::Vector3d::Zero();  // unit, in A's frame, when hinge_like
    Eigen::Vector3d hinge_axis_B = Eigen::Vector3d::Zero();  // the same axis in B's frame
    Eigen::Vector3d c_A = Eigen::Vector3d::Zero();           // centre in A's frame (mm)
    Eigen::Vector3d c_B = Eigen::Vector3d::Zero();           // centre in B's frame (mm)
  };

  struct WorldCentre {
    Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  // mean of the two mapped estimates (mm)
    double disagreement_mm = 0.0;  // |(R_WA c_A + p_WA) - (R_WB c_B + p_WB)|: a quality measure
    bool converged = false;
  };

  struct SphereSummary {
    int points_added = 0;
    double smallest_eigenvalue_mm2 = 0.0;  // of the weighted scatter of the points
    bool converged = false;
    Eigen::Vector3d c_A = Eigen::Vector3d::Zero();
    double radius_mm = 0.0;
  };

  // Default options. (Not a default argument: GCC cannot use Options' member initialisers
  // before the enclosing class is complete.)
  CorEstimator();
  // `options` must satisfy IsValid (checked with a debug assert only).
  explicit CorEstimator(const Options& options);

  // --- Mode 1: both segments have poses. ---

  // Accumulates one frame with weight in [0, 1] (lower when the poses rest on predicted markers).
  // The first frame with positive weight is always added.
  AddResult AddFrame(const Eigen::Matrix3d& R_WA, const Eigen::Vector3d& p_WA,
                     const Eigen::Matrix3d& R_WB, const Eigen::Vector3d& p_WB, double weight);

  // Solves N x = g in the eigenbasis of N. Directions with eigenvalue <= unobserved_ratio * the
  // largest, and the weakest direction when hinge_like, are unobserved: the solution takes the
  // prior's value there. That is, among the least-squares solutions restricted to the observed
  // directions, Solve returns the one nearest the prior x0 = (c_A0, c_B0) in the 6D norm
  // |c_A - c_A0|^2 + |c_B - c_B0|^2. For a hinge that is the point on the axis nearest the prior.
  // The prior is the one given to SetPrior, else the last converged estimate, else zero.
  const Summary& Solve();
  [[nodiscard]] const Summary& summary() const { return summary_; }

  // The current estimate mapped into the world with this frame's poses.
  [[nodiscard]] WorldCentre Centre(const Eigen::Matrix3d& R_WA, const Eigen::Vector3d& p_WA,
                                   const Eigen::Matrix3d& R_WB, const Eigen::Vector3d& p_WB) const;

  // Prior for the unobserved directions, e.g. the midpoint between the two segments' marker
  // centroids expressed in A's and in B's frame.
  void SetPrior(const Eigen::Vector3d& c_A0, const Eigen::Vector3d& c_B0);
  void ClearPrior() { has_prior_ = false; }

  // --- Mode 2: only A has a pose. ---

  // Accumulates marker M of B (p_WM, world) expressed in A's frame, weight in [0, 1].
  AddResult AddPoint(const Eigen::Matrix3d& R_WA, const Eigen::Vector3d& p_WA,
                     const Eigen::Vector3d& p_WM, double weight);
  const SphereSummary& SolveSphere();
  [[nodiscard]] const SphereSummary& sphere_summary() const { return sphere_; }

  // Forgets all data of both modes and the prior.
  void Reset();

  [[nodiscard]] const Options& options() const { return options_; }

 private:
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;

  Options options_;

  // Mode 1 running sums and state.
  Matrix6d normal_ = Matrix6d::Zero();  // N = sum w [R_WA, -R_WB]^T [R_WA, -R_WB]
  Vector6d rhs_ = Vector6d::Zero();     // g = sum w [R_WA, -R_WB]^T (p_WB - p_WA)
  int frames_added_ = 0;
  Eigen::Matrix3d last_R_AB_ = Eigen::Matrix3d::Identity();
  Vector6d prior_ = Vector6d::Zero();
  bool has_prior_ = false;
  Vector6d last_converged_ = Vector6d::Zero();
  bool has_converged_ = false;
  Eigen::SelfAdjointEigenSolver<Matrix6d> eigen_;
  Summary summary_;

  // Mode 2 running sums (weighted, in A's frame) and state.
  double s_w_ = 0.0;                                 // sum w
  Eigen::Vector3d s_p_ = Eigen::Vector3d::Zero();    // sum w p
  Eigen::Matrix3d s_ppT_ = Eigen::Matrix3d::Zero();  // sum w p p^T
  Eigen::Vector3d s_p2p_ = Eigen::Vector3d::Zero();  // sum w |p|^2 p
  double s_p2_ = 0.0;                                // sum w |p|^2
  Eigen::Vector3d last_point_A_ = Eigen::Vector3d::Zero();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> sphere_eigen_;
  SphereSummary sphere_;
};

}  // namespace skel::joints
