// The whole-body shape solver: the module controllers' multiple-shooting models joined by the
// main controller (hyperfit/scheme/wholebody/shooting.h), from a starting point to the robot's
// best shape along the curve with the tip on it.
#pragma once

#include <memory>
#include <vector>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/scheme/params.h"
#include "hyperfit/scheme/segment.h"
#include "hyperfit/scheme/task.h"
#include "hyperfit/scheme/executor.h"
#include "hyperfit/scheme/thread_pool.h"
#include "hyperfit/scheme/wholebody/call.h"
#include "hyperfit/scheme/wholebody/shooting.h"

namespace hyperfit::wholebody {

/// Where a cold solve starts.
enum class Start {
  kModuleFits,  // each module grid-fits its own Eq. 1 segment from Eq. 1's frame (in parallel);
                // the nodes are Eq. 1's frames and the iteration closes the gaps
  kSingleFit,   // one grid fit of the whole chain along the curve (the `single` method's)
  kBest,        // both, each iterated; the lower cost wins
};

/// The solver's settings.
struct WholeBodyParams {
  int module_joints = 8;   // joints per module (the shooting intervals)
  double epsilon = 0.05;   // Eq. 1's threshold: which modules the curve covers
  FitParams fit;           // the starting grid fits
  Start start = Start::kBest;  // the module fits alone land in a wrong basin on 1 of 50 curves
                               // at 45 degrees (RMS 0.30); the single fit on none
  int max_iterations = 100;    // Gauss-Newton rounds of a cold solve
  double tolerance = 1e-13;    // relative merit change that ends the rounds
  double tip_scale = 1e3;      // the tip residual's weight in the rounds (then made exact)
  double tip_tolerance = 1e-9;  // the tip's final distance to its nearest curve point
  int threads = 1;             // module controllers' threads (the caller is one)
};

/// The answer of a solve.
struct WholeBodyResult {
  std::vector<double> q;       // all joints (rad), chain order
  Pose base;                   // X_WB
  std::vector<Pose> junctions;  // module starts 0..moving (world): frame j+1 is where module j
                                // ends and module j + 1 starts, from q (exactly)
  std::vector<ShootingState> states;  // the modules' variables: what a warm tick starts from
  int moving = 0;              // modules that move (the rest held straight)
  int links = 0;               // link ends fitted (the moving joints)
  double shape = 0;            // sum of squared link-end distances to the curve
  std::vector<double> module_shape;  // each moving module's part of it
  double rms = 0;              // sqrt(shape / links)
  double tip_distance = 0;     // the tip to its nearest curve point
  double node_gap = 0;         // largest gap between a node and the module end it joins, before
                               // the nodes were set from q
  int iterations = 0;          // rounds run
  Start start = Start::kModuleFits;  // the starting point the answer came from
  double cost_module_fits = -1, cost_single_fit = -1;  // each start's final shape (kBest; -1: not run)
  Load main;                   // the main controller's CPU
  std::vector<Load> modules;   // each module controller's CPU (fits, models)
  double seconds = 0;          // wall time of the solve
};

/// Runs the multiple-shooting iteration: the main controller here, the module controllers
/// wherever the executor runs them (threads or MPI ranks), each call a plain value
/// (hyperfit/scheme/wholebody/call.h).
class WholeBodySolver {
 public:
  /// Throws std::invalid_argument when the modules do not tile the chain. The module
  /// controllers run on `executor` when given (it must outlive the solver; params.threads is
  /// then not used), else on a pool of params.threads threads of the solver's own.
  WholeBodySolver(Chain chain, WholeBodyParams params, ModuleExecutor* executor = nullptr);
  /// Where the module controllers run from now on (nullptr: the solver's own threads).
  void UseExecutor(ModuleExecutor* executor);
  /// Testing: module `module`'s controller throws on every call from now on (-1: none). A
  /// solve or tick whose module call fails throws ShootingCallFailed.
  void InjectFault(int module);
  const Chain& chain() const { return chain_; }
  const WholeBodyParams& params() const { return params_; }
  /// Eq. 1's segmentation of the last solve's curve (which modules move).
  const Segmentation& segmentation() const { return seg_; }

