// The whole robot's best shape by multiple shooting: the modules are the shooting intervals,
// the junction frames the nodes. Each module controller linearises its own interval (its link
// ends' distances to the curve, its end frame against the next node), and on the backward
// Riccati recursion condenses its own joints given its end node's value (6 x 6), which the main
// controller carries from module to module; the main controller's forward pass over the
// junctions then closes the gaps.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/model/pose.h"

namespace hyperfit::wholebody {

/// Variables of one module's condensed model: the right-perturbation of its start node (6),
/// then its joints.
constexpr int kMaxModuleVars = 6 + kMaxModuleJoints;
using NodeVector = Eigen::Matrix<double, 6, 1>;
using NodeMatrix = Eigen::Matrix<double, 6, 6>;
using CondensedMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxModuleVars, kMaxModuleVars>;
using CondensedVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxModuleVars, 1>;

/// A node (junction frame) perturbed on the right, SO(3) x R^3: X (+) xi = (R Exp(w), p + R v)
/// for xi = (v, w) in X's own axes.
Pose Retract(const Pose& X, const NodeVector& xi);
/// The perturbation taking X to Y: Retract(X, Difference(X, Y)) = Y (rotation angles below pi).
NodeVector Difference(const Pose& X, const Pose& Y);

/// What a module controller is given once per solve: its chain and its place in the robot.
struct ShootingTask {
  int index = 0;     // module number
  Chain chain;       // its joints, based at its start node
  int active = 0;    // joints it moves (a partial module: those its stretch covers; the rest 0)
  bool last = false;  // the last moving module: it carries the tip constraint, has no end node
  double tip_scale = 1e3;  // the tip residual's weight (its square multiplies the tip's cost)
};

/// A module's variables and where its link ends' nearest points were (segments of the curve).
struct ShootingState {
  Pose start;       // its start node X_{j-1} (world; the first module's: the robot base, fixed)
  Pose end;         // its end node X_j (unused by the last module)
  ModuleVector q;   // its joints
  ModuleVector q_prev;   // the proximal term's centre (warm ticks)
  double proximal = 0;   // the proximal weight w: + w/2 |q - q_prev|^2 (0: none)
  int near[kMaxModuleJoints] = {};  // per link end: the curve segment nearest it
};

/// One module's condensed Gauss-Newton model at its state: what it sends the main controller.
/// Variables z = (xi, dq): xi perturbs the start node, dq the joints. Its cost is
/// 1/2 |r + [A B] z|^2 ~ cost + b'z + 1/2 z'Hz; its end frame moves to E (+) (F xi + G dq), and
/// the next node must follow: xi_next = gap + F xi + G dq (the linearised junction).
struct ModuleModel {
  double cost = 0;          // 1/2 the squared residuals (with the tip's weight and the proximal term)
  double shape = 0;         // the squared link-end distances alone
  CondensedMatrix H;        // [A B]'[A B] (+ the proximal weight on the joints)
  CondensedVector b;        // [A B]' r
  NodeMatrix F = NodeMatrix::Zero();
  ModuleJacobian G;
  NodeVector gap = NodeVector::Zero();  // Difference(end node, module end)
  double tip_distance = 0;  // last module: its tip to the tip's nearest curve point
};

/// A module controller: its task and workspace (one per module, so that answers do not depend
/// on which thread runs it).
class ShootingModule {
 public:
  explicit ShootingModule(ShootingTask task);
  const ShootingTask& task() const { return task_; }
  /// Finds the link ends' nearest segments from scratch, walking forward from curve point
  /// `from` (each link end searched within reach of the one before it).
  void InitNear(const Backbone& curve, int from, ShootingState* s);
  /// The condensed model at `s` (its near segments updated by walking from the previous ones).
  void Linearise(const Backbone& curve, ShootingState* s, ModuleModel* m);
  /// Cost and gap only (a line search's trial), near segments updated.
  void Evaluate(const Backbone& curve, ShootingState* s, ModuleModel* m);
  /// Moves the tip (the last link end) onto its nearest curve point, within `tolerance`, by
  /// least-change steps of the joints (those at a limit held); the last module's final step.
  void PlaceTip(const Backbone& curve, double tolerance, ShootingState* s);

 private:
  void Residuals(const Backbone& curve, ShootingState* s, ModuleModel* m, bool jacobians);
  ShootingTask task_;
  ChainData data_;
  Eigen::MatrixXd J_;  // 6 x joints, the end frame's geometric Jacobian
  Eigen::MatrixXd Jp_;  // 3 x joints, a link end's
};

/// A node's value, 1/2 dx'Vxx dx + vx'dx for a step dx of the node: what the main controller
/// carries back from one module controller to the one before it.
struct NodeValue {
  NodeMatrix Vxx = NodeMatrix::Zero();
  NodeVector vx = NodeVector::Zero();
};

/// A module controller's part of the backward recursion: its joints' step as a function of its
/// start node's, dq = k + K dx, and the value of its start node.
struct ModuleStep {
  using Gain = Eigen::Matrix<double, Eigen::Dynamic, 6, 0, kMaxModuleJoints, 6>;
  Gain K;
  ModuleVector k;
  NodeValue start;
  double predicted = 0;  // its part of the model's predicted cost change
};

/// Module j's backward step from its model `m` at its state `s` and the value of its end node
/// (`end`; none for the last module), with Levenberg-Marquardt damping `mu` on its joints.
/// Joints at a bound whose step would push them out are frozen (an active set). A module
/// controller's work: it needs nothing but its own task, model and state.
void Condense(const ShootingTask& task, const ModuleModel& m, const ShootingState& s, const NodeValue* end, double mu,
              ModuleStep* out);

/// The main controller's step from the modules' backward steps: the forward pass of the
/// linearised junctions from the fixed base.
struct RiccatiStep {
  std::vector<ModuleStep> modules;  // per module, from Condense
  std::vector<ModuleVector> dq;     // per module
  std::vector<NodeVector> dx;       // per module: its start node's step (dx[0] = 0: the base)
  std::vector<NodeVector> lambda;   // per module: the start node's multiplier estimate
  double predicted = 0;             // the model's predicted cost change
};
/// The forward pass over `step->modules` (already condensed): each node's step, each module's.
void Forward(const std::vector<ModuleModel>& models, RiccatiStep* step);

}  // namespace hyperfit::wholebody
