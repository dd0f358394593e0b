#include "hyperfit/scheme/module/controller.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace hyperfit {
namespace {

// The reachability test of a survey: a short bounded WLN solve, given up early when far off.
constexpr int kTestIterations = 12;        // WLN iterations of a test
constexpr int kTestGiveUpIteration = 5;    // ... which gives up at this iteration if its end
constexpr double kTestGiveUpError = 3e-3;  // error is still above this (position or rad)
constexpr double kTestTol = 1e-6;          // a test reaches its end frame within this

// The extra starts of a solve.
constexpr double kStartsAbove = 1.2;     // they stop at a start whose shape is within this x the fit's
constexpr int kStartIterations = 2;      // refinement iterations per start (the best gets the rest)
constexpr double kFinishMinGain = 3e-3;  // the winner's remaining refinement stops below this gain

WlnParams TestWln(const WlnParams& wln) {
  WlnParams wp = wln;
  wp.bounded = true;
  wp.max_iterations = kTestIterations;
  wp.give_up_iteration = kTestGiveUpIteration;
  wp.give_up_error = kTestGiveUpError;
  return wp;
}

// the end frame's orientation error: the angle between the frames, or between their x axes
// when the end roll is free
double EndAngle(const Pose& target, const Pose& end, bool free_roll) {
  if (!free_roll) return RotationAngle(target.R, end.R);
  return std::acos(std::clamp(target.R.col(0).dot(end.R.col(0)), -1.0, 1.0));
}

void Throw(const ModuleTask& task) {
  throw std::runtime_error("injected fault in module " + std::to_string(task.index + 1));
}

// a module without end constraints to meet (a partial one, or no WLN stage): its fit as it is
void Unconstrained(const ModuleTask& task, const Pose& target, bool partial, ChainData* data, ModuleSolution* sol) {
  const ModuleSettings& set = task.settings;
  const int n = task.chain.joints();
  sol->shape_cost = sol->shape_cost_fit;
  ForwardKinematics(task.chain, Pose(), sol->q.data(), data);
  sol->pos_error = partial ? 0 : (data->frames[n].p - target.p).norm();
  sol->rot_error = partial ? 0 : EndAngle(target, data->frames[n], set.free_end_roll);
  sol->status = !partial && sol->pos_error <= set.wln.tol_pos && sol->rot_error <= set.wln.tol_rot
                    ? SolveStatus::kConverged
                    : SolveStatus::kNotRun;
  if (partial) sol->message = "curve ends inside the module: fitted, end unconstrained";
}

// weighted least norm from the fitted angles, or from the survey's test (Eqs. 4-8)
WlnResult MeetEnd(const ModuleTask& task, const Pose& target, TaskMode mode, WlnSolver* wln, ModuleSolution* sol) {
  const ModuleSettings& set = task.settings;
  WlnResult r = wln->Solve(task.chain, target, set.wln, sol->q_fit.data(), sol->q.data(), mode);
  sol->load.evaluations += r.evaluations;
  if (r.status != SolveStatus::kConverged && task.q_seed.size() == task.chain.joints()) {
    ModuleVector q = sol->q_fit;  // the test's start did not converge: try from the fit
    const WlnResult f = wln->Solve(task.chain, target, set.wln, sol->q_fit.data(), q.data(), mode);
    sol->load.evaluations += f.evaluations;
    if (f.status == SolveStatus::kConverged) {
      r = f;
      sol->q = q;
    }
  }
  sol->wln_iterations = r.iterations;
  return r;
}

// shape refinement in the null space of the end constraints (an end missed: its position kept,
// its orientation weighed); the end constraints' status after it
SolveStatus RefineShape(const ModuleTask& task, const SegmentView& segment, const Pose& target, TaskMode mode,
                        SolveStatus status, WlnSolver* wln, Refiner* refiner, ChainData* data, ModuleSolution* sol) {
  const ModuleSettings& set = task.settings;
  const Chain& chain = task.chain;
  const int n = chain.joints();
  if (!set.refine_stage || set.refine.iterations <= 0 || n <= 6) return status;
  const bool position_only = status != SolveStatus::kConverged;
  const TaskMode kept = position_only ? TaskMode::kPosition : mode;
  sol->refine_iterations = refiner->Run(chain, segment, target, set.wln, kept, sol->q.data(), set.refine.iterations);
  sol->load.evaluations += refiner->evaluations();
  const WlnResult f = wln->Solve(chain, target, set.wln, sol->q.data(), sol->q.data(), kept);
  sol->load.evaluations += f.evaluations;
  sol->wln_iterations += f.iterations;
  if (!position_only || f.status != SolveStatus::kConverged) return f.status;
  // the position is met; the orientation stays as the refinement left it
  ForwardKinematics(chain, Pose(), sol->q.data(), data);
  return EndAngle(target, data->frames[n], set.free_end_roll) <= set.wln.tol_rot ? SolveStatus::kConverged
                                                                                 : SolveStatus::kUnreachable;
}

// the end errors, and why when not converged
void ReportEnd(const ModuleTask& task, const Pose& target, ChainData* data, ModuleSolution* sol) {
  const int n = task.chain.joints();
  ForwardKinematics(task.chain, Pose(), sol->q.data(), data);
  sol->pos_error = (data->frames[n].p - target.p).norm();
  sol->rot_error = EndAngle(target, data->frames[n], task.settings.free_end_roll);
  if (sol->status != SolveStatus::kConverged)
    sol->message = std::string("end constraints ") + ToString(sol->status) + ": position error " +
                   std::to_string(sol->pos_error) + ", orientation error " + std::to_string(sol->rot_error) + " rad";
}

// a survey's reachability tests from start `a` and its fit towards each end candidate (Eqs.
// 4-8); with a free end roll one test per end point, the edge going to the candidate of the
// roll reached there
void TestEnds(const ModuleTask& task, int a, const ModuleVector& q_fit, WlnSolver* wln, ChainData* data, Survey* s) {
  const Chain& chain = task.chain;
  const Backbone& curve = task.stretch;
  const int n = chain.joints();
  const EndFrame& start = task.starts[a];
  const WlnParams wp = TestWln(task.settings.wln);
  const Pose X_base = start.frame.Inverse();
  const bool free_roll = task.settings.free_end_roll;
  const TaskMode mode = free_roll ? TaskMode::kPositionAxis : TaskMode::kPose;
  for (int b = 0; b < static_cast<int>(task.ends.size()); ++b) {
    const EndFrame& end = task.ends[b];
    if (end.index <= start.index + 1) continue;
    if (free_roll && b > 0 && task.ends[b - 1].index == end.index) continue;  // point tested
    const Pose target = X_base * end.frame;
    if (target.p.norm() >= chain.length() || !WristWithinReach(chain, target)) continue;
    ++s->tests;
    ModuleVector q = q_fit;
    const WlnResult w = wln->Solve(chain, target, wp, q_fit.data(), q.data(), mode);
    s->load.evaluations += w.evaluations;
    if (!(w.pos_error <= kTestTol && w.rot_error <= kTestTol)) continue;
    int to = b;
    Pose reached = end.frame;
    if (free_roll) {
      ForwardKinematics(chain, start.frame, q.data(), data);
      reached = data->frames[n];
      double nearest = INFINITY;
      for (int c = b; c < static_cast<int>(task.ends.size()) && task.ends[c].index == end.index; ++c) {
        const double d = RotationAngle(data->frames[n].R, task.ends[c].frame.R);
        if (d < nearest) {
          nearest = d;
          to = c;
        }
      }
    }
    s->edges.push_back({a, to, ShapeCost(chain, start.frame, curve, start.index, end.index, q.data(), data), q, reached});
    s->load.evaluations += n;
  }
}

}  // namespace

