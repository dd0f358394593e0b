#include "hyperfit/scheme/executor.h"

namespace hyperfit {

ModuleReply RunModuleCall(ModuleController& controller, ModuleCall call, const ModuleTask& task) {
  ModuleReply r;
  try {
    if (call == ModuleCall::kSurvey) {
      r.survey = controller.Answer(task);
    } else {
      r.solution = controller.Solve(task);
    }
    r.ok = true;
  } catch (const std::exception& e) {
    r.ok = false;
    r.error = e.what();
  }
  return r;
}

std::vector<ModuleReply> LocalExecutor::Run(ModuleCall call, const std::vector<const ModuleTask*>& tasks, int worker) {
  std::vector<ModuleReply> replies(tasks.size());
  if (worker >= 0 || tasks.size() <= 1) {
    ModuleController& c = controllers_[worker >= 0 ? worker : 0];
    for (size_t i = 0; i < tasks.size(); ++i) replies[i] = RunModuleCall(c, call, *tasks[i]);
    return replies;
  }
  pool_->Run(static_cast<int>(tasks.size()),
             [&](int w, int i) { replies[i] = RunModuleCall(controllers_[w], call, *tasks[i]); });
  return replies;
}

void LocalExecutor::Shoot(const wholebody::ShootingSetup& setup, const std::vector<wholebody::ShootingCall>& calls,
                          std::vector<wholebody::ShootingReply>* replies) {
  // the workers read the setup's curve at each call: only new tasks need new workers
  if (setup.tasks_id != setup_id_ || shooting_.size() != setup.tasks.size()) {
    shooting_.clear();
    for (size_t j = 0; j < setup.tasks.size(); ++j)
      shooting_.push_back(std::make_unique<wholebody::ShootingWorker>(setup, static_cast<int>(j)));
    setup_id_ = setup.tasks_id;
  }
  replies->resize(calls.size());
  const auto answer = [&](int, int i) {
    const wholebody::ShootingCall& c = calls[i];
    if (c.module < 0 || c.module >= static_cast<int>(shooting_.size())) {
      (*replies)[i].ok = false;
      (*replies)[i].error = "module " + std::to_string(c.module + 1) + " is not part of the solve";
      return;
    }
    (*replies)[i] = shooting_[c.module]->Answer(c);
  };
  if (calls.size() <= 1) {
    for (size_t i = 0; i < calls.size(); ++i) answer(0, static_cast<int>(i));
    return;
  }
  pool_->Run(static_cast<int>(calls.size()), answer);
}

}  // namespace hyperfit
