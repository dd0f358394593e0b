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
  long evaluations() const { return evaluations_; }  // link-end positions evaluated so far

 private:
  ChainData data_;
  WlnSolver wln_;
  long evaluations_ = 0;
};

}  // namespace hyperfit
