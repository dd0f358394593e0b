// Method::kWholeBody: the whole-body shape solver (hyperfit/scheme/wholebody/solver.h) as a
// configuration of the scheme, its answer reported like the other methods': the modules, the
// junction frames they reach, the controllers' loads and the shape metrics.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "hyperfit/scheme/scheme.h"
#include "hyperfit/scheme/wholebody/solver.h"
#include "wall_clock.h"

namespace hyperfit {
namespace {

// A control tick's whole-body rounds: a bounded amount of work per control period, from an
// answer that is already near the moved curve's optimum.
constexpr int kTrackRounds = 3;
// The tick's proximal weight: it damps the step towards the previous q without holding the
// robot off a curve that moved (a joint moves ~1e-3 rad per unit of shape gradient).
constexpr double kTrackProximal = 1e-3;
// A tip this far from the curve has not met its end constraint (MeasureJunctions' tolerance).
constexpr double kTipMet = 1e-6;

// the curve point nearest `p` at or after point `from`: a junction's index on the curve
int NearestIndex(const Backbone& curve, const Eigen::Vector3d& p, int from) {
  const NearestPoint n = curve.Nearest(p, from, -1);
  const int i = n.segment;
  if (i + 1 >= curve.size()) return i;
  return (p - curve.point(i)).norm() <= (p - curve.point(i + 1)).norm() ? i : i + 1;
}

// module j's report: its joints of the whole-body answer, its shape and its controller's work
ModuleReport ModuleOf(const wholebody::WholeBodyResult& wb, const Segmentation& seg, int j, int nm) {
  ModuleReport mr;
  mr.kind = seg.kinds[j];
  mr.first_joint = j * nm;
  mr.segment_length = seg.segment_length[j];
  ModuleSolution& s = mr.solution;
  s.index = j;
  s.q = Eigen::Map<const Eigen::VectorXd>(wb.q.data() + j * nm, nm);
  s.q_fit = s.q;
  const bool moving = j < wb.moving;
  // a moving module's start and end are the nodes it shares: met exactly by construction; the
  // last one's end constraint is the tip on the curve
  const bool met = !(moving && j + 1 == wb.moving) || wb.tip_distance <= kTipMet;
  s.status = !moving ? SolveStatus::kNotRun : met ? SolveStatus::kConverged : SolveStatus::kMaxIterations;
  s.shape_cost = moving ? wb.module_shape[j] : 0.0;
  s.shape_cost_fit = s.shape_cost;
  if (moving) s.load = wb.modules[j];
  return mr;
}

}  // namespace

SchemeResult Scheme::FromWholeBody(const Backbone& curve, const wholebody::WholeBodyResult& wb, const Segmentation& seg,
                                   const Load& main) const {
  SchemeResult r;
  r.method = params_.method;
  r.q = wb.q;
  r.base = wb.base;
  r.segmentation = seg;
  const int m = static_cast<int>(seg.kinds.size());
  for (int j = 0; j < m; ++j) {
    r.modules.push_back(ModuleOf(wb, seg, j, params_.module_joints));
    r.load.modules.push_back(r.modules.back().solution.load);
  }
  r.load.main = main;
  r.load.main += wb.main;
  // the junctions are the frames the modules reach (each module starts where the one before
  // ends), each at the curve point nearest it
  for (int j = 0; j <= seg.full && j < static_cast<int>(wb.junctions.size()); ++j) {
    const int from = j == 0 ? 0 : r.junctions.back().index;
    r.junctions.push_back({j == 0 ? 0 : NearestIndex(curve, wb.junctions[j].p, from), wb.junctions[j]});
  }
  ReportJunctions(curve, &r);
  // the tip slides along the curve: its error is its distance to the curve, not to a sample
  if (seg.full > 0) {
    const Pose& tip = wb.junctions[seg.full];
    const NearestPoint n = curve.Nearest(tip.p, r.junctions[seg.full - 1].index, -1);
    const SmoothPoint on = curve.NearestSmooth(tip.p, n);  // where the tip was placed
    r.tip_error = on.distance;
    r.tip_angle_error = std::acos(std::clamp(tip.R.col(0).dot(on.tangent), -1.0, 1.0));
    // the robot covers the curve up to where its tip lies, not up to Eq. 1's last point
    if (wb.moving == seg.full) r.segmentation.covered_length = n.arc;
  }
  r.all_met = r.all_met && wb.tip_distance <= kTipMet;
  return r;
}

SchemeResult Scheme::SolveWholeBody(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous,
                                    int inject_fault_module) {
  const auto t0 = std::chrono::steady_clock::now();
  wholebody_->InjectFault(inject_fault_module);
  wholebody::WholeBodyResult wb;
  try {
    wb = wholebody_->Solve(curve, X_WB);  // segments the curve first
  } catch (const wholebody::ShootingCallFailed& e) {
    wholebody_->InjectFault(-1);
    return HeldWholeBody(curve, X_WB, previous, e);
  }
  wholebody_->InjectFault(-1);
  SchemeResult r = FromWholeBody(curve, wb, wholebody_->segmentation(), Load());
  r.solve_seconds = wb.seconds;
  r.seconds = Since(t0);
  // what the result is worth (not part of the controllers' work)
  Measure(curve, &r);
  r.reference_rms = ModuleShapeRms(r);
  return r;
}

SchemeResult Scheme::TrackWholeBody(const Backbone& curve, const Pose& X_WB, const SchemeResult& previous) {
  if (static_cast<int>(previous.q.size()) != chain_.joints()) return SolveWholeBody(curve, X_WB);
  const auto t0 = std::chrono::steady_clock::now();
  wholebody::WholeBodyResult wb;
  try {
    wb = wholebody_->TrackFrom(curve, X_WB, previous.q, kTrackRounds, kTrackProximal);
  } catch (const wholebody::ShootingCallFailed& e) {
    SchemeResult held = HeldWholeBody(curve, X_WB, &previous.q, e);
    held.warm = true;
    held.tick = previous.tick + 1;
    return held;
  }
  SchemeResult r = FromWholeBody(curve, wb, wholebody_->segmentation(), Load());
  r.warm = true;
  r.tick = previous.tick + 1;
  r.reference_rms = previous.reference_rms;
  r.solve_seconds = wb.seconds;
  r.seconds = Since(t0);
  return r;
}

SchemeResult Scheme::HeldWholeBody(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous,
                                   const wholebody::ShootingCallFailed& e) {
  SchemeResult r;
  r.method = params_.method;
  r.base = X_WB;
  r.segmentation = wholebody_->segmentation();
  const int n = chain_.joints(), nm = params_.module_joints;
  r.q = previous && static_cast<int>(previous->size()) == n ? *previous : std::vector<double>(n, 0.0);
  for (int j = 0; j < static_cast<int>(r.segmentation.kinds.size()); ++j) {
    ModuleReport mr;
    mr.kind = r.segmentation.kinds[j];
    mr.first_joint = j * nm;
    mr.segment_length = r.segmentation.segment_length[j];
    ModuleSolution& s = mr.solution;
    s.index = j;
    s.q = Eigen::Map<const Eigen::VectorXd>(r.q.data() + j * nm, nm);
    s.q_fit = s.q;
    const bool moving = mr.kind != ModuleKind::kUncontrolled;
    s.status = moving ? SolveStatus::kFailed : SolveStatus::kNotRun;
    s.message = j == e.module ? e.why : "module " + std::to_string(e.module + 1) + " did not answer: its target kept";
    r.modules.push_back(mr);
    r.load.modules.push_back(Load());
  }
  r.all_met = false;
  Measure(curve, &r);
  return r;
}

}  // namespace hyperfit