bool WristWithinReach(const Chain& chain, const Pose& target) {
  const int n = chain.joints();
  if (n == 0) return false;
  // end = wrist + R_last L.p and R_end = R_last L.R, so wrist = end - R_end v with v = L.R^T L.p:
  // its component along the end's x axis is fixed, the rest turns with the roll
  const Pose& L = chain.link(n - 1);
  const Eigen::Vector3d v = L.R.transpose() * L.p;
  const double reach = chain.length() - chain.link_length(n - 1);  // the links before the last
  const Eigen::Vector3d on_axis = target.p - v.x() * target.R.col(0) - chain.root_offset().p;
  return on_axis.norm() - std::hypot(v.y(), v.z()) <= reach + 1e-9;
}

Survey ModuleController::Answer(const ModuleTask& task) {
  const double cpu0 = ThreadCpuSeconds();
  if (task.inject_fault) Throw(task);
  const Chain& chain = task.chain;
  const Backbone& curve = task.stretch;
  const int n = chain.joints();
  const bool partial = task.kind == ModuleKind::kPartial;
  Survey s;
  s.index = task.index;
  ChainData data(chain);
  WlnSolver wln(chain);
  // every fit runs as far as the farthest end candidate (a partial module: the curve's end)
  int far = curve.size() - 1;
  if (!partial) {
    far = 0;
    for (const EndFrame& e : task.ends) far = std::max(far, e.index);
  }
  for (int a = 0; a < static_cast<int>(task.starts.size()); ++a) {
    const EndFrame& start = task.starts[a];
    // 1. the grid fit from this start (Eqs. 2-3)
    ModuleVector q_fit = ModuleVector::Zero(n);
    const int fitted = partial ? chain.JointsCovering(curve.arc(far) - curve.arc(start.index)) : n;
    if (a < static_cast<int>(task.start_fits.size()) && task.start_fits[a].size() == n)
      q_fit = task.start_fits[a];  // made before, over this stretch
    else if (task.settings.fit_stage && far > start.index)
      s.load.evaluations +=
          fitter_.Fit(chain, curve, start.index, far, start.frame, task.settings.fit, q_fit.data(), fitted).evaluations;
    s.fits.push_back(q_fit);
    if (partial) {
      s.edges.push_back(
          {a, -1, ShapeCost(chain, start.frame, curve, start.index, far, q_fit.data(), &data, true), q_fit, Pose()});
      s.load.evaluations += n;
      continue;
    }
    // 2. a reachability test towards each end candidate
    TestEnds(task, a, q_fit, &wln, &data, &s);
  }
  s.load.cpu_seconds = ThreadCpuSeconds() - cpu0;
  return s;
}

