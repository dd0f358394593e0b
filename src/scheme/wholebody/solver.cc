#include "hyperfit/scheme/wholebody/solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "hyperfit/scheme/module/fit.h"

namespace hyperfit::wholebody {
namespace {

constexpr double kMuStart = 1e-8;   // LM damping of the first round (a Gauss-Newton step)
constexpr double kMuMin = 1e-12;    // ... never below (the joints' Hessian may be singular)
constexpr double kMuMax = 1e6;      // ... above it the rounds stall: stop
constexpr double kMinAlpha = 1.0 / 64;  // shortest line-search step tried before damping more
constexpr double kArmijo = 1e-4;        // fraction of the predicted decrease a step must give

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// the sum of the gaps' norms: the merit's constraint term
double GapNorm(const std::vector<ModuleModel>& m) {
  double g = 0;
  for (const ModuleModel& x : m) g += x.gap.norm();
  return g;
}

}  // namespace

WholeBodySolver::WholeBodySolver(Chain chain, WholeBodyParams params, ThreadPool* pool)
    : chain_(std::move(chain)), params_(params), full_data_(chain_),
      own_pool_(pool ? nullptr : std::make_unique<ThreadPool>(std::max(1, params.threads))),
      pool_(pool ? pool : own_pool_.get()) {
  const int nm = params_.module_joints;
  if (nm < 1 || nm > kMaxModuleJoints || chain_.joints() % nm != 0)
    throw std::invalid_argument("modules of " + std::to_string(nm) + " joints do not tile a chain of " +
                                std::to_string(chain_.joints()) + " joints");
}

void WholeBodySolver::Setup(const Backbone& curve, const Pose& X_WB) {
  SchemeParams sp;
  sp.module_joints = params_.module_joints;
  sp.epsilon = params_.epsilon;
  seg_ = Segment(chain_, curve, X_WB, sp);
  X_WB_ = X_WB;
  const int nm = params_.module_joints;
  tasks_.clear();
  modules_.clear();
  for (int j = 0; j < seg_.controlled(); ++j) {
    ShootingTask t;
    t.index = j;
    t.chain = chain_.Sub(j * nm, nm);
    t.active = nm;
    if (seg_.kinds[j] == ModuleKind::kPartial) {
      const int first = j == 0 ? 0 : seg_.end_index[j - 1];
      t.active = t.chain.JointsCovering(curve.length() - curve.arc(first));
    }
    if (t.active == 0) break;
    t.tip_scale = params_.tip_scale;
    tasks_.push_back(std::move(t));
  }
  if (!tasks_.empty()) tasks_.back().last = true;
  for (const ShootingTask& t : tasks_) modules_.emplace_back(t);
  const size_t M = tasks_.size();
  models_.resize(M);
  trial_models_.resize(M);
  trial_.resize(M);
  loads_.assign(M, Load{});
  main_ = Load{};
}

void WholeBodySolver::StatesFromQ(const Backbone& curve, const std::vector<double>& q, std::vector<ShootingState>* s) {
  ChainData data(chain_);
  ForwardKinematics(chain_, X_WB_, q.data(), &data);
  const int nm = params_.module_joints;
  s->resize(tasks_.size());
  int from = 0;
  for (size_t j = 0; j < tasks_.size(); ++j) {
    ShootingState& st = (*s)[j];
    st.start = data.frames[j * nm];
    st.end = data.frames[(j + 1) * nm];
    st.q = Eigen::Map<const Eigen::VectorXd>(q.data() + j * nm, nm);
    st.q.tail(nm - tasks_[j].active).setZero();
    modules_[j].InitNear(curve, from, &st);
    from = st.near[tasks_[j].active - 1];
  }
}

void WholeBodySolver::StatesFromModuleFits(const Backbone& curve, std::vector<ShootingState>* s) {
  const int M = static_cast<int>(tasks_.size());
  s->resize(M);
  std::vector<GridFitter> fitters(pool_->threads());
  pool_->Run(M, [&](int worker, int j) {
    const double t0 = ThreadCpuSeconds();
    ShootingState& st = (*s)[j];
    const ShootingTask& t = tasks_[j];
    const int first = j == 0 ? 0 : seg_.end_index[j - 1];
    const int last = seg_.kinds[j] == ModuleKind::kFull ? seg_.end_index[j] : curve.size() - 1;
    st.start = seg_.frames[j];
    st.end = seg_.frames[j + 1];
    st.q.setZero(t.chain.joints());
    const FitStats fs = fitters[worker < 0 ? 0 : worker].Fit(t.chain, curve, first, last, st.start, params_.fit,
                                                             st.q.data(), t.active);
    modules_[j].InitNear(curve, first, &st);
    loads_[j].cpu_seconds += ThreadCpuSeconds() - t0;
    loads_[j].evaluations += fs.evaluations;
  });
}

std::vector<double> WholeBodySolver::SingleFit(const Backbone& curve) {
  const double t0 = ThreadCpuSeconds();
  const int n = chain_.joints();
  const int last = std::min(curve.size() - 1, curve.IndexAtArc(chain_.length()) + 1);
  const int fitted = chain_.JointsCovering(curve.arc(last));
  std::vector<double> q(n, 0.0);
  GridFitter fitter;
  const FitStats fs = fitter.Fit(chain_, curve, 0, last, seg_.frames[0], params_.fit, q.data(), fitted);
  // one controller's work: the first module's
  loads_[0].cpu_seconds += ThreadCpuSeconds() - t0;
  loads_[0].evaluations += fs.evaluations;
  return q;
}

double WholeBodySolver::LineariseAll(const Backbone& curve, std::vector<ShootingState>* s,
                                     std::vector<ModuleModel>* m, double nu, const std::vector<ShootingState>* from,
                                     double alpha) {
  pool_->Run(static_cast<int>(modules_.size()), [&](int, int j) {
    const double t0 = ThreadCpuSeconds();
    if (from) Stepped(*from, alpha, j, &(*s)[j]);
    modules_[j].Linearise(curve, &(*s)[j], &(*m)[j]);
    loads_[j].cpu_seconds += ThreadCpuSeconds() - t0;
    ++loads_[j].evaluations;
  });
  double cost = 0;
  for (const ModuleModel& x : *m) cost += x.cost;  // merged in module order
  return cost + nu * GapNorm(*m);
}

void WholeBodySolver::Stepped(const std::vector<ShootingState>& s, double alpha, int j, ShootingState* x) const {
  // a module's start node is its predecessor's end node, bit for bit: each module steps both
  // of its own and the trial's nodes still agree
  const int M = static_cast<int>(s.size());
  *x = s[j];
  const ShootingTask& task = tasks_[j];
  for (int i = 0; i < task.active; ++i)
    x->q(i) = std::clamp(s[j].q(i) + alpha * step_.dq[j](i), task.chain.lower(i), task.chain.upper(i));
  if (j > 0) x->start = Retract(s[j].start, alpha * step_.dx[j]);
  if (j + 1 < M) x->end = Retract(s[j].end, alpha * step_.dx[j + 1]);
}

int WholeBodySolver::Iterate(const Backbone& curve, int rounds, std::vector<ShootingState>* s) {
  if (modules_.empty()) return 0;
  trial_.resize(s->size());
  double nu = 1.0;  // the gaps' weight in the merit: above every multiplier's size
  double merit = LineariseAll(curve, s, &models_, nu);
  double mu = kMuStart;
  int it = 0;
  for (; it < rounds; ++it) {
    const double c0 = ThreadCpuSeconds();
    Riccati(models_, *s, tasks_, mu, &step_);
    double lam = 0;
    for (const NodeVector& l : step_.lambda) lam = std::max(lam, l.norm());
    const double gaps = GapNorm(models_);
    if (2 * lam > nu) {
      merit += (2 * lam - nu) * gaps;
      nu = 2 * lam;
    }
    // predicted merit change: the cost model's, and the gaps closed
    const double predicted = step_.predicted - nu * gaps;
    main_.cpu_seconds += ThreadCpuSeconds() - c0;
    bool accepted = false;
    double alpha = 1;
    for (; alpha >= kMinAlpha && !accepted; alpha *= 0.5) {
      const double m = LineariseAll(curve, &trial_, &trial_models_, nu, s, alpha);
      if (!(m <= merit + kArmijo * alpha * std::min(predicted, 0.0))) continue;
      accepted = true;
      const double change = merit - m;
      merit = m;
      s->swap(trial_);
      models_.swap(trial_models_);
      if (change <= params_.tolerance * (1 + merit)) return it + 1;
    }
    if (!accepted) {
      mu *= 100;
      if (mu > kMuMax) break;
      continue;
    }
    alpha *= 2;  // the step taken
    mu = alpha == 1 ? std::max(kMuMin, mu / 10) : mu;
  }
  return it;
}

void WholeBodySolver::ExactTip(const Backbone& curve, std::vector<ShootingState>* s) {
  if (modules_.empty()) return;
  // the last module starts where the modules before it reach (the nodes may still hold a gap
  // after a bounded number of rounds), so that the tip is exact on the robot as assembled
  const int nm = params_.module_joints, last = static_cast<int>(s->size()) - 1;
  if (last > 0) {
    std::vector<double> q(chain_.joints(), 0.0);
    for (int j = 0; j < last; ++j)
      for (int i = 0; i < tasks_[j].active; ++i) q[j * nm + i] = (*s)[j].q(i);
    ForwardKinematics(chain_, X_WB_, q.data(), &full_data_);
    s->back().start = full_data_.frames[last * nm];
  }
  // the last module controller's own work
  const double t0 = ThreadCpuSeconds();
  modules_.back().PlaceTip(curve, params_.tip_tolerance, &s->back());
  loads_.back().cpu_seconds += ThreadCpuSeconds() - t0;
}

void WholeBodySolver::Finish(const Backbone& curve, const std::vector<ShootingState>& s, WholeBodyResult* r) {
  const int n = chain_.joints(), nm = params_.module_joints;
  r->q.assign(n, 0.0);
  r->base = X_WB_;
  r->moving = static_cast<int>(s.size());
  r->links = 0;
  for (size_t j = 0; j < s.size(); ++j) {
    for (int i = 0; i < tasks_[j].active; ++i) r->q[j * nm + i] = s[j].q(i);
    r->links += tasks_[j].active;
  }
  ChainData& data = full_data_;
  ForwardKinematics(chain_, X_WB_, r->q.data(), &data);
  r->junctions.clear();
  r->node_gap = 0;
  for (int j = 0; j <= r->moving; ++j) {
    r->junctions.push_back(data.frames[j * nm]);
    if (j > 0 && j < r->moving) {
      const NodeVector g = Difference(s[j].start, data.frames[j * nm]);
      r->node_gap = std::max(r->node_gap, g.norm());
    }
  }
  // the nodes set from q: the next tick starts gap-free
  r->states = s;
  for (int j = 0; j < r->moving; ++j) {
    r->states[j].start = data.frames[j * nm];
    r->states[j].end = data.frames[(j + 1) * nm];
  }
  r->shape = 0;
  r->tip_distance = 0;
  r->module_shape.assign(r->moving, 0.0);
  for (int j = 0; j < r->moving; ++j) {
    ModuleModel m;
    modules_[j].Evaluate(curve, &r->states[j], &m);
    r->module_shape[j] = m.shape;
    r->shape += m.shape;
    if (tasks_[j].last) r->tip_distance = m.tip_distance;
  }
  r->rms = r->links > 0 ? std::sqrt(r->shape / r->links) : 0;
  r->main = main_;
  r->modules = loads_;
}

WholeBodyResult WholeBodySolver::Run(const Backbone& curve, std::vector<ShootingState> s) {
  WholeBodyResult r;
  r.iterations = Iterate(curve, params_.max_iterations, &s);
  ExactTip(curve, &s);
  Finish(curve, s, &r);
  return r;
}

WholeBodyResult WholeBodySolver::Solve(const Backbone& curve, const Pose& X_WB) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = ThreadCpuSeconds();
  Setup(curve, X_WB);
  main_.cpu_seconds += ThreadCpuSeconds() - c0;
  std::vector<ShootingState> s;
  WholeBodyResult best;
  best.shape = std::numeric_limits<double>::infinity();
  double fits = -1, single = -1;
  if (params_.start != Start::kSingleFit) {
    StatesFromModuleFits(curve, &s);
    best = Run(curve, s);
    best.start = Start::kModuleFits;
    fits = best.shape;
  }
  if (params_.start != Start::kModuleFits) {
    const std::vector<double> q = SingleFit(curve);
    StatesFromQ(curve, q, &s);
    WholeBodyResult r = Run(curve, s);
    r.start = Start::kSingleFit;
    single = r.shape;
    if (r.shape < best.shape) best = std::move(r);
    best.main = main_;
    best.modules = loads_;
  }
  best.cost_module_fits = fits;
  best.cost_single_fit = single;
  best.seconds = Since(t0);
  return best;
}

