// Null-space shape refinement of one module, and the shape cost it lowers.
#pragma once

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/scheme/module/wln.h"

namespace hyperfit {

/// Sum of squared distances of the chain's link ends (all but the last, which the end
/// constraint fixes, unless `include_end`) to `curve`, the chain based at `base` (curve frame),
/// against the curve's points [first, last] only (no copy of the curve).
double ShapeCost(const Chain& chain, const Pose& base, const Backbone& curve, int first, int last, const double* q,
                 ChainData* data, bool include_end = false);

/// A module's segment where it lies: the points [first, last] of a curve, and the pose of the
/// module's base frame in the curve's frame. The module's joints, Jacobians and end frame are
/// in its base frame; only the nearest-point queries go to the curve.
struct SegmentView {
  const Backbone& curve;
  Pose base;
  int first = 0, last = 0;
  double Cost(const Chain& chain, const double* q, ChainData* data, bool include_end = false) const {
    return ShapeCost(chain, base, curve, first, last, q, data, include_end);
  }
};

/// Gauss-Newton on the shape cost (squared link-end distances to the segment, nearest points
/// searched near the previous ones) in the null space of the end constraints: each step is the
/// minimum-norm correction of the end error plus the damped shape step projected on the null
/// space of the end Jacobian, line-searched, each trial put back on the constraints by WLN.
/// `mode`: the end constraints kept, kPose (the end frame), kPositionAxis (its position and x
/// axis, the roll free) or kPosition (an unreachable end frame: the position exact, the
/// orientation error weighed into the cost as the displacement it causes one link further on).
class Refiner {
 public:
  explicit Refiner(const Chain& chain) : data_(chain), wln_(chain) {}
  /// Refines q (in/out) on `segment` towards `target` (base frame); at most `iterations`
  /// outer iterations, stopping at one that gains less than `min_gain` of the cost. Returns the
  /// iterations run.
  int Run(const Chain& chain, const SegmentView& segment, const Pose& target, const WlnParams& wln, TaskMode mode,
          double* q, int iterations, double min_gain = 0);
  /// Where the link ends' nearest points were (arcs from the segment's start, one per link end
  /// but the last; a control tick's, whose curve moved little): Run then walks from them along
  /// the curve, not searching a window of it or the whole segment.
  void SearchNear(const SegmentView& segment, const ModuleVector& arcs);
  /// The shape cost of q, its nearest points searched near the last ones found (after Run).
  double Cost(const Chain& chain, const SegmentView& segment, const double* q);
  /// Finds q's nearest points over the whole segment.
  void Locate(const Chain& chain, const SegmentView& segment, const double* q);
  /// The last nearest points found (arcs from the segment's start), empty before any.
  ModuleVector NearArcs(const SegmentView& segment) const;
  long evaluations() const { return evaluations_; }  // link-end positions evaluated so far

 private:
  ChainData data_;
  WlnSolver wln_;
  long evaluations_ = 0;
  // the nearest point to p near segment `hint`: in a window around it, or walked to from it
  NearestPoint Near(const SegmentView& segment, const Eigen::Vector3d& p, int hint) const;
  int hint_[kMaxModuleJoints] = {};  // nearest segment per link end, searched near
  int hints_ = 0;                    // how many of hint_ are set
  bool walk_ = false;                // hints given (a control tick): walk from them
  struct Problem;                    // one Run's constraints, residuals and Jacobians
};

}  // namespace hyperfit
