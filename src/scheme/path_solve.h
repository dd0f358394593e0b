// A path of modules solved base to tip, each module from the frame its predecessor reached, and
// the fallbacks of a full module that misses its end from there: the one-off solve's paths with
// free end rolls and the control tick's runs.
#pragma once

#include <functional>
#include <vector>

#include "hyperfit/scheme/scheme.h"

namespace hyperfit {

/// One module controller's solve of a task on the calling thread (a failed controller: the
/// module's previous target).
using SolveModule = std::function<ModuleSolution(const ModuleTask&)>;

class PathPlan;

/// Modules [first, last) of a chain solved base to tip: module j's base is the frame its
/// predecessors' answers reach, their link frames extended module by module.
class PathSolve {
 public:
  /// `base`: module `first`'s base frame (world). The answers go to `q` (all joints) and
  /// `sols` (one per module of `seg`, module j at sols[j]).
  PathSolve(const Chain& chain, int module_joints, const Segmentation& seg, int first, const Pose& base,
            SolveModule solve, std::vector<double>* q, ModuleSolution* sols);
  /// Solves modules [first, last): `plan`'s first try of each, its fallbacks when a full module
  /// misses its end. False when the plan gives the path up.
  bool Run(int last, PathPlan& plan);
  /// The frame module j's base reaches (its predecessors taken).
  const Pose& Reached(int j) const { return reached_.frames[j * module_joints_]; }
  /// Module j's answer: into sols and q, and its link frames from its base.
  void Take(int j, const ModuleSolution& sol);
  /// One module controller's solve.
  ModuleSolution Solve(const ModuleTask& task) const { return solve_(task); }

 private:
  const Chain& chain_;
  int module_joints_;
  const Segmentation& seg_;
  int first_;
  ChainData reached_;  // the frames the modules taken so far reached
  SolveModule solve_;
  std::vector<double>* q_;
  ModuleSolution* sols_;
};

/// What a path solve asks of the stage that runs it: each module's first try, and the
/// fallbacks of a full module whose try missed its end.
class PathPlan {
 public:
  virtual ~PathPlan() = default;
  /// Module j's first try.
  virtual ModuleSolution First(PathSolve& path, int j) = 0;
  /// Full module j's try `sol` missed its end: the fallbacks, `sol` the answer to take (they
  /// may take others', e.g. the module before). False: the path stops.
  virtual bool Rescue(PathSolve& path, int j, ModuleSolution* sol) = 0;
};

/// A surveyed path of a solve with free end rolls: module j (but the base module, the modules
/// beyond the curve and a path of Eq. 1's junctions) from the frame reached, seeded by the
/// survey's fit and test when that frame is near its candidate. A module that misses its end
/// from there tries the other seeds (the survey's if they were left out, else a fit of its
/// own); then the module before ends on the candidate frame (six constraints) and the module
/// is solved from that frame. Only the answers taken count their work.
class SurveyedPlan : public PathPlan {
 public:
  /// `planned`: the path's narrowed tasks, one per module of `seg`.
  SurveyedPlan(const ModuleTask* planned, const Segmentation& seg, bool fixed)
      : planned_(planned), seg_(seg), fixed_(fixed) {}
  ModuleSolution First(PathSolve& path, int j) override;
  bool Rescue(PathSolve& path, int j, ModuleSolution* sol) override;

 private:
  bool FromReached(int j) const { return j > 0 && j < seg_.controlled() && !fixed_; }
  const ModuleTask* planned_;
  const Segmentation& seg_;
  bool fixed_;
  ModuleTask tried_;  // the last first try from the frame reached
};

/// What the runs of one control tick share: each run writes its modules' tasks and answers, and
/// the junctions after its first.
struct TickState {
  /// `junctions`: the tick's result's, the kept junction choice.
  TickState(const Chain& chain, int module_joints, const Backbone& curve, const Segmentation& seg,
            const SchemeResult& previous, const ModuleSettings& settings, const RefineParams& cold,
            TickWork work, std::vector<EndFrame>* junctions)
      : chain(chain),
        module_joints(module_joints),
        curve(curve),
        seg(seg),
        previous(previous),
        settings(settings),
        cold(cold),
        work(work),
        junctions(*junctions),
        tasks(seg.kinds.size()),
        sols(seg.kinds.size()),
        q(chain.joints(), 0.0) {}
  const Chain& chain;
  int module_joints;
  const Backbone& curve;
  const Segmentation& seg;
  const SchemeResult& previous;
  ModuleSettings settings;  // the tick's (from the previous answers)
  RefineParams cold;        // a cold solve's refinement and extra starts
  TickWork work;            // bounded: no cold solve, a missed module leaves the run going on
  std::vector<EndFrame>& junctions;
  std::vector<ModuleTask> tasks;     // per module, its last task
  std::vector<ModuleSolution> sols;  // per module, its answer (the work of every try)
  std::vector<double> q;             // all joints
  std::vector<int> planned;          // per junction, its point in the last Solve's choice
};

/// A control tick's run (Scheme::Track) over modules [first, last): each module's task from the
/// kept junctions, its start the frame reached (but the run's first), seeded by its previous
/// answer. A full module that misses its end moves its end junction along the curve, in
/// quarter survey steps within a few steps of Eq. 1's point, nearest first, then solves cold
/// (a grid fit of its own, the scheme's extra starts); still missed, the run stops, and at
/// once when the run's last junction is fixed (`fixed_end`: the next run starts there). A
/// junction that a tick moved off its point of the last Solve's choice first tries one fine step
/// back towards it (shifts that only ever go one way would ratchet the shape away). A
/// bounded tick skips the cold solve and goes on from where the missed module ended. Every
/// try's work counts.
class KeptRun : public PathPlan {
 public:
  /// `main_load`: the main controller's work of the run (building the tasks).
  KeptRun(TickState& tick, int first, int last, bool fixed_end, Load* main_load)
      : t_(tick),
        first_(first),
        last_(last),
        fixed_end_(fixed_end),
        main_(main_load),
        step_(ShiftStep(tick.chain, tick.curve)) {}
  ModuleSolution First(PathSolve& path, int j) override;
  bool Rescue(PathSolve& path, int j, ModuleSolution* sol) override;

 private:
  ModuleTask Task(int j);                   // module j's between its junctions, seeded
  bool TowardPlan(PathSolve& path, int j);  // module j's end one fine step back towards its plan
  void Try(PathSolve& path, int j, ModuleTask task);  // solves it; the answer replaces module j's
  bool Met(int j) const { return t_.sols[j].status == SolveStatus::kConverged; }
  void ShiftEnd(PathSolve& path, int j);    // module j's end junction moved along the curve
  TickState& t_;
  int first_, last_;
  bool fixed_end_;
  MainClock main_;
  int step_;  // the survey's shift step
};

}  // namespace hyperfit
