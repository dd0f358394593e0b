// Feasibility-aware segmentation (beyond the paper): the main controller places the junctions
// and rolls their frames so that every module's six end constraints are reachable, before any
// module controller runs.
#pragma once

#include <vector>

#include "scheme/main_controller.h"
#include "scheme/module_controller.h"
#include "scheme/thread_pool.h"

namespace hf {

/// What the planner chose and what it cost.
struct JunctionPlan {
  bool planned = false;        // false: Eq. 1's junctions were kept (planning off, or no plan
                               // reached every module: then `unreached` says how many failed)
  double roll = 0;             // roll offset of every junction frame about the tangent (rad)
  std::vector<double> shifts;  // arc-length shift of each junction 1..m-1 from Eq. 1's place
  int tests = 0;               // reachability tests run (all candidates)
  bool escalated = false;      // the first rolls reached no plan: max_rolls were tried
  int unreached = 0;           // modules whose chosen junctions failed the test
  double test_shape_cost = 0;  // shape cost of the chosen plan's tests
  double seconds = 0;          // wall time of the planning
};

/// Plans the junctions of `seg` (from Segment) for `chain` and `curve`: for each roll offset
/// of the frames (rolls candidates over [0, 180); the base frame's roll is turned too if
/// params.junctions.base_roll), junctions 1..m-1 are placed greedily at the smallest shift
/// from Eq. 1's point (within shift_max) for which module j and, looking one ahead, module
/// j+1 pass a reachability test (a coarse grid fit plus a short bounded WLN solve). The roll
/// with the fewest unreachable modules, then the lowest test shape cost, wins, and `seg` is
/// rewritten in place - only if it reaches every module; otherwise Eq. 1's junctions stay. The candidates run in parallel on `pool` with one controller per worker.
JunctionPlan PlanJunctions(const Chain& chain, const Backbone& curve, const SchemeParams& params, ThreadPool* pool,
                           std::vector<ModuleController>* controllers, Segmentation* seg);

}  // namespace hf
