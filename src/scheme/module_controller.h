// A module controller: grid fit, weighted least norm, null-space shape refinement.
#pragma once

#include "scheme/fit.h"
#include "scheme/types.h"
#include "scheme/wln.h"

namespace hf {

/// Sum of squared distances of the chain's link ends (all but the last, which the end
/// constraint fixes, unless `include_end`) to `curve`; chain based at the identity.
/// `last` >= 0: only the curve's points 0..last count.
double ShapeCost(const Chain& chain, const Backbone& curve, const double* q, ChainData* data, bool include_end = false,
                 int last = -1);
/// The same with the chain based at `base` (curve frame), against the curve's points
/// [first, last] only (no copy of the curve).
double ShapeCost(const Chain& chain, const Pose& base, const Backbone& curve, int first, int last, const double* q,
                 ChainData* data, bool include_end = false);

/// Solves ModuleTasks. Holds only a workspace: one controller per thread, any task.
class ModuleController {
 public:
  /// Runs the task's stages; never throws for numerical trouble (the status says it), but a
  /// task with inject_fault throws std::runtime_error (for fault-handling tests).
  ModuleSolution Solve(const ModuleTask& task);

  /// Whether `sol` (a solution of `task`, its extra starts deferred) is one the extra starts
  /// would run for: a full module whose shape cost is above starts_above x its fit's, or whose
  /// end constraints were not met.
  static bool NeedsStarts(const ModuleTask& task, const ModuleSolution& sol);
  /// The extra starts (RefineParams::starts) on `sol` if NeedsStarts, as Solve runs them unless
  /// task.defer_starts: random in-limit starts put on the end constraints and refined, the best
  /// shape kept. Deterministic per module index.
  void ExtraStarts(const ModuleTask& task, ModuleSolution* sol);

 private:
  // Gauss-Newton on the shape cost in the null space of the end constraints
  // (position_only: the end frame is out of reach; keep the position, weigh the orientation)
  // at most `iterations` outer iterations (-1: task.refine_params.iterations)
  int Refine(const ModuleTask& task, bool position_only, double* q, int iterations = -1, double min_gain = 0);
  // status, shape cost and message from the solution's end errors
  static void Conclude(const ModuleTask& task, ModuleSolution* sol, ChainData* data);

  GridFitter fitter_;
};

}  // namespace hf
