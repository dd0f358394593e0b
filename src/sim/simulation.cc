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

int BadStateWarnings(const mjData* d) {
  return d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number + d->warning[mjWARN_BADQACC].number;
}

// body b's pose in its ancestor a's frame at qpos0 (the joints between them at zero)
Pose BodyPoseIn(const mjModel* m, int b, int a) {
  Pose X;
  for (; b != a && b > 0; b = m->body_parentid[b])
    X = Pose::FromPosQuat(m->body_pos + 3 * b, m->body_quat + 4 * b) * X;
  return X;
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

void FindServos(const mjModel* m, const Chain& chain, std::vector<int>* joint_id, std::vector<int>* actuator) {
  const int n = chain.joints();
  joint_id->resize(n);
  actuator->assign(n, -1);
  for (int i = 0; i < n; ++i) {
    if (chain.dof_adr(i) < 0 || chain.dof_adr(i) >= m->nv)
      throw std::invalid_argument("Simulation: the chain does not belong to this model");
    (*joint_id)[i] = m->dof_jntid[chain.dof_adr(i)];
  }
  for (int a = 0; a < m->nu; ++a) {
    if (m->actuator_trntype[a] != mjTRN_JOINT) continue;
    const int jid = m->actuator_trnid[2 * a];
    for (int i = 0; i < n; ++i)
      if ((*joint_id)[i] == jid && (*actuator)[i] < 0) (*actuator)[i] = a;
  }
  for (int i = 0; i < n; ++i)
    if ((*actuator)[i] < 0) throw std::invalid_argument("Simulation: joint " + chain.joint_name(i) + " has no actuator");
}

void PlaceBase(mjModel* m, const Chain& chain, const Pose& X_WB) {
  if (chain.root_body() < 1 || chain.root_body() >= m->nbody || chain.tip_site() < 0 || chain.tip_site() >= m->nsite)
    throw std::invalid_argument("Simulation: the chain does not belong to this model");
  // body_pos/body_quat are relative to the parent body; the body placed is the chain's root,
  // or the carriage of its insertion axis (the slide then moves the base along its own x)
  const int body = chain.insertion_joint() >= 0 ? m->jnt_bodyid[chain.insertion_joint()] : chain.root_body();
  Pose X_PB = X_WB;
  if (body != chain.root_body()) X_PB = X_WB * BodyPoseIn(m, chain.root_body(), body).Inverse();
  const int parent = m->body_parentid[body];
  if (parent > 0) {
    MjDataPtr d0(mj_makeData(m));
    mj_kinematics(m, d0.get());
    const Pose X_WP = Pose::FromPosQuat(d0->xpos + 3 * parent, d0->xquat + 4 * parent);
    X_PB = X_WP.Inverse() * X_PB;
  }
  const Eigen::Quaterniond qb(X_PB.R);
  for (int k = 0; k < 3; ++k) m->body_pos[3 * body + k] = X_PB.p[k];
  m->body_quat[4 * body + 0] = qb.w();
  m->body_quat[4 * body + 1] = qb.x();
  m->body_quat[4 * body + 2] = qb.y();
  m->body_quat[4 * body + 3] = qb.z();
}

Simulation::Simulation(const mjModel* model, const Chain& chain, const Backbone& curve, const SchemeResult& result,
                       const SimSpec& sim, int module_joints, Scheme* scheme)
    : chain_(chain), curve_(curve), result_(result), sim_(sim), scheme_(scheme), nm_(module_joints) {
  if (!model) throw std::invalid_argument("Simulation: no model");
  const int n = chain_.joints();
  if (nm_ < 1 || n % nm_ != 0)
    throw std::invalid_argument("Simulation: modules of " + std::to_string(nm_) + " joints do not tile " +
                                std::to_string(n) + " joints");
  modules_ = n / nm_;
  if (static_cast<int>(result_.q.size()) != n)
    throw std::invalid_argument("Simulation: the solution has " + std::to_string(result_.q.size()) +
                                " joint targets for " + std::to_string(n) + " joints");
  if (static_cast<int>(result_.segmentation.frames.size()) < modules_ + 1 ||
      static_cast<int>(result_.segmentation.end_index.size()) < modules_ ||
      static_cast<int>(result_.modules.size()) < modules_)
    throw std::invalid_argument("Simulation: the solution's segmentation does not match the modules");
  if (!sim_.tip_targets.empty() && !scheme_) throw std::invalid_argument("Simulation: tip targets need a scheme");
  for (const FaultSpec& f : sim_.faults) {
    if (f.module < 1 || f.module > modules_)
      throw std::invalid_argument("Simulation: fault in module " + std::to_string(f.module) + " of " +
                                  std::to_string(modules_));
    if (f.kind == "controller" && !scheme_) throw std::invalid_argument("Simulation: controller faults need a scheme");
  }
  failed_.assign(modules_, 0);
  for (int j = 0; j < modules_; ++j) failed_[j] = result_.modules[j].solution.status == SolveStatus::kFailed;
  if (!(sim_.duration > 0) || !(sim_.move_time > 0) || sim_.log_every < 1)
    throw std::invalid_argument("Simulation: duration, move_time and log_every must be positive");

  model_.reset(mj_copyModel(nullptr, model));
  if (!model_) throw std::runtime_error("Simulation: cannot copy the model");
  mjModel* m = model_.get();
  if (chain_.root_body() < 1 || chain_.root_body() >= m->nbody || chain_.tip_site() < 0 ||
      chain_.tip_site() >= m->nsite)
    throw std::invalid_argument("Simulation: the chain does not belong to this model");

  // joints and their actuators, gravity, and the robot's base at the solved pose
  FindServos(m, chain_, &joint_id_, &actuator_);
  m->opt.gravity[0] = m->opt.gravity[1] = 0;
  m->opt.gravity[2] = sim_.gravity ? -9.81 : 0.0;
  PlaceBase(m, chain_, result_.base);

  data_.reset(mj_makeData(m));
  if (!data_) throw std::runtime_error("Simulation: cannot allocate mjData");
  for (int i = 0; i < n; ++i) data_->qpos[chain_.qpos_adr(i)] = 0.0;
  mj_forward(m, data_.get());

  // what the log measures against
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
  const int last = std::min(curve_.size() - 1, curve_.IndexAtArc(seg.covered_length + 1e-12));
  shape_last_ = std::max(last, 1);

  blend_.t0 = 0;
  blend_.duration = sim_.move_time;
  blend_.q0.assign(n, 0.0);
  blend_.q1 = result_.q;
  SetKinematicTargets(result_.q);
}

void Simulation::SetKinematicTargets(const std::vector<double>& q) {
  q_final_ = q;
  ChainData cd(chain_);
  ForwardKinematics(chain_, result_.base, q.data(), &cd);
  kin_junction_.resize(modules_);
  for (int j = 1; j <= modules_; ++j) kin_junction_[j - 1] = cd.frames[j * nm_].p;
}

std::vector<double> Simulation::Command(double t) const {
  const double s = MinimumJerk((t - blend_.t0) / blend_.duration);
  std::vector<double> q(blend_.q0.size());
  for (size_t i = 0; i < q.size(); ++i) q[i] = blend_.q0[i] + (blend_.q1[i] - blend_.q0[i]) * s;
  return q;
}

Eigen::Vector3d Simulation::TipPosition() const {
  const double* p = data_->site_xpos + 3 * chain_.tip_site();
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

Eigen::Vector3d Simulation::JointAnchor(int i) const {
  const double* p = data_->xanchor + 3 * joint_id_[i];
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

Eigen::Vector3d Simulation::JointAxis(int i) const {
  const double* p = data_->xaxis + 3 * joint_id_[i];
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

Eigen::Vector3d Simulation::JunctionPosition(int j) const {
  // the end of module j is the base frame of joint j*nm, whose origin is that joint's anchor
  return j >= modules_ ? TipPosition() : JointAnchor(j * nm_);
}

std::vector<double> Simulation::Row() const {
  const mjData* d = data_.get();
  std::vector<double> r;
  r.reserve(3 + 2 * modules_ + 5 + 3 * chain_.joints());
  r.push_back(std::round(d->time * 1e9) * 1e-9);  // no accumulated round-off in the log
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
  double sum2 = 0, mx = 0;
  const int n = chain_.joints();
  for (int c = 0; c < links_; ++c) {
    const Eigen::Vector3d p = c + 1 < n ? JointAnchor(c + 1) : tip;
    const double dist = curve_.Nearest(p, 0, shape_last_).distance;
    sum2 += dist * dist;
    mx = std::max(mx, dist);
  }
  r.push_back(links_ > 0 ? std::sqrt(sum2 / links_) : 0.0);
  r.push_back(mx);
  double qerr = 0;
  for (int i = 0; i < n; ++i) qerr = std::max(qerr, std::abs(d->qpos[chain_.qpos_adr(i)] - q_final_[i]));
  r.push_back(qerr);
  double f = 0;
  for (int a = 0; a < model_->nu; ++a) f = std::max(f, std::abs(d->actuator_force[a]));
  r.push_back(f);
  r.push_back(static_cast<double>(std::count(failed_.begin(), failed_.end(), 1)));
  for (int i = 0; i < n; ++i) r.push_back(d->ctrl[actuator_[i]]);
  for (int i = 0; i < n; ++i) r.push_back(d->qpos[chain_.qpos_adr(i)]);
  for (int i = 0; i < n; ++i) r.push_back(d->actuator_force[actuator_[i]]);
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
  rec.end_time = std::round(data_->time * 1e9) * 1e-9;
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
    blend_.q0 = Command(t);
    blend_.q1 = q;
    blend_.t0 = t;
    blend_.duration = std::max(sim_.move_time, model_->opt.timestep);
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
  const double dt = model_->opt.timestep;
  std::vector<double> q_start = Command(t);
  const TipMoveResult mv = scheme_->MoveTip(q_final_, result_.base, tt.pos, tt.has_approach ? &tt.approach : nullptr);
  double duration = sim_.move_time;
  if (k + 1 < sim_.tip_targets.size()) duration = std::min(duration, sim_.tip_targets[k + 1].time - t);
  duration = std::max(duration, dt);
  blend_.t0 = t;
  blend_.duration = duration;
  blend_.q0 = std::move(q_start);
  blend_.q1 = mv.q;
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

SimLog Simulation::Run(const FrameCallback& on_frame, double frame_dt, const RowCallback& on_row) {
  if (ran_) throw std::logic_error("Simulation::Run: may be called once");
  ran_ = true;
  using Clock = std::chrono::steady_clock;
  mjModel* m = model_.get();
  mjData* d = data_.get();
  const int n = chain_.joints();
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
  size_t next_tip = 0, next_fault = 0;
  bool logged_last = true;
  while (d->time < sim_.duration - 0.5 * dt) {
    while (next_tip < sim_.tip_targets.size() && d->time >= sim_.tip_targets[next_tip].time - 0.5 * dt)
      StartTipMove(next_tip++);
    while (next_fault < sim_.faults.size() && d->time >= sim_.faults[next_fault].time - 0.5 * dt)
      ApplyFault(next_fault++);
    const std::vector<double> u = Command(d->time);
    for (int i = 0; i < n; ++i) d->ctrl[actuator_[i]] = u[i];
    // injected faults of this step
    if (nan_ctrl_module_ >= 0)
      for (int i = nan_ctrl_module_ * nm_; i < (nan_ctrl_module_ + 1) * nm_; ++i) d->ctrl[actuator_[i]] = NAN;
    if (nan_state_module_ >= 0)
      for (int i = nan_state_module_ * nm_; i < (nan_state_module_ + 1) * nm_; ++i) d->qvel[chain_.dof_adr(i)] = NAN;
    nan_ctrl_module_ = nan_state_module_ = -1;
    const int bad_before = BadStateWarnings(d);
    const double t_step = d->time;
    mj_step1(m, d);
    if (sim_.gravity_compensation) mju_copy(d->qfrc_applied, d->qfrc_bias, m->nv);
    mj_step2(m, d);
    ++log.steps;
    bool finite = std::isfinite(d->time);
    for (int k = 0; k < m->nq && finite; ++k) finite = std::isfinite(d->qpos[k]);
    for (int k = 0; k < m->nv && finite; ++k) finite = std::isfinite(d->qvel[k]);
    if (!finite || BadStateWarnings(d) > bad_before) {
      log.diverged = true;
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s at t = %.6g s (step %ld)",
                    !finite ? "non-finite state"
                    : d->warning[mjWARN_BADQACC].number > 0 ? "MuJoCo warning BADQACC (bad acceleration)"
                                                             : "MuJoCo warning BADQPOS/BADQVEL",
                    t_step + dt, log.steps);
      log.divergence = buf;
      log.sim_time = t_step + dt;  // MuJoCo may have reset the state (and the time)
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
  if (!log.diverged) log.sim_time = d->time;
  for (int w = 0; w < mjNWARNING; ++w) log.warnings[w] = d->warning[w].number;
  log.tip_moves = tip_moves_;
  log.faults = faults_;
  for (int j = 0; j < modules_; ++j)
    if (failed_[j]) log.failed_modules.push_back(j + 1);
  return log;
}

}  // namespace hyperfit
