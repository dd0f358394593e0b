// Bracketing (Eq. 2) and the grid fit of k joints at a time (Eq. 3).
#pragma once

#include <vector>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/scheme/params.h"

namespace hyperfit {

/// Statistics of one fit.
struct FitStats {
  double cost = 0;        // sum over windows of the best window cost
  long evaluations = 0;   // link-end positions evaluated
  long distance_tests = 0;  // point-to-segment distance tests run (the kernel's inner loop)
  long bound_tests = 0;     // bounding-sphere tests of bracket chunks (skip whole chunks)
  int windows = 0;        // windows fitted
  Pose end;               // the frame after the last fitted joint, as the fit composed it
  int next = 0;           // the curve point the next window's bracket would start from
};

/// Grid fit of a chain (based at the identity, or at a given base pose) to `curve` (same frame),
/// k joints at a time.
/// Each window: the bracket starts at the curve point nearest the window's base (searching
/// forward only) and extends until its arc length reaches bracket_scale * l_k (Eq. 2); the
/// window cost is the sum over the window's link ends of the squared distance to the
/// bracketed polyline (Eq. 3); `commit` joints are kept and the next window starts after them.
/// Joints beyond `joints_to_fit` (default all) are left at 0. Writes q (chain.joints()).
/// Branch-and-bound (params.prune) starts each window from an incumbent and returns the same fit
/// as the exhaustive search. Keeps its buffers and grid tables between calls (no allocation
/// once they have grown; one fitter per thread).
class GridFitter {
 public:
  FitStats Fit(const Chain& chain, const Backbone& curve, const FitParams& params, double* q,
               int joints_to_fit = -1) {
    return Fit(chain, curve, 0, curve.size() - 1, Pose(), params, q, joints_to_fit);
  }
  /// The same fit with the chain based at `base` (curve frame) along the curve's points
  /// [first, last] only (no copy of the curve).
  FitStats Fit(const Chain& chain, const Backbone& curve, int first, int last, const Pose& base,
               const FitParams& params, double* q, int joints_to_fit = -1);

 private:
  struct Candidate {
    Eigen::Matrix3d R;  // A = Rot(u, v) * L, rotation part
    Eigen::Vector3d p;  // translation part
    double value;       // joint angle
  };
  // the window cost of each joint in turn at its link end's nearest grid value (`choice` out)
  double GreedyCost(const Eigen::Matrix3d& R0, const Eigen::Vector3d& p0, int* choice);
  // the window cost of the candidates `choice` (one per window joint), Search's objective
  double WindowCost(const Eigen::Matrix3d& R, const Eigen::Vector3d& p, const int* choice);
  double Search(int depth, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, double partial);
  // squared distance to the bracket polyline, exact when below `bound`; +inf when it is
  // proven to be >= bound (the caller discards such a candidate)
  double Dist2(const Eigen::Vector3d& p, double bound);
  void Chunks();  // bounding spheres of runs of kChunk bracket segments
  // the grid tables of window joints i .. i + kk - 1; returns the length of their links
  double WindowTables(const Chain& chain, const FitParams& params, int i, int kk);
  // the bracket (Eq. 2) of a window based at p with links l_k long, from curve point `start`
  // on; returns its first point, where the next window's bracket starts
  int Bracket(const Backbone& curve, const Eigen::Vector3d& p, double l_k, int start, int last);
  // the branch-and-bound incumbent of the window at joint i (the committed joints q, the
  // window's base frame F): best_choice_ and a bound a hair above its cost
  void Incumbent(const Chain& chain, const FitParams& params, int i, int kk, const double* q, const Pose& F);

  static constexpr int kChunk = 8;
  // the grid candidates of a joint (its axis, link and grid), kept across windows and fits:
  // joints alike (a snake's yaw joints, say) share one table
  struct Table {
    Eigen::Vector3d axis;
    Pose link;
    double lo, hi, step;
    std::vector<Candidate> candidates;
  };
  int TableIndex(const Chain& chain, int j, const FitParams& params);  // finds or adds joint j's
  static constexpr size_t kMaxTables = 64;
  std::vector<Table> tables_;
  const std::vector<Candidate>* table_[kMaxModuleJoints] = {};  // per joint of the window
  std::vector<Eigen::Vector3d> bracket_;       // bracket polyline points
  std::vector<Eigen::Vector3d> seg_dir_;       // bracket segment vectors
  std::vector<double> seg_len2_;               // their squared lengths
  std::vector<Eigen::Vector3d> chunk_center_;  // chunk c: segments [c * kChunk, (c + 1) * kChunk)
  std::vector<double> chunk_radius_;           // radius of a ball holding the chunk's points
  std::vector<double> chunk_d2_;               // per query: squared distance to the centres
  double chunk_radius_max_ = 0;
  long distance_tests_ = 0, bound_tests_ = 0;
  int depth_ = 0;                              // joints in the current window
  double best_ = 0;
  long evaluations_ = 0;
  bool prune_ = true;
  int choice_[kMaxModuleJoints] = {};
  int best_choice_[kMaxModuleJoints] = {};
};

}  // namespace hyperfit