WholeBodyResult WholeBodySolver::SolveFrom(const Backbone& curve, const Pose& X_WB, const std::vector<double>& q0) {
  const auto t0 = std::chrono::steady_clock::now();
  Setup(curve, X_WB);
  std::vector<ShootingState> s;
  StatesFromQ(curve, q0, &s);
  WholeBodyResult r = Run(curve, s);
  r.seconds = Since(t0);
  return r;
}

void WholeBodySolver::Track(const Backbone& curve, const Pose& X_WB, int rounds, double proximal, WholeBodyResult* r) {
  const auto t0 = std::chrono::steady_clock::now();
  X_WB_ = X_WB;
  main_ = Load{};
  std::fill(loads_.begin(), loads_.end(), Load{});
  if (!r->states.empty()) r->states[0].start = X_WB * chain_.root_offset();
  for (ShootingState& st : r->states) {
    st.q_prev = st.q;
    st.proximal = proximal;
  }
  r->iterations = Iterate(curve, rounds, &r->states);
  ExactTip(curve, &r->states);
  for (ShootingState& st : r->states) st.proximal = 0;
  Finish(curve, r->states, r);
  r->seconds = Since(t0);
}

WholeBodyResult WholeBodySolver::TrackFrom(const Backbone& curve, const Pose& X_WB,
                                           const std::vector<double>& q_previous, int rounds, double proximal) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = ThreadCpuSeconds();
  Setup(curve, X_WB);
  WholeBodyResult r;
  StatesFromQ(curve, q_previous, &r.states);
  const double setup = ThreadCpuSeconds() - c0;  // the main controller's: Track starts its clocks anew
  Track(curve, X_WB, rounds, proximal, &r);
  r.main.cpu_seconds += setup;
  r.seconds = Since(t0);
  return r;
}

}  // namespace hyperfit::wholebody
