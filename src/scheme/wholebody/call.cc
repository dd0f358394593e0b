#include "hyperfit/scheme/wholebody/call.h"

#include <algorithm>
#include <stdexcept>

namespace hyperfit::wholebody {

ShootingWorker::ShootingWorker(const ShootingSetup& setup, int module)
    : setup_(&setup), module_(setup.tasks.at(static_cast<size_t>(module))) {}

ShootingReply ShootingWorker::Answer(const ShootingCall& call) {
  ShootingReply r;
  const double t0 = ThreadCpuSeconds();
  try {
    if (call.module != module_.task().index) throw std::invalid_argument("a call for another module");
    if (call.inject_fault) throw std::runtime_error("injected fault");
    r.state = call.state;
    Step(call, &r);
    r.ok = true;
  } catch (const std::exception& e) {
    r.ok = false;
    r.error = e.what();
  }
  r.load.cpu_seconds = ThreadCpuSeconds() - t0;
  return r;
}

void ShootingWorker::Step(const ShootingCall& call, ShootingReply* r) {
  const Backbone& curve = setup_->curve;
  const ShootingTask& task = module_.task();
  ShootingState& s = r->state;
  switch (call.kind) {
    case ShootingKind::kFit: {
      s.q.setZero(task.chain.joints());
      const int joints = call.fit_joints < 0 ? task.active : call.fit_joints;
      const FitStats fs = fitter_.Fit(task.chain, curve, call.first, call.last, s.start, call.fit, s.q.data(), joints);
      module_.InitNear(curve, call.first, &s);
      r->fit_end = fs.end;
      r->fit_next = fs.next;
      r->load.evaluations = fs.evaluations;
      return;
    }
    case ShootingKind::kNear:
      module_.InitNear(curve, call.first, &s);
      return;
    case ShootingKind::kLinearise:
      if (call.alpha != 0) {
        // a module's start node is its predecessor's end node, bit for bit: each module steps
        // both of its own the same way, and the nodes still agree
        for (int i = 0; i < task.active; ++i)
          s.q(i) = std::clamp(s.q(i) + call.alpha * call.dq(i), task.chain.lower(i), task.chain.upper(i));
        if (task.index > 0) s.start = Retract(s.start, call.alpha * call.dx_start);
        if (!task.last) s.end = Retract(s.end, call.alpha * call.dx_end);
      }
      module_.Linearise(curve, &s, &r->model);
      r->load.evaluations = 1;
      return;
    case ShootingKind::kEvaluate:
      module_.Evaluate(curve, &s, &r->model);
      return;
    case ShootingKind::kCondense:
      Condense(task, call.model, s, call.has_end ? &call.end : nullptr, call.mu, &r->step);
      return;
    case ShootingKind::kPlaceTip:
      module_.PlaceTip(curve, call.tolerance, &s);
      return;
  }
  throw std::invalid_argument("an unknown call");
}

}  // namespace hyperfit::wholebody
