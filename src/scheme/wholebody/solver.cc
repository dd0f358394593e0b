#include "hyperfit/scheme/wholebody/solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <atomic>
#include <limits>
#include <stdexcept>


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

std::atomic<std::uint64_t> g_setups{0};  // setup ids: unique in the process

WholeBodySolver::WholeBodySolver(Chain chain, WholeBodyParams params, ModuleExecutor* executor)
    : chain_(std::move(chain)), params_(params), full_data_(chain_) {
  const int nm = params_.module_joints;
  if (nm < 1 || nm > kMaxModuleJoints || chain_.joints() % nm != 0)
    throw std::invalid_argument("modules of " + std::to_string(nm) + " joints do not tile a chain of " +
                                std::to_string(chain_.joints()) + " joints");
  UseExecutor(executor);
}

void WholeBodySolver::InjectFault(int module) { fault_module_ = module; }

void WholeBodySolver::UseExecutor(ModuleExecutor* executor) {
  if (!executor && !own_executor_) {
    own_pool_ = std::make_unique<ThreadPool>(std::max(1, params_.threads));
    own_executor_ = std::make_unique<LocalExecutor>(own_pool_.get());
  }
  executor_ = executor ? executor : own_executor_.get();
}

void WholeBodySolver::Setup(const Backbone& curve, const Pose& X_WB) {
  SchemeParams sp;
  sp.module_joints = params_.module_joints;
  sp.epsilon = params_.epsilon;
  seg_ = Segment(chain_, curve, X_WB, sp);
  X_WB_ = X_WB;
  const int nm = params_.module_joints;
  std::vector<ShootingTask>& tasks = setup_.tasks;
  tasks.clear();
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
    tasks.push_back(std::move(t));
  }
  if (!tasks.empty()) tasks.back().last = true;
  setup_.curve = curve;
  setup_.id = setup_.tasks_id = ++g_setups;
  const size_t M = tasks.size();
  models_.resize(M);
  trial_models_.resize(M);
  trial_.resize(M);
  step_.modules.resize(M);
  loads_.assign(M, Load{});
  main_ = Load{};
}

const std::vector<ShootingReply>& WholeBodySolver::Call() {
  executor_->Shoot(setup_, calls_, &replies_);
  for (size_t i = 0; i < calls_.size(); ++i) {
    const ShootingReply& r = replies_[i];
    if (!r.ok) throw ShootingCallFailed(calls_[i].module, r.error);
    loads_[calls_[i].module] += r.load;
  }
  return replies_;
}

ShootingCall& WholeBodySolver::NewCall(ShootingKind kind, int module, const ShootingState& state) {
  calls_.emplace_back();
  ShootingCall& c = calls_.back();
  c.kind = kind;
  c.setup = setup_.id;
  c.module = module;
  c.state = state;
  c.inject_fault = module == fault_module_;
  return c;
}

void WholeBodySolver::StatesFromQ(const Backbone& curve, const std::vector<double>& q, std::vector<ShootingState>* s) {
  ChainData data(chain_);
  ForwardKinematics(chain_, X_WB_, q.data(), &data);
  const int nm = params_.module_joints;
  const std::vector<ShootingTask>& tasks = setup_.tasks;
  s->resize(tasks.size());
  int from = 0;
  for (size_t j = 0; j < tasks.size(); ++j) {
    ShootingState& st = (*s)[j];
    st.start = data.frames[j * nm];
    st.end = data.frames[(j + 1) * nm];
    st.q = Eigen::Map<const Eigen::VectorXd>(q.data() + j * nm, nm);
    st.q.tail(nm - tasks[j].active).setZero();
    // each module's link ends are searched from where the one before it ends on the curve
    calls_.clear();
    NewCall(ShootingKind::kNear, static_cast<int>(j), st).first = std::min(from, curve.size() - 1);
    st = Call()[0].state;
    from = st.near[tasks[j].active - 1];
  }
}

