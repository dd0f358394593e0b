#include "hyperfit/control/controller.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hyperfit {
namespace {

// A tick whose module shape RMS grows past this factor of the last plan's asks for a new one:
// each module picks its end roll for its own shape, and as the curve moves the rolls drift
// from what the next module needs.
constexpr double kStrayAbove = 1.5;
// A plan replaces the tick's own solution when its shape RMS is lower by at least this much per
// radian of the largest joint move to it (the blend swings the body off the path meanwhile),
// or when the tick's own solution misses a junction and the plan's does not.
constexpr double kGainPerRadian = 0.02;
// The blend's step stays this much (relative) inside the speed limit, so that the rates, computed
// back from the rounded targets, keep to it.
constexpr double kRoundingMargin = 1e-9;
// The targets' bandwidth: the generated servos' natural frequency (hyperfit gen). A target that
// moves faster only excites the servo, and a tick's answers that alternate between neighbouring
// junction points average out instead of reaching the joints.
constexpr double kTargetBandwidthHz = 6;

// the planner's scheme: the base held where it is bolted, its module controllers on one
// thread (the control loop's own threads keep the others)
SchemeParams PlannerParams(SchemeParams p) {
  p.base_roll = false;
  p.threads = 1;
  return p;
}

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double LargestMove(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

}  // namespace

void ControllerParams::Check() const {
  auto bad = [](const std::string& key, const std::string& what) {
    throw std::invalid_argument("control." + key + ": " + what);
  };
  if (!(period > 0) || !std::isfinite(period)) bad("rate_hz", "the control period must be positive and finite");
  if (replan_ticks < 1) bad("replan_ticks", "must be at least 1");
  if (!(speed_limit > 0) || !std::isfinite(speed_limit)) bad("joint_speed_limit", "must be positive and finite");
}

int DefaultReplanTicks(double period) {
  return std::max(1, static_cast<int>(std::ceil(kDefaultReplanSeconds / period - 1e-9)));
}

Controller::Controller(Scheme* scheme, ControllerParams params, SchemeResult first, PlanSolve plan_solve)
    : params_(params),
      scheme_(*scheme),
      planner_(scheme->chain(), PlannerParams(scheme->params()), std::move(plan_solve)),
      solution_(std::move(first)) {
  params_.Check();
  if (static_cast<int>(solution_.q.size()) != scheme_.chain().joints())
    throw std::invalid_argument("Controller: the first solution does not match the chain");
  step_.q = solution_.q;
  step_.qdot.assign(step_.q.size(), 0.0);
}

const ControlStep& Controller::Tick(const Backbone& curve, const Pose& X_WB) {
  const auto t0 = std::chrono::steady_clock::now();
  step_.plan_asked = step_.plan_applied = step_.plan_late = false;
  step_.plan_seconds = step_.wait_seconds = 0;
  // a bounded warm solve from the last accepted solution: no grid fit, no cold solve
  SchemeResult warm = scheme_.Track(curve, X_WB, solution_, TickWork::kBounded);
  step_.cold_on_tick = warm.rechosen;
  solution_ = std::move(warm);
  // a plan due on this tick replaces it if it is worth the move
  Adopt(curve, X_WB);
  // a solution that misses a junction, or strays, asks for a plan (one at a time)
  if ((!solution_.all_met || Strays(solution_)) && asked_tick_ < 0 &&
      planner_.Ask(tick_, curve, X_WB, solution_.q)) {
    asked_tick_ = tick_;
    step_.plan_asked = true;
    ++asked_;
  }
  MoveTargets(solution_.q, step_.plan_applied);
  ++tick_;
  step_.tick_seconds = Since(t0) - step_.wait_seconds;
  return step_;
}

const ControlStep& Controller::TickTip(const Eigen::Vector3d& tip_W, const Pose& X_WB) {
  const auto t0 = std::chrono::steady_clock::now();
  step_.plan_asked = step_.plan_applied = step_.plan_late = step_.cold_on_tick = false;
  step_.plan_seconds = step_.wait_seconds = 0;
  solution_.q = scheme_.MoveTip(solution_.q, X_WB, tip_W).q;
  MoveTargets(solution_.q, false);
  ++tick_;
  step_.tick_seconds = Since(t0);
  return step_;
}

void Controller::Adopt(const Backbone& curve, const Pose& X_WB) {
  if (asked_tick_ < 0 || tick_ < asked_tick_ + params_.replan_ticks) return;
  std::optional<Plan> plan = planner_.TryTake();
  if (!plan && params_.wait_for_plans) {
    step_.plan_late = true;
    const auto w0 = std::chrono::steady_clock::now();
    plan = planner_.Take();
    step_.wait_seconds = Since(w0);
  }
  if (!plan) {
    step_.plan_late = true;
    return;  // not ready: applied when it is
  }
  asked_tick_ = -1;
  step_.plan_seconds = plan->seconds;
  // the plan solved the curve as it was when asked: warm it onto the curve as it is now
  SchemeResult candidate = scheme_.Track(curve, X_WB, plan->result, TickWork::kBounded);
  step_.cold_on_tick = step_.cold_on_tick || candidate.rechosen;
  if (!candidate.all_met) return;
  const double gain = ModuleShapeRms(solution_) - ModuleShapeRms(candidate);
  const bool better = !solution_.all_met || gain > kGainPerRadian * LargestMove(candidate.q, step_.q);
  if (!better) return;
  candidate.reference_rms = plan->result.reference_rms;
  solution_ = std::move(candidate);
  step_.plan_applied = true;
  ++plans_;
}

bool Controller::Strays(const SchemeResult& r) const {
  return r.reference_rms > 0 && ModuleShapeRms(r) > kStrayAbove * r.reference_rms;
}

void Controller::MoveTargets(const std::vector<double>& goal, bool jumped) {
  // never a non-finite target: hold
  if (!std::all_of(goal.begin(), goal.end(), [](double v) { return std::isfinite(v); })) {
    std::fill(step_.qdot.begin(), step_.qdot.end(), 0.0);
    step_.target_speed_max = 0;
    return;
  }
  // the first tick's targets are its solution: a robot starts at rest on them
  if (tick_ == 0) {
    step_.q = goal_ = goal;
    std::fill(step_.qdot.begin(), step_.qdot.end(), 0.0);
    step_.target_speed_max = 0;
    return;
  }
  // each target follows its goal as a critically damped second-order system with the goal's
  // own rate fed forward (a goal moving at a steady rate is followed without lag; a new plan's
  // jump has no rate), the whole rate vector scaled down until its fastest joint keeps to the
  // speed limit
  const double w = 2 * M_PI * kTargetBandwidthHz, dt = params_.period;
  double fastest = 0;
  for (size_t i = 0; i < step_.q.size(); ++i) {
    const double goal_rate = jumped ? 0.0 : (goal[i] - goal_[i]) / dt;
    step_.qdot[i] += dt * (w * w * (goal[i] - step_.q[i]) + 2 * w * (goal_rate - step_.qdot[i]));
    fastest = std::max(fastest, std::abs(step_.qdot[i]));
  }
  goal_ = goal;
  const double limit = params_.speed_limit * (1 - kRoundingMargin);
  const double scale = fastest > limit ? limit / fastest : 1.0;
  for (size_t i = 0; i < step_.q.size(); ++i) {
    step_.qdot[i] *= scale;
    step_.q[i] += dt * step_.qdot[i];
  }
  step_.target_speed_max = scale * fastest;
}

}  // namespace hyperfit
