// Where the module controllers run. The scheme hands its module tasks to an executor and reads
// the answers back; the executor decides whether a controller runs on a thread of this process
// (LocalExecutor) or in another process (the MPI executor, hyperfit/dist/mpi_executor.h). The
// scheme's pipeline is the same either way: the same task values go in, the same answers come out.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "hyperfit/scheme/module/controller.h"
#include "hyperfit/scheme/task.h"
#include "hyperfit/scheme/thread_pool.h"
#include "hyperfit/scheme/wholebody/call.h"

namespace hyperfit {

/// What a module controller is asked to do with a task.
enum class ModuleCall {
  kSurvey,  // ModuleController::Answer
  kSolve,   // ModuleController::Solve
};

/// One answer: the survey or the solution (by the call), or why there is none (the controller
/// threw, or it did not answer in time).
struct ModuleReply {
  bool ok = false;
  std::string error;
  Survey survey;
  ModuleSolution solution;
};

/// Thrown when a module controller can no longer answer at all (its process is gone): the
/// scheme cannot go on.
struct ModuleControllerLost : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Runs module-controller calls. Implementations are called by the scheme's own thread
/// (worker = -1: a batch, which may run in parallel) and by its pool's jobs (worker = the pool
/// thread: run from that thread; calls from different workers may overlap).
class ModuleExecutor {
 public:
  virtual ~ModuleExecutor() = default;
  /// replies[i] answers tasks[i]. A controller's failure is a reply with ok = false; throws
  /// ModuleControllerLost when a controller is gone.
  virtual std::vector<ModuleReply> Run(ModuleCall call, const std::vector<const ModuleTask*>& tasks, int worker) = 0;
  /// The whole-body method's calls, run in parallel (called by the scheme's own thread):
  /// (*replies)[i] answers calls[i], for the modules of `setup` (handed to each controller once
  /// per setup id). A failure is a reply with ok = false; throws ModuleControllerLost when a
  /// controller is gone.
  virtual void Shoot(const wholebody::ShootingSetup& setup, const std::vector<wholebody::ShootingCall>& calls,
                     std::vector<wholebody::ShootingReply>* replies) = 0;
};

/// The module controllers on the scheme's thread pool, one controller workspace per thread.
class LocalExecutor : public ModuleExecutor {
 public:
  explicit LocalExecutor(ThreadPool* pool) : pool_(pool), controllers_(pool->threads()) {}
  std::vector<ModuleReply> Run(ModuleCall call, const std::vector<const ModuleTask*>& tasks, int worker) override;
  void Shoot(const wholebody::ShootingSetup& setup, const std::vector<wholebody::ShootingCall>& calls,
             std::vector<wholebody::ShootingReply>* replies) override;

 private:
  ThreadPool* pool_;
  std::vector<ModuleController> controllers_;
  std::uint64_t setup_id_ = 0;  // the tasks the shooting workers are for
  std::vector<std::unique_ptr<wholebody::ShootingWorker>> shooting_;  // per module
};

/// One call on `controller`, its exceptions turned into a failed reply (what a worker process
/// runs too).
ModuleReply RunModuleCall(ModuleController& controller, ModuleCall call, const ModuleTask& task);

}  // namespace hyperfit
