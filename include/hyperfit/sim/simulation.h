// MuJoCo simulation of a solved scheme: the robot moves from q = 0 to the solved joint targets
// along a minimum-jerk (quintic) trajectory of its position servos, holds, and optionally moves
// its tip (paper section 2.4); tracking errors are logged against the kinematic solution and
// the desired curve.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/curve/motion.h"
#include "hyperfit/io/scenario.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/scheme/scheme.h"
#include "hyperfit/sim/robot_state.h"

namespace hyperfit {

/// One tip move (sim.tip_targets) as it was carried out.
struct TipMoveRecord {
  double time = 0;                 // simulated time at which the move started
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double move_time = 0;            // duration of the blend to the new joint targets
  std::string status;              // WLN status of Scheme::MoveTip
  double kinematic_tip_error = 0;  // MoveTip's reached tip vs the target (kinematic)
  double config_change = 0;        // |q_new - q_old| (rad)
  double kinematic_body_motion = 0;  // MoveTip's largest move of a link end outside the last module
  // simulated, over this move's window (until the next move starts or the run ends)
  double end_time = 0;             // when the window ended
  double tip_error = 0;            // at the window's end: simulated tip vs the kinematic one
  double tip_goal_error = 0;       // at the window's end: simulated tip vs the target
  double body_motion = 0;          // largest displacement of a link end outside the last module
                                   // from where it was when the move started
};

/// One injected fault (sim.faults) as it happened.
struct FaultRecord {
  double time = 0;          // simulated time
  std::string kind;         // controller | nan_ctrl | nan_state
  int module = 0;           // 1-based
  std::string status;       // controller: the module's status after the re-solve ("failed")
  std::string message;      // what the controller said / what was done
};

/// The tracking log of one simulation, kept in memory.
struct SimLog {
  std::vector<std::string> columns;         // see Simulation::Columns
  std::vector<std::vector<double>> rows;    // one per logged step, columns.size() values
  bool diverged = false;
  std::string divergence;                   // why it diverged (empty if not)
  std::string stopped;                      // why the run stopped early: a module controller
                                            // was lost (empty if not); the rows before are kept
  long steps = 0;                           // mj_step count
  double sim_time = 0;                      // simulated time reached (s)
  double step_seconds = 0;                  // wall time of stepping and logging (no callbacks)
  int warnings[mjNWARNING] = {};            // d->warning[i].number at the end
  std::vector<TipMoveRecord> tip_moves;
  std::vector<FaultRecord> faults;
  std::vector<int> failed_modules;          // 1-based modules on a kept previous target at the end

  /// Index of a column by name, -1 if absent.
  int Column(const std::string& name) const;
  /// The log as CSV text: a header line, then one line per row (%.10g).
  std::string ToCsv() const;
};

/// MuJoCo's warning names (mjtWarning without the mjWARN_ prefix), index = mjtWarning.
const char* WarningName(int w);

/// Simulates one solved scheme. Works on its own copy of the model (root body moved to the
/// solved base, gravity as the scenario says); the caller's model is not changed.
class Simulation {
 public:
  /// `model` must be the model `chain` was read from (actuator i on joint i is found through
  /// actuator_trnid, in any order). `module_joints` tiles the chain. `scheme` (may be null when
  /// sim.tip_targets is empty) re-solves the last module for tip moves; it must outlive Run.
  /// Throws std::invalid_argument for a joint without an actuator, a mismatched result, or tip
  /// targets or controller faults without a scheme.
  Simulation(const mjModel* model, const Chain& chain, const Backbone& curve, const SchemeResult& result,
             const SimSpec& sim, int module_joints, Scheme* scheme = nullptr);

  /// Called with the state at a frame time (positions up to date: mj_forward was run).
  using FrameCallback = std::function<void(const Simulation& sim, double time)>;
  /// Called after each logged row.
  using RowCallback = std::function<void(const Simulation& sim, const std::vector<double>& row)>;

  /// Runs from t = 0 to sim.duration, or until the state diverges (non-finite qpos/qvel or a
  /// new MuJoCo BADQPOS/BADQVEL/BADQACC warning): then the log ends with the last good row.
  /// `on_frame` is called at t = 0 and every `frame_dt` seconds (frame_dt <= 0: never).
  /// May be called once.
  SimLog Run(const FrameCallback& on_frame = {}, double frame_dt = 0, const RowCallback& on_row = {});

