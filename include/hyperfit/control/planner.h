// The planner thread beside a control loop: cold solves of the scheme on a snapshot of the
// curve, handed to the loop through a short lock (cf. mujoco_mpc's agent and planner threads,
// ros2_control's realtime_tools::AsyncFunctionHandler).
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/model/pose.h"
#include "hyperfit/scheme/scheme.h"

namespace hyperfit {

/// A planner's answer: the cold solve of the curve it was asked about.
struct Plan {
  long asked_tick = -1;  // the control tick that asked for it
  SchemeResult result;   // Scheme::Solve of the snapshot, the base held
  double seconds = 0;    // its compute time (wall)
};

/// A planner's solve: the cold solve of `curve` with the base at X_WB by `scheme` (the
/// planner's own), `previous` what a failed module keeps. The default is Scheme::Solve; a test
/// or a user may put another here (e.g. one that is slow on purpose).
using PlanSolve = std::function<SchemeResult(Scheme& scheme, const Backbone& curve, const Pose& X_WB,
                                             const std::vector<double>* previous)>;

/// Runs Scheme::Solve on its own thread with a scheme of its own (its own threads; the
/// answers do not depend on the thread count). One request at a time: Ask while busy() is
/// refused. The loop takes the answer without blocking (TryTake) or, in a simulation that
/// must not depend on the machine's speed, waits for it (Take).
class Planner {
 public:
  /// `params.threads` is the planner scheme's thread count. Throws std::invalid_argument if
  /// the params do not check.
  Planner(Chain chain, SchemeParams params, PlanSolve solve = {});
  ~Planner();
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  /// Asks for a cold solve of `curve` with the base at X_WB; `previous` (all joints) is what a
  /// failed module controller keeps. Returns false (and asks nothing) while a request is open.
  bool Ask(long tick, Backbone curve, const Pose& X_WB, std::vector<double> previous);
  /// A request is open: asked and not yet taken.
  bool busy() const;
  /// The answer if it is ready, else nothing (never blocks on the solve).
  std::optional<Plan> TryTake();
  /// The answer, waiting for it (nothing if no request is open). A solve that threw
  /// (e.g. ModuleControllerLost) rethrows here.
  std::optional<Plan> Take();

 private:
  void Serve();
  std::optional<Plan> TakeLocked();

  Scheme scheme_;
  PlanSolve solve_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false, open_ = false, asked_ = false, done_ = false;
  long tick_ = -1;
  Backbone curve_;
  Pose base_;
  std::vector<double> previous_;
  Plan plan_;
  std::exception_ptr error_;
  std::thread thread_;  // last: started once the rest is built
};

}  // namespace hyperfit
