// The modular scheme as a real-time controller: a tick takes the desired curve at its time and
// gives joint targets and target rates, with bounded work; cold solves run on a planner thread
// beside it. A user with their own robot or simulator drives it, as mujoco_mpc's Agent or a
// ros2_control controller is driven; hyperfit's ControlLoop drives it against MuJoCo.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "hyperfit/control/planner.h"
#include "hyperfit/scheme/scheme.h"

namespace hyperfit {

/// The control loop's timing and limits.
struct ControllerParams {
  double period = 0.004;        // control period (s), > 0
  int replan_ticks = 10;        // a plan is applied this many ticks after it was asked for (>= 1)
  double speed_limit = 3.0;     // joint speed limit (rad/s), > 0: no target moves faster
  bool wait_for_plans = true;   // a plan not ready when due is waited for (a simulation's logs
                                // then do not depend on the machine); false: applied when ready
  /// Throws std::invalid_argument naming the bad field.
  void Check() const;
};

/// The default replan delay: a plan is applied this long after it was asked for. The planner's
/// cold solve of a 24-joint 3-D curve, on one thread beside the control loop, takes 18 ms in the
/// median and up to 160 ms on a shared 2-core machine (follow_the_leader, plan_seconds).
constexpr double kDefaultReplanSeconds = 0.2;
/// ControllerParams::replan_ticks for a control period (s): kDefaultReplanSeconds, rounded up.
int DefaultReplanTicks(double period);

/// What one tick gives and what it cost.
struct ControlStep {
  std::vector<double> q;         // joint targets (rad), chain order
  std::vector<double> qdot;      // their rates (rad/s): (q - previous q) / period
  double target_speed_max = 0;   // max |qdot| (rad/s), <= speed_limit
  bool plan_asked = false;       // this tick asked the planner for a cold solve
  bool plan_applied = false;     // a plan took effect on this tick
  bool plan_late = false;        // the plan due on this tick was not ready in time
  bool cold_on_tick = false;     // the tick's own work included a cold solve (never, by design)
  double tick_seconds = 0;       // the tick's own compute time (wall), without wait_seconds
  double wait_seconds = 0;       // the time it waited for a late plan (wait_for_plans only)
  double plan_seconds = 0;       // the applied plan's compute time on the planner thread (wall)
};

/// A tick: a bounded warm solve from the last accepted solution (Scheme::Track without a cold
/// fallback); a plan that arrived replaces it when its gain outweighs the move to it; the
/// targets move towards the accepted solution at most at the joint speed limit. A tick whose
/// solution misses a junction, or whose shape strays from the last plan's, asks the planner.
class Controller {
 public:
  /// Ticks solve with `scheme` (which must outlive the controller; where its module
  /// controllers run is its executor's business); the planner thread solves with a scheme of
  /// its own, of the same chain and settings, on one thread. `first` is a cold solve for the
  /// robot at rest (its q are the first targets). Throws std::invalid_argument on bad params or
  /// a first solution that does not fit the chain.
  /// `plan_solve`: the planner's solve (default Scheme::Solve).
  Controller(Scheme* scheme, ControllerParams params, SchemeResult first, PlanSolve plan_solve = {});

  /// One tick on the curve at the tick's time, with the robot's root body at X_WB.
  const ControlStep& Tick(const Backbone& curve, const Pose& X_WB);
  /// One tick of a tip path: the last module moves the tip to `tip_W` (paper section 2.4).
  const ControlStep& TickTip(const Eigen::Vector3d& tip_W, const Pose& X_WB);

  /// The accepted solution of the last tick (its q is where the targets move to).
  const SchemeResult& solution() const { return solution_; }
  const ControlStep& step() const { return step_; }
  const ControllerParams& params() const { return params_; }
  long ticks() const { return tick_; }
  int plans() const { return plans_; }      // plans applied so far
  int asked() const { return asked_; }      // plans asked for so far

 private:
  void Adopt(const Backbone& curve, const Pose& X_WB);
  bool Strays(const SchemeResult& r) const;
  // the targets one tick towards `goal`; `jumped`: the goal is a new plan, not the old one moved
  void MoveTargets(const std::vector<double>& goal, bool jumped);

  ControllerParams params_;
  Scheme& scheme_;
  Planner planner_;
  SchemeResult solution_;
  ControlStep step_;
  std::vector<double> goal_;  // the goal of the last tick (the accepted solution's q)
  long tick_ = 0;
  long asked_tick_ = -1;
  int plans_ = 0, asked_ = 0;
};

}  // namespace hyperfit