ModuleSolution ModuleController::Solve(const ModuleTask& task) {
  const double cpu0 = ThreadCpuSeconds();
  if (task.inject_fault) Throw(task);
  const Chain& chain = task.chain;
  const int n = chain.joints();
  ModuleSolution sol;
  sol.index = task.index;
  sol.q_fit.setZero(n);
  sol.q.setZero(n);
  if (task.kind == ModuleKind::kUncontrolled || task.starts.empty()) {
    sol.status = SolveStatus::kNotRun;
    sol.message = "beyond the curve: held straight";
    return sol;
  }
  const ModuleSettings& set = task.settings;
  const bool partial = task.kind == ModuleKind::kPartial || task.ends.empty();
  const EndFrame& start = task.starts[0];
  const int last = partial ? task.stretch.size() - 1 : task.ends[0].index;
  if (last <= start.index) throw std::invalid_argument("module task: its end is not after its start");
  // the segment where it lies, and the end frame in the module's base frame (frame j-1)
  const SegmentView segment{task.stretch, start.frame, start.index, last};
  const Pose target = partial ? Pose() : start.frame.Inverse() * task.ends[0].frame;
  ChainData data(chain);
  WlnSolver wln(chain);

  // 1. bracketing and grid fit (Eqs. 2-3), or the survey's fit from this start
  Fit(task, segment, partial, &data, &sol);
  if (partial || !set.wln_stage) {
    Unconstrained(task, target, partial, &data, &sol);
    sol.load.cpu_seconds = ThreadCpuSeconds() - cpu0;
    return sol;
  }
  // 2. weighted least norm from the fitted angles, or from the survey's test (Eqs. 4-8)
  const TaskMode mode = set.free_end_roll ? TaskMode::kPositionAxis : TaskMode::kPose;
  const WlnResult r = MeetEnd(task, target, mode, &wln, &sol);
  // 3. shape refinement in the null space of the end constraints (near the nearest points the
  // task names, when it names them), and the extra starts
  Refiner refiner(chain);
  const bool near = task.near_arcs.size() == n - 1;
  if (near) refiner.SearchNear(segment, task.near_arcs);
  sol.status = RefineShape(task, segment, target, mode, r.status, &wln, &refiner, &data, &sol);
  sol.shape_cost = near ? refiner.Cost(chain, segment, sol.q.data()) : segment.Cost(chain, sol.q.data(), &data);
  if (set.refine_stage) ExtraStarts(chain, segment, target, task, &sol);
  if (sol.starts > 0) refiner.Locate(chain, segment, sol.q.data());  // q may be another start's
  sol.near_arcs = refiner.NearArcs(segment);
  ReportEnd(task, target, &data, &sol);
  sol.load.cpu_seconds = ThreadCpuSeconds() - cpu0;
  return sol;
}

