#include "path_solve.h"

#include <algorithm>
#include <utility>

namespace hyperfit {
namespace {

// A module solved from the frame its predecessor reached starts from its survey's fit and test
// when that frame is within this of its candidate (rad), else from a fit of its own.
constexpr double kSeedAngle = 0.2;
// A control tick whose module misses its junction moves the junction along the curve, within
// this many survey steps of Eq. 1's point (as far as the survey widens, and one more), before
// it chooses every junction again ...
constexpr int kTrackShifts = 3;
// ... in quarter steps, nearest first: a junction the previous answer no longer reaches (a
// module at its joint limits) moves as little as it must, and the shape with it (whole steps
// took follow_the_leader's worst link-end distance from 0.05 to 0.68 in single ticks)
constexpr int kTrackShiftDivisions = 4;

bool Met(const ModuleSolution& s) { return s.status == SolveStatus::kConverged; }

}  // namespace

PathSolve::PathSolve(const Chain& chain, int module_joints, const Segmentation& seg, int first, const Pose& base,
                     SolveModule solve, std::vector<double>* q, ModuleSolution* sols)
    : chain_(chain), module_joints_(module_joints), seg_(seg), first_(first), reached_(chain), solve_(std::move(solve)),
      q_(q), sols_(sols) {
  reached_.frames[first * module_joints] = base;
}

bool PathSolve::Run(int last, PathPlan& plan) {
  for (int j = first_; j < last; ++j) {
    ModuleSolution sol = plan.First(*this, j);
    if (seg_.kinds[j] == ModuleKind::kFull && !Met(sol) && !plan.Rescue(*this, j, &sol)) return false;
    Take(j, sol);
  }
  return true;
}

void PathSolve::Take(int j, const ModuleSolution& sol) {
  sols_[j] = sol;
  for (int i = 0; i < sol.q.size(); ++i) (*q_)[j * module_joints_ + i] = sol.q(i);
  ForwardKinematicsFrom(chain_, q_->data(), j * module_joints_, (j + 1) * module_joints_, &reached_);
}

ModuleSolution SurveyedPlan::First(PathSolve& path, int j) {
  if (!FromReached(j)) return path.Solve(planned_[j]);
  // from the frame reached; the survey's fit and test, from its candidate, seed it only when
  // that frame is near the candidate
  tried_ = planned_[j];
  tried_.starts[0].frame = path.Reached(j);
  if (RotationAngle(tried_.starts[0].frame.R, planned_[j].starts[0].frame.R) > kSeedAngle) {
    tried_.q_fit.resize(0);
    tried_.q_seed.resize(0);
  }
  return path.Solve(tried_);
}

bool SurveyedPlan::Rescue(PathSolve& path, int j, ModuleSolution* sol) {
  if (!FromReached(j)) return true;
  // the other start: the survey's seeds if they were left out, else a fit of its own
  const ModuleTask& planned = planned_[j];
  ModuleTask other = tried_;
  other.q_fit = tried_.q_fit.size() ? ModuleVector() : planned.q_fit;
  other.q_seed = tried_.q_seed.size() ? ModuleVector() : planned.q_seed;
  ModuleSolution from_other = path.Solve(other);
  if (Met(from_other)) {
    *sol = std::move(from_other);
    return true;
  }
  // not reached from there: the module before ends on the candidate frame instead (its six
  // constraints), where the survey reached this module's end
  ModuleTask before = planned_[j - 1];
  if (j - 1 > 0) before.starts[0].frame = path.Reached(j - 1);
  before.settings.free_end_roll = false;
  const ModuleSolution fixed = path.Solve(before);
  if (!Met(fixed)) return true;
  path.Take(j - 1, fixed);
  *sol = path.Solve(planned);
  return true;
}

ModuleSolution KeptRun::First(PathSolve& path, int j) {
  if (j > first_ && j <= t_.seg.full) t_.junctions[j].frame = path.Reached(j);
  if (!TowardPlan(path, j)) Try(path, j, Task(j));
  return t_.sols[j];
}

bool KeptRun::TowardPlan(PathSolve& path, int j) {
  if (j >= t_.seg.full || j + 1 >= static_cast<int>(t_.planned.size()) || (fixed_end_ && j + 1 == last_)) return false;
  const EndFrame kept = t_.junctions[j + 1];
  const int want = t_.planned[j + 1];
  const int fine = std::max(1, step_ / kTrackShiftDivisions);
  const int lo = t_.junctions[j].index + 2;
  const int hi = j + 1 < t_.seg.full ? t_.junctions[j + 2].index - 2 : t_.curve.size() - 1;
  const int at = std::clamp(kept.index + std::clamp(want - kept.index, -fine, fine), lo, hi);
  if (at == kept.index) return false;
  t_.junctions[j + 1] = {at, NextFrame(t_.curve, kept.frame, at)};
  Try(path, j, Task(j));
  if (Met(j)) return true;
  t_.junctions[j + 1] = kept;  // from where it was; the try's work counts
  return false;
}

bool KeptRun::Rescue(PathSolve& path, int j, ModuleSolution* sol) {
  if (fixed_end_ && j + 1 == last_) return false;  // the next run starts from this junction
  const EndFrame planned = t_.junctions[j + 1];
  ShiftEnd(path, j);
  const bool bounded = t_.work == TickWork::kBounded;
  if (!Met(j) && !bounded) {  // cold: from a grid fit of its own, with the scheme's extra starts
    t_.junctions[j + 1] = planned;
    ModuleTask task = Task(j);
    task.q_fit.resize(0);
    task.q_seed.resize(0);
    task.near_arcs.resize(0);
    task.settings.refine = t_.cold;
    Try(path, j, std::move(task));
  }
  *sol = t_.sols[j];
  return Met(j) || bounded;
}

ModuleTask KeptRun::Task(int j) {
  // the main controller's task for module j: one start and one end (already narrowed to its
  // segment), seeded by its previous answer
  main_.Start();
  Layers layers(t_.junctions.size());
  for (int l = j; l <= j + 1 && l < static_cast<int>(layers.size()); ++l) layers[l] = {t_.junctions[l]};
  ModuleTask task = MakeTask(t_.chain, t_.curve, t_.seg, layers, j, t_.module_joints, t_.settings);
  if (j < t_.seg.controlled()) {
    const ModuleSolution& was = t_.previous.modules[j].solution;
    task.q_fit = task.q_seed = was.q;
    task.near_arcs = was.near_arcs;
  }
  if (fixed_end_ && j + 1 == last_) task.settings.free_end_roll = false;
  main_.Stop();
  return task;
}

void KeptRun::Try(PathSolve& path, int j, ModuleTask task) {
  t_.tasks[j] = std::move(task);
  ModuleSolution next = path.Solve(t_.tasks[j]);
  next.load += t_.sols[j].load;  // the work of every try counts
  t_.sols[j] = std::move(next);
}

void KeptRun::ShiftEnd(PathSolve& path, int j) {
  // within kTrackShifts steps of Eq. 1's point (the tip: back only), nearer to it first
  const EndFrame planned = t_.junctions[j + 1];
  const int eq1 = t_.seg.end_index[j];
  const int lo = std::max(t_.junctions[j].index + 2, eq1 - kTrackShifts * step_);
  const int hi = j + 1 < t_.seg.full ? std::min(t_.junctions[j + 2].index - 2, eq1 + kTrackShifts * step_) : eq1;
  const int fine = std::max(1, step_ / kTrackShiftDivisions);
  const int toward = planned.index > eq1 ? -fine : fine;
  for (int k = 1; k <= 2 * kTrackShiftDivisions * kTrackShifts && !Met(j); ++k) {
    const int at = planned.index + (k + 1) / 2 * (k % 2 ? toward : -toward);  // +-1, +-2, ... fine steps
    if (at < lo || at > hi) continue;
    t_.junctions[j + 1] = {at, NextFrame(t_.curve, planned.frame, at)};
    Try(path, j, Task(j));
  }
}

}  // namespace hyperfit