  /// The log columns: time,tip_error,tip_goal_error, junction{j}_error,junction{j}_goal_error
  /// for j = 1..modules, shape_rms,shape_max,max_joint_error,max_actuator_force,failed_modules
  /// (the number of modules whose controller failed, so that they hold their previous target),
  /// then per joint (MJCF names) target_<joint> (the servo's command), qpos_<joint> and
  /// force_<joint> (the actuator's force), as a moving run's log has them.
  std::vector<std::string> Columns() const;

  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  const Chain& chain() const { return chain_; }
  const Backbone& curve() const { return curve_; }
  const SchemeResult& result() const { return result_; }
  int modules() const { return modules_; }
  int module_joints() const { return nm_; }
  /// The joint targets the servos are heading to now (result.q, or a tip move's).
  const std::vector<double>& final_targets() const { return q_final_; }
  /// The active tip target (after the first tip move), else null.
  const Eigen::Vector3d* tip_target() const { return has_tip_target_ ? &tip_target_ : nullptr; }
  /// The simulated robot (positions as of the last mj_forward).
  const RobotState& state() const { return state_; }
  /// World position of the simulated end of module j (1-based; j = modules: the tip).
  Eigen::Vector3d JunctionPosition(int j) const { return state_.JunctionPosition(j); }
  /// World position and axis of joint i in the simulation.
  Eigen::Vector3d JointAnchor(int i) const { return state_.JointAnchor(i); }
  Eigen::Vector3d JointAxis(int i) const { return state_.JointAxis(i); }
  /// World position of the tip site.
  Eigen::Vector3d TipPosition() const { return state_.TipPosition(); }
  /// Index (0-based) of the last module with a full segment (-1 if none).
  int last_full_module() const { return last_full_; }
  /// Number of link ends measured by the shape metrics.
  int shape_links() const { return links_; }

 private:
  struct Blend {
    double t0 = 0, duration = 1;
    std::vector<double> q0, q1;
  };
  void CheckInputs() const;    // throws for a chain, result or settings that do not fit
  void SetUpMeasures();        // what the log measures against
  void SetKinematicTargets(const std::vector<double>& q);
  // a minimum-jerk blend from q0 at time t to q1, over `duration` or longer where a joint would
  // pass the speed limit
  void StartBlend(double t, std::vector<double> q0, std::vector<double> q1, double duration);
  std::vector<double> Command(double t) const;
  double CommandRate(int i, double t) const;  // joint i's target rate (rad/s)
  std::vector<double> Row() const;
  void StartTipMove(size_t k);
  void TrackTipMove();
  std::vector<Eigen::Vector3d> BodyPoints() const;
  void ApplyFault(size_t k);
  void StartDueEvents();       // the tip moves and faults due now
  void SetCommands();          // this step's servo commands, with any injected fault
  bool StepSoundly(SimLog* log);  // one step; false (the log says why) if the state diverged
  void CloseLog(SimLog* log) const;  // the end state, tip moves, faults and failed modules

  MjModelPtr model_;
  MjDataPtr data_;
  Chain chain_;
  Backbone curve_;
  SchemeResult result_;
  SimSpec sim_;
  Scheme* scheme_;
  int nm_, modules_;
  RobotState state_;
  std::vector<double> q_final_;
  std::vector<Eigen::Vector3d> kin_junction_;  // kinematic solution: end of module j (1..m)
  Eigen::Vector3d goal_point_ = Eigen::Vector3d::Zero();
  bool has_tip_target_ = false;
  Eigen::Vector3d tip_target_ = Eigen::Vector3d::Zero();
  Blend blend_;
  double speed_limit_ = kDefaultSpeedLimit;  // the joints' (rad/s), JointSpeedLimit
  std::vector<TipMoveRecord> tip_moves_;
  std::vector<Eigen::Vector3d> body_start_;  // BodyPoints() when the current tip move started
  std::vector<FaultRecord> faults_;
  std::vector<char> failed_;              // per module: its target is a kept previous one
  int nan_ctrl_module_ = -1;              // 0-based module whose commands are NaN this step
  int nan_state_module_ = -1;             // 0-based module whose velocities are NaN this step
  size_t next_tip_ = 0, next_fault_ = 0;  // the next tip move and fault to start
  int last_full_ = -1, links_ = 0;
  bool ran_ = false;
};

}  // namespace hyperfit
