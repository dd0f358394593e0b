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

}  // namespace hyperfit
