#include "hyperfit/sim/simulation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace hyperfit {

namespace {

double Seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

const char* WarningName(int w) {
  switch (w) {
    case mjWARN_INERTIA: return "INERTIA";
    case mjWARN_CONTACTFULL: return "CONTACTFULL";
    case mjWARN_CNSTRFULL: return "CNSTRFULL";
    case mjWARN_VGEOMFULL: return "VGEOMFULL";
    case mjWARN_BADQPOS: return "BADQPOS";
    case mjWARN_BADQVEL: return "BADQVEL";
    case mjWARN_BADQACC: return "BADQACC";
    case mjWARN_BADCTRL: return "BADCTRL";
    default: return "UNKNOWN";
  }
}

int SimLog::Column(const std::string& name) const {
  for (size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

std::string SimLog::ToCsv() const {
  std::string s;
  for (size_t i = 0; i < columns.size(); ++i) {
    if (i) s += ',';
    s += columns[i];
  }
  s += '\n';
  char buf[64];
  for (const std::vector<double>& r : rows) {
    for (size_t i = 0; i < r.size(); ++i) {
      if (i) s += ',';
      std::snprintf(buf, sizeof buf, "%.10g", r[i]);
      s += buf;
    }
    s += '\n';
  }
  return s;
}

std::vector<std::string> Simulation::Columns() const {
  std::vector<std::string> c{"time", "tip_error", "tip_goal_error"};
  for (int j = 1; j <= modules_; ++j) {
    c.push_back("junction" + std::to_string(j) + "_error");
    c.push_back("junction" + std::to_string(j) + "_goal_error");
  }
  for (const char* n : {"shape_rms", "shape_max", "max_joint_error", "max_actuator_force", "failed_modules"})
    c.push_back(n);
  for (const char* what : {"target_", "qpos_", "force_"})
    for (int i = 0; i < chain_.joints(); ++i) c.push_back(what + chain_.joint_name(i));
  return c;
}

Simulation::Simulation(const mjModel* model, const Chain& chain, const Backbone& curve, const SchemeResult& result,
                       const SimSpec& sim, int module_joints, Scheme* scheme)
    : chain_(chain), curve_(curve), result_(result), sim_(sim), scheme_(scheme), nm_(module_joints) {
  if (!model) throw std::invalid_argument("Simulation: no model");
  CheckInputs();
  modules_ = chain_.joints() / nm_;
  if (chain_.root_body() < 1 || chain_.root_body() >= model->nbody || chain_.tip_site() < 0 ||
      chain_.tip_site() >= model->nsite)
    throw std::invalid_argument("Simulation: the chain does not belong to this model");
  failed_.assign(modules_, 0);
  for (int j = 0; j < modules_; ++j) failed_[j] = result_.modules[j].solution.status == SolveStatus::kFailed;

  // gravity and the robot's base at the solved pose; the robot at q = 0
  model_ = SimulationModel(model, chain_, result_.base, sim_.gravity, "Simulation");
  data_.reset(mj_makeData(model_.get()));
  if (!data_) throw std::runtime_error("Simulation: cannot allocate mjData");
  state_ = RobotState(model_.get(), data_.get(), chain_, nm_);
  for (int i = 0; i < chain_.joints(); ++i) state_.set_qpos(i, 0.0);
  mj_forward(model_.get(), data_.get());

  SetUpMeasures();
  speed_limit_ = JointSpeedLimit(model_.get(), chain_);
  StartBlend(0, std::vector<double>(chain_.joints(), 0.0), result_.q, sim_.move_time);
  SetKinematicTargets(result_.q);
}

void Simulation::CheckInputs() const {
  const int n = chain_.joints();
  if (nm_ < 1 || n % nm_ != 0)
    throw std::invalid_argument("Simulation: modules of " + std::to_string(nm_) + " joints do not tile " +
                                std::to_string(n) + " joints");
  const int modules = n / nm_;
  if (static_cast<int>(result_.q.size()) != n)
    throw std::invalid_argument("Simulation: the solution has " + std::to_string(result_.q.size()) +
                                " joint targets for " + std::to_string(n) + " joints");
  if (static_cast<int>(result_.segmentation.frames.size()) < modules + 1 ||
      static_cast<int>(result_.segmentation.end_index.size()) < modules ||
      static_cast<int>(result_.modules.size()) < modules)
    throw std::invalid_argument("Simulation: the solution's segmentation does not match the modules");
  if (!sim_.tip_targets.empty() && !scheme_) throw std::invalid_argument("Simulation: tip targets need a scheme");
  for (const FaultSpec& f : sim_.faults) {
    if (f.module < 1 || f.module > modules)
      throw std::invalid_argument("Simulation: fault in module " + std::to_string(f.module) + " of " +
                                  std::to_string(modules));
    if (f.kind == "controller" && !scheme_) throw std::invalid_argument("Simulation: controller faults need a scheme");
  }
  if (!(sim_.duration > 0) || !(sim_.move_time > 0) || sim_.log_every < 1)
    throw std::invalid_argument("Simulation: duration, move_time and log_every must be positive");
}

void Simulation::SetUpMeasures() {
  // what the log measures against: the link ends up to the last controlled module, the end
  // of the last full module
  const Segmentation& seg = result_.segmentation;
  for (int j = 0; j < modules_; ++j) {
    const ModuleKind kind = result_.modules[j].kind;
    if (kind == ModuleKind::kUncontrolled) continue;
    links_ = (j + 1) * nm_;
    if (kind == ModuleKind::kFull) last_full_ = j;
  }
  if (last_full_ >= 0 && seg.end_index[last_full_] >= 0 && seg.end_index[last_full_] < curve_.size())
    goal_point_ = curve_.point(seg.end_index[last_full_]);
  else
    goal_point_ = curve_.point(curve_.size() - 1);
  if (result_.method == Method::kWholeBody && last_full_ >= 0 && !result_.junctions.empty()) {
    // the whole-body tip slides along the curve: its goal is the curve point where it was put
    const Eigen::Vector3d& tip = result_.junctions.back().frame.p;
    goal_point_ = curve_.NearestSmooth(tip, curve_.Nearest(tip)).point;
  }
}

void Simulation::SetKinematicTargets(const std::vector<double>& q) {
  q_final_ = q;
  ChainData cd(chain_);
  ForwardKinematics(chain_, result_.base, q.data(), &cd);
  kin_junction_.resize(modules_);
  for (int j = 1; j <= modules_; ++j) kin_junction_[j - 1] = cd.frames[j * nm_].p;
}

void Simulation::StartBlend(double t, std::vector<double> q0, std::vector<double> q1, double duration) {
  // no target faster than the joint speed limit: a long move takes the time it needs
  double largest = 0;
  for (size_t i = 0; i < q0.size() && i < q1.size(); ++i) largest = std::max(largest, std::abs(q1[i] - q0[i]));
  blend_.duration = std::max({duration, model_->opt.timestep, kMinimumJerkPeakRate * largest / speed_limit_});
  blend_.t0 = t;
  blend_.q0 = std::move(q0);
  blend_.q1 = std::move(q1);
}

double Simulation::CommandRate(int i, double t) const {
  return (blend_.q1[i] - blend_.q0[i]) * MinimumJerkRate((t - blend_.t0) / blend_.duration) / blend_.duration;
}

std::vector<double> Simulation::Command(double t) const {
  const double s = MinimumJerk((t - blend_.t0) / blend_.duration);
  std::vector<double> q(blend_.q0.size());
  for (size_t i = 0; i < q.size(); ++i) q[i] = blend_.q0[i] + (blend_.q1[i] - blend_.q0[i]) * s;
  return q;
}

std::vector<double> Simulation::Row() const {
  const mjData* d = data_.get();
  std::vector<double> r;
  r.reserve(3 + 2 * modules_ + 5 + 3 * chain_.joints());
  r.push_back(state_.LogTime());
  const Eigen::Vector3d tip = TipPosition();
  r.push_back((tip - kin_junction_.back()).norm());
  if (has_tip_target_)
    r.push_back((tip - tip_target_).norm());
  else if (last_full_ >= 0)
    r.push_back((JunctionPosition(last_full_ + 1) - goal_point_).norm());
  else
    r.push_back((tip - goal_point_).norm());
  const Segmentation& seg = result_.segmentation;
  for (int j = 1; j <= modules_; ++j) {
    const Eigen::Vector3d p = JunctionPosition(j);
    r.push_back((p - kin_junction_[j - 1]).norm());
    r.push_back((p - seg.frames[j].p).norm());
  }
  const CurveDistances shape =
      DistancesToCurve(curve_, seg.covered_length, links_, [&](int c) { return state_.LinkEnd(c); });
  r.push_back(shape.rms);
  r.push_back(shape.max);
  const int n = chain_.joints();
  double qerr = 0;
  for (int i = 0; i < n; ++i) qerr = std::max(qerr, std::abs(state_.qpos(i) - q_final_[i]));
  r.push_back(qerr);
  double f = 0;
  for (int a = 0; a < model_->nu; ++a) f = std::max(f, std::abs(d->actuator_force[a]));
  r.push_back(f);
  r.push_back(static_cast<double>(std::count(failed_.begin(), failed_.end(), 1)));
  for (int i = 0; i < n; ++i) r.push_back(state_.command(i));
  for (int i = 0; i < n; ++i) r.push_back(state_.qpos(i));
  for (int i = 0; i < n; ++i) r.push_back(state_.force(i));
  return r;
}

std::vector<Eigen::Vector3d> Simulation::BodyPoints() const {
  // the link ends outside the last module: the anchors of joints 1 .. n - nm (the last one is
  // the last module's base)
  std::vector<Eigen::Vector3d> p;
  for (int i = 1; i <= chain_.joints() - nm_; ++i) p.push_back(JointAnchor(i));
  return p;
}

void Simulation::TrackTipMove() {
  if (tip_moves_.empty()) return;
  TipMoveRecord& rec = tip_moves_.back();
  const std::vector<Eigen::Vector3d> body = BodyPoints();
  for (size_t i = 0; i < body.size() && i < body_start_.size(); ++i)
    rec.body_motion = std::max(rec.body_motion, (body[i] - body_start_[i]).norm());
  const Eigen::Vector3d tip = TipPosition();
  rec.end_time = state_.LogTime();
  rec.tip_error = (tip - kin_junction_.back()).norm();
  rec.tip_goal_error = (tip - tip_target_).norm();
}

void Simulation::ApplyFault(size_t k) {
  const FaultSpec& f = sim_.faults[k];
  FaultRecord rec;
  rec.time = data_->time;
  rec.kind = f.kind;
  rec.module = f.module;
  if (f.kind == "nan_ctrl") {
    nan_ctrl_module_ = f.module - 1;
    rec.message = "NaN actuator commands for one step";
  } else if (f.kind == "nan_state") {
    nan_state_module_ = f.module - 1;
    rec.message = "NaN joint velocities";
  } else {
    // the main controller re-solves; module f.module's controller throws and keeps the
    // target it had; the others take their new solution (the same curve: the same targets)
    const double t = data_->time;
    const std::vector<double> previous = q_final_;
    const SchemeResult r = scheme_->Solve(curve_, result_.base, &previous, f.module - 1);
    for (int j = 0; j < modules_; ++j) failed_[j] = r.modules[j].solution.status == SolveStatus::kFailed;
    const ModuleSolution& ms = r.modules[f.module - 1].solution;
    rec.status = ToString(ms.status);
    rec.message = ms.message;
    std::vector<double> q = r.q;
    for (double v : q)
      if (!std::isfinite(v)) {
        q = previous;  // never command a non-finite target
        break;
      }
    StartBlend(t, Command(t), q, sim_.move_time);
    SetKinematicTargets(q);
  }
  faults_.push_back(rec);
}

void Simulation::StartTipMove(size_t k) {
  mj_forward(model_.get(), data_.get());  // positions of the current state
  TrackTipMove();                          // closes the previous move's window
  body_start_ = BodyPoints();
  const TipTarget& tt = sim_.tip_targets[k];
  const double t = data_->time;
  std::vector<double> q_start = Command(t);
  const TipMoveResult mv = scheme_->MoveTip(q_final_, result_.base, tt.pos, tt.has_approach ? &tt.approach : nullptr);
  double duration = sim_.move_time;
  if (k + 1 < sim_.tip_targets.size()) duration = std::min(duration, sim_.tip_targets[k + 1].time - t);
  StartBlend(t, std::move(q_start), mv.q, duration);
  duration = blend_.duration;  // stretched where the speed limit asks
  SetKinematicTargets(mv.q);
  has_tip_target_ = true;
  tip_target_ = tt.pos;
  TipMoveRecord rec;
  rec.time = std::round(t * 1e9) * 1e-9;
  rec.target = tt.pos;
  rec.move_time = duration;
  rec.status = ToString(mv.wln.status);
  rec.kinematic_tip_error = mv.tip_error;
  rec.config_change = mv.config_change;
  rec.kinematic_body_motion = mv.max_body_motion;
  tip_moves_.push_back(rec);
  TrackTipMove();
}

void Simulation::StartDueEvents() {
  const double t = data_->time, dt = model_->opt.timestep;
  while (next_tip_ < sim_.tip_targets.size() && t >= sim_.tip_targets[next_tip_].time - 0.5 * dt)
    StartTipMove(next_tip_++);
  while (next_fault_ < sim_.faults.size() && t >= sim_.faults[next_fault_].time - 0.5 * dt)
    ApplyFault(next_fault_++);
}

void Simulation::SetCommands() {
  const std::vector<double> u = Command(data_->time);
  for (int i = 0; i < chain_.joints(); ++i) {
    state_.set_command(i, u[i]);
    state_.set_rate(i, CommandRate(i, data_->time));  // the servo's velocity feed-forward
  }
  // injected faults of this step
  if (nan_ctrl_module_ >= 0)
    for (int i = nan_ctrl_module_ * nm_; i < (nan_ctrl_module_ + 1) * nm_; ++i) state_.set_command(i, NAN);
  if (nan_state_module_ >= 0)
    for (int i = nan_state_module_ * nm_; i < (nan_state_module_ + 1) * nm_; ++i) state_.set_qvel(i, NAN);
  nan_ctrl_module_ = nan_state_module_ = -1;
}

bool Simulation::StepSoundly(SimLog* log) {
  const double t_step = data_->time, dt = model_->opt.timestep;
  const StepHealth health = state_.Step(sim_.gravity_compensation);
  ++log->steps;
  if (health == StepHealth::kOk) return true;
  log->diverged = true;
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s at t = %.6g s (step %ld)",
                health == StepHealth::kNonFinite                  ? "non-finite state"
                : data_->warning[mjWARN_BADQACC].number > 0 ? "MuJoCo warning BADQACC (bad acceleration)"
                                                              : "MuJoCo warning BADQPOS/BADQVEL",
                t_step + dt, log->steps);
  log->divergence = buf;
  log->sim_time = t_step + dt;  // MuJoCo may have reset the state (and the time)
  return false;
}

SimLog Simulation::Run(const FrameCallback& on_frame, double frame_dt, const RowCallback& on_row) {
  if (ran_) throw std::logic_error("Simulation::Run: may be called once");
  ran_ = true;
  using Clock = std::chrono::steady_clock;
  mjModel* m = model_.get();
  mjData* d = data_.get();
  const double dt = m->opt.timestep;
  SimLog log;
  log.columns = Columns();
  double callback_seconds = 0;
  const Clock::time_point start = Clock::now();

  auto emit_row = [&] {
    log.rows.push_back(Row());
    TrackTipMove();
    if (on_row) {
      const Clock::time_point a = Clock::now();
      on_row(*this, log.rows.back());
      callback_seconds += Seconds(a, Clock::now());
    }
  };
  const bool frames = on_frame && frame_dt > 0;
  int frame = 0;
  auto emit_frame = [&] {
    const Clock::time_point a = Clock::now();
    on_frame(*this, d->time);
    callback_seconds += Seconds(a, Clock::now());
    ++frame;
  };

  mj_forward(m, d);
  emit_row();
  if (frames) emit_frame();
  bool logged_last = true;
  while (d->time < sim_.duration - 0.5 * dt) {
    StartDueEvents();
    SetCommands();
    if (!StepSoundly(&log)) {
      logged_last = true;
      break;
    }
    const bool row = log.steps % sim_.log_every == 0;
    const bool frame_due = frames && d->time >= frame * frame_dt - 0.5 * dt;
    logged_last = row;
    if (row || frame_due) mj_forward(m, d);
    if (row) emit_row();
    if (frame_due) emit_frame();
  }
  if (!logged_last) {
    mj_forward(m, d);
    emit_row();
  }
  log.step_seconds = Seconds(start, Clock::now()) - callback_seconds;
  CloseLog(&log);
  return log;
}

void Simulation::CloseLog(SimLog* log) const {
  if (!log->diverged) log->sim_time = data_->time;
  state_.WarningCounts(log->warnings);
  log->tip_moves = tip_moves_;
  log->faults = faults_;
  for (int j = 0; j < modules_; ++j)
    if (failed_[j]) log->failed_modules.push_back(j + 1);
}

}  // namespace hyperfit