void WholeBodySolver::StatesFromModuleFits(const Backbone& curve, std::vector<ShootingState>* s) {
  const int M = static_cast<int>(setup_.tasks.size());
  s->resize(M);
  calls_.clear();
  for (int j = 0; j < M; ++j) {
    ShootingState st;
    st.start = seg_.frames[j];
    st.end = seg_.frames[j + 1];
    ShootingCall& c = NewCall(ShootingKind::kFit, j, st);
    c.first = j == 0 ? 0 : seg_.end_index[j - 1];
    c.last = seg_.kinds[j] == ModuleKind::kFull ? seg_.end_index[j] : curve.size() - 1;
    c.fit = params_.fit;
  }
  const std::vector<ShootingReply>& r = Call();
  for (int j = 0; j < M; ++j) (*s)[j] = r[j].state;
}

std::vector<double> WholeBodySolver::SingleFit(const Backbone& curve) {
  // the single controller's grid fit of the whole chain, relayed: each module fits its own
  // joints from the frame and the curve point where the fit of the module before it ended
  const int n = chain_.joints(), nm = params_.module_joints;
  const int last = std::min(curve.size() - 1, curve.IndexAtArc(chain_.length()) + 1);
  const int fitted = chain_.JointsCovering(curve.arc(last));
  std::vector<double> q(n, 0.0);
  ShootingState st;
  st.start = seg_.frames[0];
  int next = 0;
  for (int j = 0; j < static_cast<int>(setup_.tasks.size()); ++j) {
    calls_.clear();
    ShootingCall& c = NewCall(ShootingKind::kFit, j, st);
    c.first = next;
    c.last = last;
    c.fit = params_.fit;
    c.fit_joints = std::clamp(fitted - j * nm, 0, nm);
    const ShootingReply& r = Call()[0];
    std::copy(r.state.q.data(), r.state.q.data() + nm, q.begin() + j * nm);
    st.start = r.fit_end;
    next = r.fit_next;
  }
  return q;
}

double WholeBodySolver::LineariseAll(std::vector<ShootingState>* s, std::vector<ModuleModel>* m, double nu,
                                     const std::vector<ShootingState>* from, double alpha) {
  const int M = static_cast<int>(setup_.tasks.size());
  calls_.clear();
  for (int j = 0; j < M; ++j) {
    ShootingCall& c = NewCall(ShootingKind::kLinearise, j, from ? (*from)[j] : (*s)[j]);
    if (!from) continue;
    c.alpha = alpha;
    c.dq = step_.dq[j];
    c.dx_start = step_.dx[j];
    if (j + 1 < M) c.dx_end = step_.dx[j + 1];
  }
  const std::vector<ShootingReply>& r = Call();
  const double c0 = ThreadCpuSeconds();
  double cost = 0;
  for (int j = 0; j < M; ++j) {
    (*s)[j] = r[j].state;
    (*m)[j] = r[j].model;
    cost += r[j].model.cost;  // merged in module order
  }
  const double merit = cost + nu * GapNorm(*m);
  main_.cpu_seconds += ThreadCpuSeconds() - c0;
  return merit;
}

void WholeBodySolver::Backward(const std::vector<ShootingState>& s, double mu) {
  // the value of each start node, from the tip back: each module controller condenses its own
  // joints given the value of its end node, which the main controller carries to it
  const int M = static_cast<int>(s.size());
  for (int j = M - 1; j >= 0; --j) {
    calls_.clear();
    ShootingCall& c = NewCall(ShootingKind::kCondense, j, s[j]);
    c.model = models_[j];
    c.has_end = j + 1 < M;
    if (c.has_end) c.end = step_.modules[j + 1].start;
    c.mu = mu;
    step_.modules[j] = Call()[0].step;
  }
}

