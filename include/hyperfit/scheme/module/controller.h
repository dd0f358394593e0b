// A module controller: answers its module's task from the task alone.
#pragma once

#include "hyperfit/scheme/module/fit.h"
#include "hyperfit/scheme/module/refine.h"
#include "hyperfit/scheme/module/wln.h"
#include "hyperfit/scheme/task.h"

namespace hyperfit {

/// A necessary condition for `chain` (from its base frame) to put its end on `target`'s
/// position with its x axis on `target`'s, whatever the roll about it: the start of the last
/// link stays within reach of the links before it. A survey skips the test of a pair that
/// fails it (the test could not pass).
bool WristWithinReach(const Chain& chain, const Pose& target);

/// Answers ModuleTasks. Holds only a workspace (grid tables): one controller per thread, any
/// task; an answer depends on the task alone.
class ModuleController {
 public:
  /// For each candidate start: the grid fit from it along the stretch (Eqs. 2-3); for each
  /// candidate end: a short bounded WLN test from that fit (Eqs. 4-8) and, if it reaches the
  /// end frame, the tested configuration's shape cost. A partial module has one edge per
  /// start (its fit, no end). Throws std::runtime_error for a task with inject_fault.
  Survey Answer(const ModuleTask& task);

  /// Solves the segment between the task's first start and first end: the grid fit (or the
  /// survey's, task.q_fit), WLN from it (or from the survey's configuration, task.q_seed) to
  /// the settings' tolerance, the null-space refinement and, when the end is still missed,
  /// extra random starts. Never throws for numerical trouble (the status says it);
  /// throws std::runtime_error for a task with inject_fault.
  ModuleSolution Solve(const ModuleTask& task);

 private:
  // random in-limit starts of a module that missed its end, each put on the end constraints
  // and refined, the best shape kept
  void ExtraStarts(const Chain& chain, const SegmentView& segment, const Pose& target, const ModuleTask& task,
                   ModuleSolution* sol);
  // the solve's grid fit (Eqs. 2-3), or the survey's from its start, its start q and the fit's
  // shape
  void Fit(const ModuleTask& task, const SegmentView& segment, bool partial, ChainData* data, ModuleSolution* sol);
  GridFitter fitter_;
};

}  // namespace hyperfit