void ModuleController::Fit(const ModuleTask& task, const SegmentView& segment, bool partial, ChainData* data,
                           ModuleSolution* sol) {
  const Chain& chain = task.chain;
  const ModuleSettings& set = task.settings;
  const int n = chain.joints();
  if (task.q_fit.size() == n) {
    sol->q_fit = task.q_fit;
  } else if (set.fit_stage) {
    // a partial segment: fit the links it covers, the rest stay straight
    const int first = segment.first, last = segment.last;
    const int fitted = partial ? chain.JointsCovering(task.stretch.arc(last) - task.stretch.arc(first)) : n;
    const FitStats fs = fitter_.Fit(chain, task.stretch, first, last, segment.base, set.fit, sol->q_fit.data(), fitted);
    sol->fit_cost = fs.cost;
    sol->load.evaluations += fs.evaluations;
  }
  sol->q = task.q_seed.size() == n ? task.q_seed : sol->q_fit;
  // the fit's shape: reported as the fit's cost, and what extra starts stop against (a control
  // tick, seeded by its previous answer and without extra starts, needs none)
  const bool seeded = task.q_fit.size() == n && task.q_seed.size() == n;
  if (partial || !set.wln_stage || !seeded || (set.refine_stage && set.refine.starts > 0)) {
    sol->shape_cost_fit = segment.Cost(chain, sol->q_fit.data(), data, partial);
    if (task.q_fit.size() == n) sol->fit_cost = sol->shape_cost_fit;
  }
}

void ModuleController::ExtraStarts(const Chain& chain, const SegmentView& segment, const Pose& target,
                                   const ModuleTask& task, ModuleSolution* out) {
  const ModuleSettings& set = task.settings;
  const int n = chain.joints();
  ModuleSolution& sol = *out;
  // only when the end was missed: run after every poor shape of a met end, they would fall on
  // the hardest modules alone and unbalance the controllers' load (3-D paper curve: largest /
  // mean module CPU 1.28 instead of 1.19) for 0.00016 RMS on average over 1000 random curves
  if (sol.status == SolveStatus::kConverged || set.refine.starts <= 0 || set.refine.iterations <= 0 || n <= 6) return;
  double best = INFINITY;
  ChainData data(chain);
  WlnSolver wln(chain);
  Refiner refiner(chain);
  const TaskMode mode = set.free_end_roll ? TaskMode::kPositionAxis : TaskMode::kPose;
  // random starts, deterministic per module: half anywhere in the limits, half near straight;
  // each put on the end constraints, refined kStartIterations and kept if the best so far
  bool from_start = false;
  std::seed_seq seq{0x68667374u, static_cast<unsigned>(task.index)};
  std::mt19937 rng(seq);
  for (int k = 0; k < set.refine.starts; ++k) {
    if (best <= kStartsAbove * sol.shape_cost_fit) break;  // a start brought it near the fit's
    ++sol.starts;
    ModuleVector q(n);
    const double scale = k % 2 ? 1.0 : 0.3;
    for (int i = 0; i < n; ++i) q(i) = scale * std::uniform_real_distribution<double>(chain.lower(i), chain.upper(i))(rng);
    WlnResult s = wln.Solve(chain, target, set.wln, q.data(), q.data(), mode);
    sol.load.evaluations += s.evaluations;
    sol.wln_iterations += s.iterations;
    if (s.status != SolveStatus::kConverged) continue;
    sol.refine_iterations += refiner.Run(chain, segment, target, set.wln, mode, q.data(),
                                         std::min(set.refine.iterations, kStartIterations));
    s = wln.Solve(chain, target, set.wln, q.data(), q.data(), mode);
    sol.load.evaluations += s.evaluations;
    sol.wln_iterations += s.iterations;
    if (s.status != SolveStatus::kConverged) continue;
    const double c = segment.Cost(chain, q.data(), &data);
    if (c < best) {
      best = c;
      from_start = true;
      sol.q = q;
      sol.status = SolveStatus::kConverged;
    }
  }
  if (from_start && kStartIterations < set.refine.iterations) {
    // the winner gets the rest of the refinement
    ModuleVector q = sol.q;
    sol.refine_iterations +=
        refiner.Run(chain, segment, target, set.wln, mode, q.data(), set.refine.iterations - kStartIterations, kFinishMinGain);
    const WlnResult s = wln.Solve(chain, target, set.wln, q.data(), q.data(), mode);
    sol.load.evaluations += s.evaluations;
    if (s.status == SolveStatus::kConverged && segment.Cost(chain, q.data(), &data) <= best) sol.q = q;
  }
  sol.load.evaluations += refiner.evaluations();
  sol.shape_cost = segment.Cost(chain, sol.q.data(), &data);
}

}  // namespace hyperfit
