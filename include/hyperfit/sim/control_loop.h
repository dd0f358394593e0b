// A moving scenario in MuJoCo: at each control tick the main controller samples the desired
// curve, the scheme re-solves from the previous tick (Scheme::Track; a tip path: MoveTip on the
// last module), and the position servos hold the new targets until the next tick. Every tick
// logs the solve's wall time against the control period and the robot against the curve.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "hyperfit/control/controller.h"
#include "hyperfit/curve/motion.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/scheme/scheme.h"
#include "hyperfit/sim/robot_state.h"
#include "hyperfit/sim/simulation.h"

namespace hyperfit {

/// A moving scenario simulated tick by tick: sample the curve, solve, set the servos' targets,
/// log, then step the model to the next tick.
/// The controller's timing and limits for a scenario's control settings on `model`: the period,
/// the replan delay (control.replan_ticks, else DefaultReplanTicks) and the joint speed limit
/// (the model's, JointSpeedLimit; control.
/// joint_speed_limit may lower it). Throws std::invalid_argument for a limit above the model's.
ControllerParams ControllerOf(const ControlSpec& control, const mjModel* model, const Chain& chain);

/// A base bolted to an insertion slide at `base0`, slid along its own x axis by `insertion`.
Pose SlidBase(const Pose& base0, double insertion);

class ControlLoop {
 public:
  /// `first` is the cold solve of motion.At(0) with `scheme` (its base is where the robot is
  /// bolted, at insertion 0); the robot starts at rest on the first tick's solution. `model` must be the
  /// model `chain` was read from; a follow_the_leader motion needs its insertion axis. Throws
  /// std::invalid_argument for a mismatched model, result or settings.
  ControlLoop(const mjModel* model, const Chain& chain, const Motion& motion, const SchemeResult& first,
              Scheme* scheme, const SimSpec& sim, const ControlSpec& control, int module_joints);

  /// Called with the state at a frame time (positions up to date).
  using FrameCallback = std::function<void(const ControlLoop& loop, double time)>;

  /// Runs ticks from t = 0 to sim.duration, one log row per tick (the state at the tick, the
  /// targets it sets), until the state diverges or a module controller is lost
  /// (ModuleControllerLost: SimLog::stopped says why; the log keeps every row before). May be
  /// called once.
  SimLog Run(const FrameCallback& on_frame = {}, double frame_dt = 0);

  /// Columns appended to every row: `row` is called once per tick, after its solve, and
  /// returns one value per name.
  void AddColumns(std::vector<std::string> names, std::function<std::vector<double>()> row);

  /// The log columns (see docs/moving.md): per tick, the solve and its kinematic solution
  /// against the curve, the simulated robot against both, then target_, qpos_ and force_ of
  /// every joint (MJCF names; the insertion axis too, when there is one).
  std::vector<std::string> Columns() const;

  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  const Chain& chain() const { return chain_; }
  int modules() const { return modules_; }
  /// The desired curve and the solution of the current tick.
  const Backbone& curve() const { return sample_.curve; }
  const SchemeResult& result() const { return controller_->solution(); }
  /// The controller the loop drives (its last step: targets, rates, plans, timing).
  const Controller& controller() const { return *controller_; }
  const Eigen::Vector3d* tip_target() const { return sample_.has_tip ? &sample_.tip : nullptr; }
  /// The simulated robot (positions as of the last mj_forward).
  const RobotState& state() const { return state_; }
  /// World position and axis of joint i, of the tip, of the end of module j (1-based;
  /// j = modules: the tip) in the simulation.
  Eigen::Vector3d JointAnchor(int i) const { return state_.JointAnchor(i); }
  Eigen::Vector3d JointAxis(int i) const { return state_.JointAxis(i); }
  Eigen::Vector3d TipPosition() const { return state_.TipPosition(); }
  Eigen::Vector3d JunctionPosition(int j) const { return state_.JunctionPosition(j); }
  /// Ticks whose solve took longer than the control period, and ticks that chose the junctions
  /// again, so far.
  int overruns() const { return overruns_; }
  int rechosen() const { return controller_->plans(); }
  /// Ticks after the first whose own work included a cold solve (0 by design: cold solves run
  /// on the controller's planner thread).
  int cold_on_tick() const { return cold_on_tick_; }

 private:
  void Tick(double t);           // samples the curve, solves, sets the targets
  void SetTargets(const ControlStep& step, double insertion_rate);  // the servos' targets and rates
  bool StepTick(int steps, double t, SimLog* log);  // false if the state diverged
  std::vector<double> Row() const;
  Pose BaseAt(const Motion::Sample& s) const;

  MjModelPtr model_;
  MjDataPtr data_;
  MjDataPtr scratch_;  // the targets' configuration, for the inertial feed-forward
  Chain chain_;
  const Motion& motion_;
  Scheme* scheme_;
  SimSpec sim_;
  ControlSpec control_;
  int nm_, modules_;
  RobotState state_;
  double insertion0_ = 0;          // the insertion of the first solve
  Pose base0_;                      // the first solve's base (at insertion0_)
  double covered0_ = 0;             // a tip path: the length of curve the first solve covers
  Motion::Sample sample_;
  std::unique_ptr<Controller> controller_;  // the ticks' solutions, targets and rates
  std::vector<double> q_;           // the current targets
  std::vector<double> qdot_;        // their rates (the last tick's)
  double insertion_rate_ = 0;       // the slide's target rate (the last tick's)
  bool overrun_ = false;
  int overruns_ = 0, cold_on_tick_ = 0;
  bool ran_ = false;
  std::vector<std::string> extra_columns_;
  std::function<std::vector<double>()> extra_row_;
  std::vector<double> extra_;  // the current tick's
};

}  // namespace hyperfit