  /// A cold solve for `curve` (world) with the robot's root body at X_WB, from params().start.
  WholeBodyResult Solve(const Backbone& curve, const Pose& X_WB);
  /// A cold solve from the configuration `q0` (all joints; e.g. another method's answer).
  WholeBodyResult SolveFrom(const Backbone& curve, const Pose& X_WB, const std::vector<double>& q0);
  /// A control tick: `r` (a previous answer for the same robot and base, the curve moved a
  /// little) improved in place by at most `rounds` rounds with the proximal term
  /// proximal/2 |q - q_previous|^2. Reuses r's and the solver's buffers: no allocation once they
  /// have grown.
  void Track(const Backbone& curve, const Pose& X_WB, int rounds, double proximal, WholeBodyResult* r);
  /// A control tick from the configuration `q_previous` alone (all joints; the curve may have
  /// moved and its segmentation changed): at most `rounds` rounds with the proximal term
  /// proximal/2 |q - q_previous|^2, then the tip placed.
  WholeBodyResult TrackFrom(const Backbone& curve, const Pose& X_WB, const std::vector<double>& q_previous, int rounds,
                            double proximal);

 private:
  // the moving modules' tasks for this curve (Eq. 1's segmentation says which move)
  void Setup(const Backbone& curve, const Pose& X_WB);
  // the calls in calls_, run by the executor; their loads charged to their modules. Throws
  // ShootingCallFailed when a module controller gave no answer
  const std::vector<ShootingReply>& Call();
  ShootingCall& NewCall(ShootingKind kind, int module, const ShootingState& state);  // appended to calls_
  // module starts from q: nodes from the forward kinematics, near points walked along
  void StatesFromQ(const Backbone& curve, const std::vector<double>& q, std::vector<ShootingState>* s);
  // the module grid fits from Eq. 1's frames (in parallel)
  void StatesFromModuleFits(const Backbone& curve, std::vector<ShootingState>* s);
  // the single grid fit of the whole chain, relayed from module to module
  std::vector<double> SingleFit(const Backbone& curve);
  // Gauss-Newton rounds with the Riccati step; returns the rounds run
  int Iterate(int rounds, std::vector<ShootingState>* s);
  // every module's model at `s` (in parallel, merged in order), each module first stepping
  // its state from `from` by alpha times the last Riccati step when given; returns the merit
  double LineariseAll(std::vector<ShootingState>* s, std::vector<ModuleModel>* m, double nu,
                      const std::vector<ShootingState>* from = nullptr, double alpha = 0);
  // the backward recursion: each module condenses its joints, from the tip back
  void Backward(const std::vector<ShootingState>& s, double mu);
  // the tip onto its nearest curve point by the last module's joints
  void ExactTip(std::vector<ShootingState>* s);
  // q, junctions, metrics from the states
  void Finish(const std::vector<ShootingState>& s, WholeBodyResult* r);
  // one full iteration and finish from `s`
  WholeBodyResult Run(std::vector<ShootingState> s);
  // a tick's rounds from r's states on the current setup
  void TrackRounds(const Pose& X_WB, int rounds, double proximal, WholeBodyResult* r);

  Chain chain_;
  WholeBodyParams params_;
  ChainData full_data_;  // the whole chain's frames (Finish)
  std::unique_ptr<ThreadPool> own_pool_;  // when the caller gives no executor
  std::unique_ptr<ModuleExecutor> own_executor_;
  ModuleExecutor* executor_ = nullptr;
  int fault_module_ = -1;  // testing: this module's calls fail
  Segmentation seg_;
  Pose X_WB_;
  ShootingSetup setup_;  // the moving modules' tasks and the curve
  std::vector<ShootingCall> calls_;
  std::vector<ShootingReply> replies_;
  std::vector<ModuleModel> models_, trial_models_;
  std::vector<ShootingState> trial_;
  std::vector<Load> loads_;
  Load main_;
  RiccatiStep step_;
};

}  // namespace hyperfit::wholebody
