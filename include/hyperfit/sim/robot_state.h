// The simulated robot as MuJoCo holds it: where its joints, module ends and tip are, and its
// joints' positions, commands and forces, through the MuJoCo ids of the chain found once.
// Simulation and ControlLoop read and drive their robot through it.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/model/pose.h"

namespace hyperfit {

/// How one simulation step came out.
enum class StepHealth {
  kOk,
  kNonFinite,   ///< the time, a qpos or a qvel is not finite
  kBadWarning,  ///< MuJoCo raised a new BADQPOS, BADQVEL or BADQACC warning
};

/// The MuJoCo joint of each chain joint and the position servo driving it (found through
/// actuator_trnid, in any order; a rate motor is not a servo). Throws std::invalid_argument for a joint without an actuator.
void FindServos(const mjModel* m, const Chain& chain, std::vector<int>* joint_id, std::vector<int>* actuator);

/// Puts the chain's root body at X_WB (world) in `m`: the root body itself, or the carriage of
/// its insertion axis so that the root is at X_WB at insertion 0 (the slide then moves the base
/// along the carriage's x).
void PlaceBase(mjModel* m, const Chain& chain, const Pose& X_WB);

/// A copy of `model` for simulating `chain` (which must have been read from it): gravity
/// -9.81 along world z or none, and the chain's root at `base` (PlaceBase). `who` opens the
/// messages: std::runtime_error when the copy fails, std::invalid_argument from PlaceBase.
MjModelPtr SimulationModel(const mjModel* model, const Chain& chain, const Pose& base, bool gravity,
                           const std::string& who);

/// The chain's state in a MuJoCo model and data, which must outlive it (it keeps their
/// addresses only, so that its owner may be moved).
class RobotState {
 public:
  /// No robot yet: assign a constructed one before use.
  RobotState() = default;
  /// `m` must be the model `chain` was read from, tiled by modules of `module_joints` joints.
  /// Throws std::invalid_argument (FindServos) for a joint without an actuator.
  RobotState(const mjModel* m, mjData* d, const Chain& chain, int module_joints);

  /// The model and the data it reads and drives.
  const mjModel* model() const { return m_; }
  const mjData* data() const { return d_; }
  /// The chain's joints and modules.
  int joints() const { return static_cast<int>(joint_id_.size()); }
  int modules() const { return modules_; }

  /// World position and axis of chain joint i.
  Eigen::Vector3d JointAnchor(int i) const;
  Eigen::Vector3d JointAxis(int i) const;
  /// World position of the tip site.
  Eigen::Vector3d TipPosition() const;
  /// World position of the end of module j (1-based; j = modules: the tip).
  Eigen::Vector3d JunctionPosition(int j) const;
  /// World position of the far end of link c (0-based): joint c + 1's anchor, the tip for the
  /// last link.
  Eigen::Vector3d LinkEnd(int c) const;

  /// Chain joint i's position, servo command and actuator force.
  double qpos(int i) const { return d_->qpos[qpos_adr_[i]]; }
  double command(int i) const { return d_->ctrl[actuator_[i]]; }
  double force(int i) const { return d_->actuator_force[actuator_[i]]; }
  /// The generalized force applied at chain joint i (the fed-forward gravity compensation).
  double applied_force(int i) const { return d_->qfrc_applied[dof_adr_[i]]; }
  void set_qpos(int i, double q) { d_->qpos[qpos_adr_[i]] = q; }
  void set_command(int i, double u) { d_->ctrl[actuator_[i]] = u; }
  void set_qvel(int i, double v) { d_->qvel[dof_adr_[i]] = v; }

  /// The chain's insertion axis, when it has one driven by an actuator: its position, servo
  /// command and force (the actuator's and the applied one).
  bool has_insertion() const { return insertion_actuator_ >= 0; }
  double insertion() const { return d_->qpos[insertion_qpos_]; }
  double insertion_command() const { return d_->ctrl[insertion_actuator_]; }
  double insertion_force() const {
    return d_->actuator_force[insertion_actuator_] + d_->qfrc_applied[insertion_dof_];
  }
  void set_insertion(double x) { d_->qpos[insertion_qpos_] = x; }
  void set_insertion_command(double x) { d_->ctrl[insertion_actuator_] = x; }
  /// The target rate (rad/s; the insertion's: units/s) fed forward by the joint's rate motor,
  /// when the model has one (the generated models do; MuJoCo clamps it to the motor's range).
  void set_rate(int i, double v);
  void set_insertion_rate(double v);
  /// The inertial feed-forward of the next steps: the generalized forces M(q) qacc that give the
  /// targets' accelerations `qacc` (chain order; `insertion_acc` the slide's) at the target
  /// configuration `q` (`insertion` the slide's), computed on `scratch` (an mjData of the same
  /// model, overwritten). Step applies them with the gravity compensation.
  void SetInertialFeedForward(mjData* scratch, const std::vector<double>& q, const std::vector<double>& qacc,
                              double insertion, double insertion_acc);

  /// The simulated time rounded to 1 ns, as the logs have it (no accumulated round-off).
  double LogTime() const;
  /// One mj_step, split so that with `gravity_compensation` the bias forces are applied as
  /// generalized forces between its halves; says whether the state stayed sound.
  StepHealth Step(bool gravity_compensation);
  /// MuJoCo's warning counts so far, index = mjtWarning.
  void WarningCounts(int (&count)[mjNWARNING]) const;

 private:
  const mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  int tip_site_ = -1, nm_ = 1, modules_ = 0;
  std::vector<int> joint_id_, actuator_, qpos_adr_, dof_adr_, rate_motor_;  // per chain joint
  int insertion_actuator_ = -1, insertion_qpos_ = -1, insertion_dof_ = -1, insertion_rate_motor_ = -1;
  std::vector<double> feed_forward_;  // per dof: the inertial feed-forward (empty: none)
};

/// How far a robot is from a curve: over its first `links` link ends, the RMS and the
/// largest distance to the curve up to arc length `covered`.
struct CurveDistances {
  double rms = 0, max = 0;
};

/// CurveDistances of the link ends link_end(0 .. links - 1).
CurveDistances DistancesToCurve(const Backbone& curve, double covered, int links,
                                const std::function<Eigen::Vector3d(int)>& link_end);

}  // namespace hyperfit
