// Weighted least-norm position control of one module (Eqs. 4-8 of the paper).
#pragma once

#include "hyperfit/model/chain.h"
#include "hyperfit/scheme/params.h"
#include "hyperfit/scheme/task.h"

namespace hyperfit {

/// Which end constraints a WLN solve enforces.
enum class TaskMode {
  kPose,          // position and full orientation (the module's six constraints)
  kPosition,      // position only (end-effector positioning)
  kPositionAxis,  // position and the direction of the end frame's x axis (approach)
};

/// Result of one WLN solve.
struct WlnResult {
  SolveStatus status = SolveStatus::kNotRun;
  int iterations = 0;
  double pos_error = 0;  // |p_target - p_end|
  double rot_error = 0;  // orientation (or approach-axis) error angle (rad)
  bool singular = false; // a damped step stood in for a singular one at least once
  long evaluations = 0;  // link-end positions evaluated (forward kinematics of every link)
};

/// Solver with a preallocated workspace for chains of up to kMaxModuleJoints joints.
///
/// Step (Eq. 5): dq = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1 dX, with W from Eq. 7 and the
/// H of Eq. 8 measured from `q_fit`. bounded (default): lambda follows Levenberg-Marquardt
/// (a step is taken only if it lowers the error), joints that would cross a limit are put on
/// it and dropped from the step (active set), and a stalled solve reports kUnreachable at its
/// best residual, after a position-first pass. Not bounded: the paper's step (lambda = 0,
/// pseudo-inverse if singular) followed by clamping to the limits.
class WlnSolver {
 public:
  explicit WlnSolver(const Chain& chain) : data_(chain) {}
  /// Drives q (in/out, chain.joints(), rad) towards `target` (chain base frame).
  WlnResult Solve(const Chain& chain, const Pose& target, const WlnParams& params, const double* q_fit, double* q,
                  TaskMode mode = TaskMode::kPose);

 private:
  using TaskJacobian = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, kMaxModuleJoints>;
  using TaskVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
  // error and Jacobian rows of the task at q (orientation rows scaled by rot_weight)
  void Evaluate(const Chain& chain, const Pose& target, TaskMode mode, double rot_weight, const double* q,
                bool jacobian);
  // the task Jacobian rows at the configuration of the last Evaluate
  void Jacobian(const Chain& chain, const Pose& target, TaskMode mode, double rot_weight);
  WlnResult Bounded(const Chain& chain, const Pose& target, const WlnParams& params, const double* q_fit, double* q,
                    TaskMode mode, double rot_weight);
  WlnResult Literal(const Chain& chain, const Pose& target, const WlnParams& params, const double* q_fit, double* q,
                    TaskMode mode);
  void Weights(const Chain& chain, const WlnParams& params, const double* q_fit, const double* q);
  // the bounded step dq_ from q (damping lambda2): joints that would cross a limit go onto it
  // and leave the step; false when the damped system gave no finite step
  bool ActiveSetStep(const Chain& chain, const double* q, double lambda2);
  // q + dq_ kept only if it lowers the error f (Levenberg-Marquardt: the damping and the stall
  // count follow)
  void Accept(const Chain& chain, const Pose& target, TaskMode mode, double rot_weight, double* q, double* f,
              double* lambda2, int* stall);

  ChainData data_;
  ModuleJacobian J6_;
  TaskJacobian J_;
  TaskVector e_;
  double pos_err_ = 0, rot_err_ = 0;
  ModuleVector winv_, dh_prev_, dq_, qc_;
  long evaluations_ = 0;
};

}  // namespace hyperfit
