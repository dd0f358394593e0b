// The Scheme object: its threads and executor, the module controllers' settings and calls,
// the reports of a result, and the tip move. The solve is in solve.cc, the control tick in
// track.cc.
#include "hyperfit/scheme/scheme.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "hyperfit/scheme/wholebody/solver.h"

namespace hyperfit {
namespace {

// the module controllers' threads: `threads`, or every core when 0
int Threads(int threads) {
  if (threads > 0) return threads;
  const unsigned h = std::thread::hardware_concurrency();
  return h ? static_cast<int>(h) : 1;
}

// the whole-body solver's settings from the scheme's: the same modules, Eq. 1 and grid fit
wholebody::WholeBodyParams WholeBodyParamsOf(const SchemeParams& p) {
  wholebody::WholeBodyParams w;
  w.module_joints = p.module_joints;
  w.epsilon = p.epsilon;
  w.fit = p.fit;
  return w;
}

}  // namespace

Scheme::Scheme(Chain chain, SchemeParams params)
    : chain_(std::move(chain)), params_(params), pipeline_(PipelineOf(params.method)) {
  params_.Check();
  const int threads = Threads(params_.threads);
  pool_ = std::make_unique<ThreadPool>(threads);
  executor_ = std::make_shared<LocalExecutor>(pool_.get());
  if (pipeline_.wholebody)
    wholebody_ = std::make_unique<wholebody::WholeBodySolver>(chain_, WholeBodyParamsOf(params_), executor_.get());
}

Scheme::~Scheme() = default;

void Scheme::UseExecutor(std::shared_ptr<ModuleExecutor> executor) {
  executor_ = executor ? std::move(executor) : std::make_shared<LocalExecutor>(pool_.get());
  if (wholebody_) wholebody_->UseExecutor(executor_.get());
}

ModuleSettings Scheme::Settings(SolveMode mode) const {
  ModuleSettings s;
  s.fit = params_.fit;
  s.wln = params_.wln;
  s.wln.bounded = pipeline_.bounded;
  s.refine = params_.refine;
  s.fit_stage = pipeline_.fit;
  s.wln_stage = pipeline_.wln;
  s.refine_stage = pipeline_.refine;
  s.free_end_roll = mode.free_roll;
  return s;
}

double ModuleShapeRms(const SchemeResult& r) {
  double cost = 0;
  int points = 0;
  for (const ModuleReport& m : r.modules) {
    if (m.kind == ModuleKind::kUncontrolled) continue;
    cost += m.solution.shape_cost;
    points += static_cast<int>(m.solution.q.size()) - (m.kind == ModuleKind::kFull ? 1 : 0);  // a met end is exact
  }
  return points > 0 ? std::sqrt(cost / points) : 0.0;
}

void Scheme::ReportJunctions(const Backbone& curve, SchemeResult* r) const {
  const Segmentation& seg = r->segmentation;
  // the junctions' shifts and rolls from Eq. 1's
  for (int j = 1; j < seg.full; ++j)
    r->choice.shifts.push_back(curve.arc(r->junctions[j].index) - curve.arc(seg.end_index[j - 1]));
  if (seg.full > 0)
    r->choice.tip_shift = curve.arc(r->junctions[seg.full].index) - curve.arc(seg.end_index[seg.full - 1]);
  for (int j = 0; j <= seg.full; ++j) {
    const double roll = RollOf(curve, seg, j, r->junctions[j]) / kDeg;
    r->choice.rolls_deg.push_back(roll > 360 - 1e-7 ? 0.0 : roll);
  }
  r->all_met = MeasureJunctions(chain_, r->base, r->q, curve, r->junctions, r->free_roll, &r->modules, &r->tip_error,
                                &r->tip_angle_error);
}

void Scheme::Measure(const Backbone& curve, SchemeResult* r, bool frechet) const {
  const Segmentation& seg = r->segmentation;
  const int controlled = seg.controlled();
  const int links = std::min(chain_.joints(), controlled * params_.module_joints);
  r->shape = MeasureShape(chain_, r->base, r->q.data(), curve, seg.covered_length, links, frechet);
}

std::vector<ModuleTask> Scheme::Tasks(const Backbone& curve, const Segmentation& seg, const Layers& layers,
                                      int inject_fault_module, SolveMode mode) const {
  const ModuleSettings settings = Settings(mode);
  std::vector<ModuleTask> tasks;
  for (int j = 0; j < static_cast<int>(seg.kinds.size()); ++j) {
    tasks.push_back(MakeTask(chain_, curve, seg, layers, j, params_.module_joints, settings));
    tasks.back().inject_fault = j == inject_fault_module;
  }
  return tasks;
}

std::vector<Survey> Scheme::SurveyAll(const std::vector<ModuleTask>& tasks, SchemeResult* r,
                                      const std::vector<char>& skip) {
  std::vector<Survey> surveys(tasks.size());
  std::vector<const ModuleTask*> asked;
  std::vector<size_t> at;
  for (size_t j = 0; j < tasks.size(); ++j)
    if (tasks[j].kind != ModuleKind::kUncontrolled && !skip[j]) {
      asked.push_back(&tasks[j]);
      at.push_back(j);
    }
  std::vector<ModuleReply> replies = executor_->Run(ModuleCall::kSurvey, asked, -1);
  for (size_t i = 0; i < at.size(); ++i) {
    if (replies[i].ok) {
      surveys[at[i]] = std::move(replies[i].survey);
    } else {
      surveys[at[i]].index = static_cast<int>(at[i]);  // a failed controller reaches nothing
    }
  }
  for (size_t j = 0; j < surveys.size(); ++j) {
    r->load.modules[j] += surveys[j].load;
    r->choice.tests += surveys[j].tests;
  }
  return surveys;
}

ModuleSolution Scheme::SolveOne(int worker, const ModuleTask& t, const std::vector<double>* previous) const {
  ModuleReply reply = std::move(executor_->Run(ModuleCall::kSolve, {&t}, worker)[0]);
  return reply.ok ? std::move(reply.solution) : Failed(t, reply.error, previous);
}

ModuleSolution Scheme::Failed(const ModuleTask& t, const std::string& why, const std::vector<double>* previous) const {
  // a failed controller: keep the module's previous target and say so
  ModuleSolution s;
  s.index = t.index;
  s.status = SolveStatus::kFailed;
  s.message = why;
  const int n = t.chain.joints();
  const int first = t.index * params_.module_joints;
  s.q.setZero(n);
  if (previous && static_cast<int>(previous->size()) == chain_.joints())
    for (int i = 0; i < n; ++i) s.q(i) = (*previous)[first + i];
  s.q_fit = s.q;
  return s;
}

std::vector<ModuleSolution> Scheme::SolveAll(const std::vector<ModuleTask>& tasks, const std::vector<double>* previous) {
  std::vector<ModuleSolution> sols(tasks.size());
  std::vector<const ModuleTask*> asked;
  for (const ModuleTask& t : tasks) asked.push_back(&t);
  std::vector<ModuleReply> replies = executor_->Run(ModuleCall::kSolve, asked, -1);
  for (size_t j = 0; j < tasks.size(); ++j)
    sols[j] = replies[j].ok ? std::move(replies[j].solution) : Failed(tasks[j], replies[j].error, previous);
  return sols;
}

TipMoveResult Scheme::MoveTip(const std::vector<double>& q, const Pose& X_WB, const Eigen::Vector3d& tip_W,
                              const Eigen::Vector3d* approach_W) {
  const int n = chain_.joints();
  if (static_cast<int>(q.size()) != n) throw std::invalid_argument("MoveTip: q has the wrong size");
  const int nm = params_.module_joints;
  const int first = n - nm;
  const Chain module = chain_.Sub(first, nm);
  ChainData data(chain_);
  ForwardKinematics(chain_, X_WB, q.data(), &data);
  const Pose base = data.frames[first];
  const std::vector<Pose> before = data.frames;
  Pose target;
  target.p = base.Inverse() * tip_W;
  if (approach_W) target.R = MinimalRotation(Eigen::Vector3d::UnitX(), base.R.transpose() * approach_W->normalized());
  TipMoveResult out;
  out.q = q;
  ModuleVector qm(nm), qfit(nm);
  for (int i = 0; i < nm; ++i) qm(i) = qfit(i) = q[first + i];
  WlnSolver wln(module);
  out.wln = wln.Solve(module, target, params_.wln, qfit.data(), qm.data(),
                      approach_W ? TaskMode::kPositionAxis : TaskMode::kPosition);
  for (int i = 0; i < nm; ++i) out.q[first + i] = qm(i);
  ForwardKinematics(chain_, X_WB, out.q.data(), &data);
  out.tip_error = (data.frames[n].p - tip_W).norm();
  double change = 0;
  for (int i = 0; i < n; ++i) change += (out.q[i] - q[i]) * (out.q[i] - q[i]);
  out.config_change = std::sqrt(change);
  for (int c = 0; c <= first; ++c)
    out.max_body_motion = std::max(out.max_body_motion, (data.frames[c].p - before[c].p).norm());
  return out;
}

}  // namespace hyperfit
