// Feasibility-aware segmentation (beyond the paper): the main controller places the junctions
// and rolls their frames so that every module's six end constraints are reachable, before any
// module controller runs.
#pragma once

#include <vector>

#include "scheme/main_controller.h"
#include "scheme/module_controller.h"  // ShapeCost
#include "scheme/thread_pool.h"

namespace hf {

/// What the planner chose and what it cost.
struct JunctionPlan {
  bool planned = false;        // false: Eq. 1's junctions were kept (planning off, or no plan
                               // reached every module: then `unreached` says from which module on)
  double roll = 0;             // roll offset of every junction frame about the tangent (rad)
  std::vector<double> shifts;  // arc-length shift of each junction 1..m-1 from Eq. 1's place
  bool guided = false;         // the guided plan (coarse whole fit) reached every module
  bool free_roll = false;      // each frame's roll is the one its module reached (else `roll`)
  double tip_shift = 0;        // arc-length shift of the tip from Eq. 1's end (<= 0)
  int tests = 0;               // reachability tests run (all candidates)
  bool escalated = false;      // the first rolls reached no plan: max_rolls were tried
  int unreached = 0;           // no plan: the modules from the first one that no candidate
                               // reached to the last (0 when planned)
  double test_shape_cost = 0;  // shape cost of the chosen plan's tests
  double seconds = 0;          // wall time of the planning
};

/// A necessary condition for `chain` (from its base frame) to put its end on `target`'s
/// position with its x axis on `target`'s, whatever the roll about it: the start of the last
/// link stays within reach of the links before it. The planner skips the reachability test of
/// a candidate that fails it (the test could not pass).
bool WristWithinReach(const Chain& chain, const Pose& target);

/// Plans the junctions of `seg` (from Segment) on `curve`: a beam search over junctions
/// 1..m-1, each moved by at most shift_max from Eq. 1's point, keeping the `beam` best
/// candidates that pass a reachability test by the sum of tested shape costs (a candidate that
/// fails ends its path: no plan through it could be applied). Its root
/// layer holds one base frame per roll offset (params.junctions.rolls over [0, 180); the base
/// turns too if base_roll) and mode (free roll: each junction frame takes the roll its module
/// reached; shared: Eq. 1's minimal rotation turned by the offset), all sharing the beam; if no
/// plan reaches every module, the same roots with a beam each, then the rest of max_rolls. A
/// test is a coarse grid fit from the candidate base (one per base) and a short bounded WLN
/// solve; a layer's bases are expanded in parallel on `pool` (merged in order: the plan does not
/// depend on the thread count). The tip stays at Eq. 1's segmentation end (or within Eq. 1's
/// slack of it). The best plan rewrites `seg` (and each module's q_seed) only if it reaches
/// every module; otherwise Eq. 1's junctions stay and the plan says from which module on no
/// candidate was reached.
/// Optionally (params.junctions.guided) a coarse greedy fit of the whole robot proposes a plan
/// first, tested once per module.
/// `thinned` (optional): the curve thinned to every ShapeEvery-th point, if the caller has it.
JunctionPlan PlanJunctions(const Backbone& curve, const SchemeParams& params, ThreadPool* pool, Segmentation* seg,
                           const Backbone* thinned = nullptr);

/// m = floor(shape_spacing / the curve's point spacing), at least 1: the planner's coarse fits
/// and shape costs read every m-th point (decision 19).
int ShapeEvery(const Backbone& curve, const JunctionParams& jp);

}  // namespace hf