int WholeBodySolver::Iterate(int rounds, std::vector<ShootingState>* s) {
  if (setup_.tasks.empty()) return 0;
  trial_.resize(s->size());
  double nu = 1.0;  // the gaps' weight in the merit: above every multiplier's size
  double merit = LineariseAll(s, &models_, nu);
  double mu = kMuStart;
  int it = 0;
  for (; it < rounds; ++it) {
    Backward(*s, mu);
    const double c0 = ThreadCpuSeconds();
    Forward(models_, &step_);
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
      const double m = LineariseAll(&trial_, &trial_models_, nu, s, alpha);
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

void WholeBodySolver::ExactTip(std::vector<ShootingState>* s) {
  if (setup_.tasks.empty()) return;
  // the last module starts where the modules before it reach (the nodes may still hold a gap
  // after a bounded number of rounds), so that the tip is exact on the robot as assembled
  const int nm = params_.module_joints, last = static_cast<int>(s->size()) - 1;
  if (last > 0) {
    const double c0 = ThreadCpuSeconds();
    std::vector<double> q(chain_.joints(), 0.0);
    for (int j = 0; j < last; ++j)
      for (int i = 0; i < setup_.tasks[j].active; ++i) q[j * nm + i] = (*s)[j].q(i);
    ForwardKinematics(chain_, X_WB_, q.data(), &full_data_);
    s->back().start = full_data_.frames[last * nm];
    main_.cpu_seconds += ThreadCpuSeconds() - c0;
  }
  calls_.clear();
  NewCall(ShootingKind::kPlaceTip, last, s->back()).tolerance = params_.tip_tolerance;
  s->back() = Call()[0].state;
}

void WholeBodySolver::Finish(const std::vector<ShootingState>& s, WholeBodyResult* r) {
  const int n = chain_.joints(), nm = params_.module_joints;
  r->q.assign(n, 0.0);
  r->base = X_WB_;
  r->moving = static_cast<int>(s.size());
  r->links = 0;
  for (size_t j = 0; j < s.size(); ++j) {
    for (int i = 0; i < setup_.tasks[j].active; ++i) r->q[j * nm + i] = s[j].q(i);
    r->links += setup_.tasks[j].active;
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
  calls_.clear();
  for (int j = 0; j < r->moving; ++j) NewCall(ShootingKind::kEvaluate, j, r->states[j]);
  const std::vector<ShootingReply>& replies = r->moving > 0 ? Call() : replies_;
  for (int j = 0; j < r->moving; ++j) {
    const ModuleModel& m = replies[j].model;
    r->states[j] = replies[j].state;
    r->module_shape[j] = m.shape;
    r->shape += m.shape;
    if (setup_.tasks[j].last) r->tip_distance = m.tip_distance;
  }
  r->rms = r->links > 0 ? std::sqrt(r->shape / r->links) : 0;
  r->main = main_;
  r->modules = loads_;
}

WholeBodyResult WholeBodySolver::Run(std::vector<ShootingState> s) {
  WholeBodyResult r;
  r.iterations = Iterate(params_.max_iterations, &s);
  ExactTip(&s);
  Finish(s, &r);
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
    best = Run(s);
    best.start = Start::kModuleFits;
    fits = best.shape;
  }
  if (params_.start != Start::kModuleFits) {
    const std::vector<double> q = SingleFit(curve);
    StatesFromQ(curve, q, &s);
    WholeBodyResult r = Run(s);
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
  WholeBodyResult r = Run(s);
  r.seconds = Since(t0);
  return r;
}

void WholeBodySolver::Track(const Backbone& curve, const Pose& X_WB, int rounds, double proximal, WholeBodyResult* r) {
  setup_.curve = curve;  // the same modules, a moved curve
  setup_.id = ++g_setups;
  TrackRounds(X_WB, rounds, proximal, r);
}

void WholeBodySolver::TrackRounds(const Pose& X_WB, int rounds, double proximal, WholeBodyResult* r) {
  const auto t0 = std::chrono::steady_clock::now();
  X_WB_ = X_WB;
  main_ = Load{};
  std::fill(loads_.begin(), loads_.end(), Load{});
  if (!r->states.empty()) r->states[0].start = X_WB * chain_.root_offset();
  for (ShootingState& st : r->states) {
    st.q_prev = st.q;
    st.proximal = proximal;
  }
  r->iterations = Iterate(rounds, &r->states);
  ExactTip(&r->states);
  for (ShootingState& st : r->states) st.proximal = 0;
  Finish(r->states, r);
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
  TrackRounds(X_WB, rounds, proximal, &r);
  r.main.cpu_seconds += setup;
  r.seconds = Since(t0);
  return r;
}

}  // namespace hyperfit::wholebody
