// The one-off solve: segment, survey and choose, solve the chosen paths, repair, report.
#include <chrono>

#include "compose.h"
#include "hyperfit/scheme/scheme.h"
#include "path_solve.h"
#include "wall_clock.h"

namespace hyperfit {
namespace {

// A module whose base lies this far (times the WLN tolerance) from its planned frame is repaired.
constexpr double kDriftTolerances = 10;

}  // namespace

SchemeResult Scheme::Solve(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous,
                           int inject_fault_module) {
  return SolveFrom(curve, X_WB, previous, inject_fault_module, params_.base_roll);
}

SchemeResult Scheme::SolveFrom(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous,
                               int inject_fault_module, bool base_roll) {
  if (pipeline_.single) return SolveSingle(curve, X_WB);
  if (pipeline_.wholebody) return SolveWholeBody(curve, X_WB, previous, inject_fault_module);
  const auto t0 = std::chrono::steady_clock::now();
  SchemeResult r;
  r.method = params_.method;
  Load main_load;  // the main controller's, over every attempt (r is replaced by the one kept)
  MainClock main(&main_load);

  // 1. the main controller segments the curve (Eq. 1)
  main.Start();
  r.segmentation = Segment(chain_, curve, X_WB, params_);
  r.load.modules.assign(r.segmentation.kinds.size(), Load());
  main.Stop();
  r.segment_seconds = Since(t0);

  // 2.-3. survey and choose, solve the chosen paths: first with each module picking its own
  // end roll; if no path's modules all meet their ends that way, again with the rolls fixed
  r = Attempts(curve, r, base_roll, previous, inject_fault_module, &main);

  // 4. modules whose base was not reached are re-solved from the frame they reached
  if (pipeline_.repair && !r.free_roll) {
    const auto tr = std::chrono::steady_clock::now();
    Repair(&r);
    r.repair_seconds = Since(tr);
  }
  r.seconds = Since(t0);
  r.load.main = main_load;

  // what the result is worth (not part of the controllers' work)
  ReportJunctions(curve, &r);
  r.planned = r.choice;
  Measure(curve, &r);
  r.reference_rms = ModuleShapeRms(r);
  return r;
}

SchemeResult Scheme::Attempts(const Backbone& curve, const SchemeResult& segmented, bool base_roll,
                              const std::vector<double>* previous, int inject_fault_module, MainClock* main) {
  SchemeResult r = segmented;
  for (const bool free : {pipeline_.free_roll, false}) {
    SchemeResult attempt = segmented;
    attempt.load = r.load;  // the work of every attempt counts, whichever is kept
    const bool met = Attempt(curve, SolveMode{free, base_roll}, previous, inject_fault_module, &attempt, main);
    if (free == pipeline_.free_roll || met) {
      r = std::move(attempt);
    } else {
      r.load = attempt.load;
    }
    if (met || !free) break;
  }
  return r;
}

bool Scheme::Attempt(const Backbone& curve, SolveMode mode, const std::vector<double>* previous,
                     int inject_fault_module, SchemeResult* r, MainClock* main) {
  // 2. the module controllers survey candidate junctions; the main controller chooses paths
  // through them (Eq. 1's junctions when there is no survey, or no path reaches every module)
  const auto ts = std::chrono::steady_clock::now();
  std::vector<SurveyedPath> paths;
  if (pipeline_.candidates && params_.candidates.survey && r->segmentation.full > 0)
    paths = SurveyPaths(curve, mode, inject_fault_module, r, main);
  r->choice.complete = !paths.empty();
  if (paths.empty()) paths.push_back(EquationOnePath(curve, r->segmentation, inject_fault_module));
  r->survey_seconds = Since(ts);

  // 3. the module controllers solve each path's segments; the best path is kept
  const auto tm = std::chrono::steady_clock::now();
  const bool met = SolvePaths(curve, paths, mode, previous, r, main);
  r->solve_seconds = Since(tm);
  return met;
}

bool Scheme::SolvePaths(const Backbone& curve, const std::vector<SurveyedPath>& paths, SolveMode mode,
                        const std::vector<double>* previous, SchemeResult* r, MainClock* main) {
  const Segmentation& seg = r->segmentation;
  // each module's task narrowed to its pair on each path, from the survey's fit and test
  main->Start();
  const std::vector<ModuleTask> solve = NarrowedTasks(paths, seg);
  main->Stop();
  // a path whose modules pick their own end rolls is solved module after module, each from the
  // frame its predecessor reached (the paths side by side); the others' modules all at once
  const std::vector<ModuleSolution> sols =
      mode.free_roll ? SolveEachPath(paths, solve, seg, previous) : SolveAll(solve, previous);

  // the path whose modules all met their end frames at the least shape cost (else the first),
  // the robot assembled from its answers
  main->Start();
  const PathPick pick = BestPath(seg, sols, paths.size());
  const SurveyedPath& path = paths[pick.best];
  r->choice.cost = path.choice.cost;
  for (size_t j = 0; j < path.layers.size(); ++j) r->junctions.push_back(path.layers[j][path.choice.node[j]]);
  r->free_roll = mode.free_roll && !path.fixed;
  AssembleAnswers(chain_, params_.module_joints, curve, sols, pick.best, 1, r);
  const size_t m = seg.kinds.size();
  r->solve_tasks.assign(solve.begin() + pick.best * m, solve.begin() + (pick.best + 1) * m);
  main->Stop();
  return pick.met;
}

std::vector<ModuleSolution> Scheme::SolveEachPath(const std::vector<SurveyedPath>& paths,
                                                  const std::vector<ModuleTask>& solve, const Segmentation& seg,
                                                  const std::vector<double>* previous) {
  const size_t m = seg.kinds.size();
  std::vector<ModuleSolution> sols(solve.size());
  pool_->Run(static_cast<int>(paths.size()), [&](int worker, int k) {  // a lost controller is rethrown
    const SurveyedPath& p = paths[k];
    const Pose X_WB = p.layers[0][p.choice.node[0]].frame * chain_.root_offset().Inverse();
    std::vector<double> q(chain_.joints(), 0.0);
    SurveyedPlan plan(&solve[k * m], seg, p.fixed);
    PathSolve path(chain_, params_.module_joints, seg, 0, X_WB * chain_.root_offset(),
                   [&](const ModuleTask& t) { return SolveOne(worker, t, previous); }, &q, &sols[k * m]);
    path.Run(static_cast<int>(m), plan);  // (never given up: a miss keeps its best answer)
  });
  return sols;
}

void Scheme::Repair(SchemeResult* r) {
  const std::vector<ModuleTask>& solve = r->solve_tasks;
  // serial: a module's base depends on every module before it
  const int controlled = r->segmentation.controlled();
  for (int j = 1; j < controlled; ++j) {
    ModuleReport& mr = r->modules[j];
    if (mr.solution.status == SolveStatus::kFailed) continue;
    const Pose X = ReachedBase(chain_, r->base, r->q, mr.first_joint);
    const Pose& planned = r->junctions[j].frame;
    if ((X.p - planned.p).norm() <= kDriftTolerances * params_.wln.tol_pos &&
        RotationAngle(X.R, planned.R) <= kDriftTolerances * params_.wln.tol_rot)
      continue;
    ModuleTask t = Narrow(solve[j], 0, solve[j].ends.empty() ? -1 : 0, ModuleVector(), ModuleVector());
    t.starts[0].frame = X;  // the same segment and end frame, seen from where the base is
    ModuleReply reply = std::move(executor_->Run(ModuleCall::kSolve, {&t}, -1)[0]);
    if (!reply.ok) {
      mr.solution.status = SolveStatus::kFailed;
      mr.solution.message = reply.error;
      continue;
    }
    mr.solution = std::move(reply.solution);
    mr.solution.repaired = true;
    r->load.modules[j] += mr.solution.load;
    ++r->repaired;
    for (int i = 0; i < mr.solution.q.size(); ++i) r->q[mr.first_joint + i] = mr.solution.q(i);
  }
}

}  // namespace hyperfit
