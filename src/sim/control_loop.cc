#include "hyperfit/sim/control_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace hyperfit {

namespace {

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string JointName(const mjModel* m, int j) {
  const char* n = mj_id2name(m, mjOBJ_JOINT, j);
  return n && *n ? n : "joint" + std::to_string(j);
}

}  // namespace

ControllerParams ControllerOf(const ControlSpec& control, const mjModel* model, const Chain& chain) {
  ControllerParams p;
  p.period = 1 / control.rate_hz;
  p.replan_ticks = control.replan_ticks > 0 ? control.replan_ticks : DefaultReplanTicks(p.period);
  p.speed_limit = JointSpeedLimit(model, chain);
  if (control.joint_speed_limit > 0) {
    if (control.joint_speed_limit > p.speed_limit + 1e-12)
      throw std::invalid_argument("control.joint_speed_limit: " + std::to_string(control.joint_speed_limit) +
                                  " rad/s is above the model's " + std::to_string(p.speed_limit) + " rad/s");
    p.speed_limit = control.joint_speed_limit;
  }
  return p;
}

ControlLoop::ControlLoop(const mjModel* model, const Chain& chain, const Motion& motion, const SchemeResult& first,
                         Scheme* scheme, const SimSpec& sim, const ControlSpec& control, int module_joints)
    : chain_(chain), motion_(motion), scheme_(scheme), sim_(sim), control_(control), nm_(module_joints) {
  if (!model || !scheme_) throw std::invalid_argument("ControlLoop: no model or no scheme");
  const int n = chain_.joints();
  if (nm_ < 1 || n % nm_ != 0)
    throw std::invalid_argument("ControlLoop: modules of " + std::to_string(nm_) + " joints do not tile " +
                                std::to_string(n) + " joints");
  modules_ = n / nm_;
  if (static_cast<int>(first.q.size()) != n || static_cast<int>(first.modules.size()) != modules_)
    throw std::invalid_argument("ControlLoop: the first solution does not match the chain");
  if (!(sim_.duration > 0) || !(control_.rate_hz > 0))
    throw std::invalid_argument("ControlLoop: duration and control rate must be positive");
  const double steps = 1 / (control_.rate_hz * model->opt.timestep);
  if (steps < 1 - 1e-9 || std::abs(steps - std::round(steps)) > 1e-6)
    throw std::invalid_argument("control.rate_hz: " + std::to_string(control_.rate_hz) +
                                " Hz is not a whole number of the model's steps (timestep " +
                                std::to_string(model->opt.timestep) + " s)");
  sample_ = motion_.At(0);
  if (sample_.insertion != 0 && chain_.insertion_joint() < 0)
    throw std::invalid_argument("ControlLoop: the motion inserts the robot, but the model has no insertion axis");
  base0_ = first.base;
  insertion0_ = sample_.insertion;
  model_ = SimulationModel(model, chain_, base0_, sim_.gravity, "ControlLoop");
  data_.reset(mj_makeData(model_.get()));
  scratch_.reset(mj_makeData(model_.get()));
  if (!data_ || !scratch_) throw std::runtime_error("ControlLoop: cannot allocate mjData");
  state_ = RobotState(model_.get(), data_.get(), chain_, nm_);
  if (chain_.insertion_joint() >= 0 && !state_.has_insertion())
    throw std::invalid_argument("ControlLoop: the insertion axis has no actuator");
  // at rest on the first solution
  controller_ = std::make_unique<Controller>(scheme_, ControllerOf(control_, model_.get(), chain_), first);
  q_ = first.q;
  qdot_.assign(n, 0.0);
  covered0_ = first.segmentation.covered_length;
  for (int i = 0; i < n; ++i) state_.set_qpos(i, q_[i]);
  if (state_.has_insertion()) state_.set_insertion(insertion0_);
  mj_forward(model_.get(), data_.get());
}

Pose SlidBase(const Pose& base0, double insertion) {
  Pose X = base0;
  X.p += insertion * base0.R.col(0);
  return X;
}

Pose ControlLoop::BaseAt(const Motion::Sample& s) const {
  return SlidBase(base0_, s.insertion - insertion0_);  // the insertion since the first solve
}

std::vector<std::string> ControlLoop::Columns() const {
  std::vector<std::string> c{"time",          "solve_seconds",    "overrun",      "plan_seconds",
                             "warm",          "rechosen",         "plan_asked",   "plan_applied",
                             "target_speed_max", "all_met",       "kin_tip_error", "kin_shape_rms",
                             "kin_shape_max", "tip_error",        "shape_rms",    "shape_max"};
  for (int j = 1; j <= modules_; ++j) c.push_back("junction" + std::to_string(j) + "_error");
  std::vector<std::string> names;
  for (int i = 0; i < chain_.joints(); ++i) names.push_back(chain_.joint_name(i));
  if (state_.has_insertion()) names.push_back(JointName(model_.get(), chain_.insertion_joint()));
  for (const char* what : {"target_", "qpos_", "force_"})
    for (const std::string& name : names) c.push_back(what + name);
  c.insert(c.end(), extra_columns_.begin(), extra_columns_.end());
  return c;
}

void ControlLoop::AddColumns(std::vector<std::string> names, std::function<std::vector<double>()> row) {
  extra_columns_ = std::move(names);
  extra_row_ = std::move(row);
  extra_.assign(extra_columns_.size(), 0.0);
}

void ControlLoop::Tick(double t) {
  const double insertion_before = sample_.insertion;
  sample_ = motion_.At(t);
  const Pose base = BaseAt(sample_);
  // the tip follows its path with the last module only; the body holds (paper section 2.4)
  const ControlStep& step = sample_.has_tip ? controller_->TickTip(sample_.tip, base)
                                            : controller_->Tick(sample_.curve, base);
  if (extra_row_) {
    extra_ = extra_row_();
    extra_.resize(extra_columns_.size(), 0.0);
  }
  overrun_ = step.tick_seconds > 1 / control_.rate_hz;
  overruns_ += overrun_;
  cold_on_tick_ += step.cold_on_tick && t > 0;
  SetTargets(step, (sample_.insertion - insertion_before) * control_.rate_hz);
}

void ControlLoop::SetTargets(const ControlStep& step, double insertion_rate) {
  // the targets' accelerations over the tick: the inertial feed-forward
  std::vector<double> acc(step.qdot.size());
  for (size_t i = 0; i < acc.size(); ++i) acc[i] = (step.qdot[i] - qdot_[i]) * control_.rate_hz;
  const double insertion_acc = (insertion_rate - insertion_rate_) * control_.rate_hz;
  state_.SetInertialFeedForward(scratch_.get(), step.q, acc, sample_.insertion, insertion_acc);
  qdot_ = step.qdot;
  insertion_rate_ = insertion_rate;
  q_ = step.q;
  for (int i = 0; i < chain_.joints(); ++i) {
    state_.set_command(i, q_[i]);
    state_.set_rate(i, step.qdot[i]);
  }
  if (!state_.has_insertion()) return;
  state_.set_insertion_command(sample_.insertion);
  state_.set_insertion_rate(insertion_rate);
}

std::vector<double> ControlLoop::Row() const {
  const int n = chain_.joints();
  std::vector<double> r;
  const ControlStep& step = controller_->step();
  const SchemeResult& result = controller_->solution();
  r.push_back(state_.LogTime());
  r.push_back(step.tick_seconds);
  r.push_back(overrun_);
  r.push_back(step.plan_seconds);
  r.push_back(!sample_.has_tip && result.warm);
  r.push_back(!sample_.has_tip && result.rechosen);
  r.push_back(step.plan_asked);
  r.push_back(step.plan_applied);
  r.push_back(step.target_speed_max);
  // the kinematic solution against the curve (a tip path: against its tip target)
  ChainData kin(chain_);
  const Pose base = BaseAt(sample_);
  ForwardKinematics(chain_, base, q_.data(), &kin);
  const Backbone& curve = sample_.curve;
  // a tip path's last module leaves the curve for the tip (paper section 2.4): the shape is the
  // body's that holds it
  const int links = sample_.has_tip ? (modules_ - 1) * nm_ : std::min(n, result.segmentation.controlled() * nm_);
  const double covered = sample_.has_tip ? covered0_ : result.segmentation.covered_length;
  const CurveDistances k = DistancesToCurve(curve, covered, links, [&](int c) { return kin.frames[c + 1].p; });
  if (sample_.has_tip) {
    // the solution's tip (the targets follow it at the servos' bandwidth)
    ChainData solved(chain_);
    ForwardKinematics(chain_, base, result.q.data(), &solved);
    const double e = (solved.frames[n].p - sample_.tip).norm();
    r.push_back(e <= 1e-6);
    r.push_back(e);
  } else {
    r.push_back(result.all_met);
    r.push_back(result.tip_error);
  }
  r.push_back(k.rms);
  r.push_back(k.max);
  // the simulated robot against its kinematic solution and against the curve
  r.push_back((TipPosition() - kin.frames[n].p).norm());
  const CurveDistances s = DistancesToCurve(curve, covered, links, [&](int c) { return state_.LinkEnd(c); });
  r.push_back(s.rms);
  r.push_back(s.max);
  for (int j = 0; j < modules_; ++j)
    r.push_back(sample_.has_tip || j >= static_cast<int>(result.modules.size()) ? 0.0
                                                                                : result.modules[j].junction_pos_error);
  // every joint's target, position and force (the servo's and the fed-forward one)
  const bool ins = state_.has_insertion();
  for (int i = 0; i < n; ++i) r.push_back(q_[i]);
  if (ins) r.push_back(state_.insertion_command());
  for (int i = 0; i < n; ++i) r.push_back(state_.qpos(i));
  if (ins) r.push_back(state_.insertion());
  for (int i = 0; i < n; ++i) r.push_back(state_.force(i) + state_.applied_force(i));
  if (ins) r.push_back(state_.insertion_force());
  r.insert(r.end(), extra_.begin(), extra_.end());
  return r;
}

bool ControlLoop::StepTick(int steps, double t, SimLog* log) {
  const double dt = model_->opt.timestep;
  for (int k = 0; k < steps; ++k) {
    // the servo drive interpolates: between ticks its position command moves at the target rate
    for (int i = 0; i < chain_.joints(); ++i) state_.set_command(i, q_[i] + qdot_[i] * k * dt);
    const StepHealth health = state_.Step(sim_.gravity_compensation);
    ++log->steps;
    if (health == StepHealth::kOk) continue;
    char buf[120];
    std::snprintf(buf, sizeof buf, "%s at t = %.6g s (step %ld)",
                  health == StepHealth::kNonFinite ? "non-finite state" : "MuJoCo warning BADQPOS/BADQVEL/BADQACC",
                  t + (k + 1) * dt, log->steps);
    log->diverged = true;
    log->divergence = buf;
    log->sim_time = t + (k + 1) * dt;
    return false;
  }
  return true;
}

SimLog ControlLoop::Run(const FrameCallback& on_frame, double frame_dt) {
  if (ran_) throw std::logic_error("ControlLoop::Run: may be called once");
  ran_ = true;
  const double dt = model_->opt.timestep;
  const int steps = std::max(1, static_cast<int>(std::lround(1 / (control_.rate_hz * dt))));
  SimLog log;
  log.columns = Columns();
  const auto start = std::chrono::steady_clock::now();
  double callback_seconds = 0;
  int frame = 0;
  for (long tick = 0;; ++tick) {
    const double t = tick * steps * dt;
    if (t > sim_.duration + 0.5 * dt) break;
    try {
      Tick(t);
    } catch (const ModuleControllerLost& e) {
      log.stopped = e.what();  // the ticks so far stay in the log
      log.sim_time = data_->time;
      break;
    }
    if (tick == 0) {  // at rest on the first tick's solution
      for (int i = 0; i < chain_.joints(); ++i) state_.set_qpos(i, q_[i]);
      if (state_.has_insertion()) state_.set_insertion(sample_.insertion);
    }
    mj_forward(model_.get(), data_.get());
    log.rows.push_back(Row());
    if (on_frame && frame_dt > 0 && t >= frame * frame_dt - 0.5 * dt) {
      const auto a = std::chrono::steady_clock::now();
      on_frame(*this, t);
      callback_seconds += Since(a);
      ++frame;
    }
    if (t + 0.5 * dt >= sim_.duration || !StepTick(steps, t, &log)) break;
  }
  log.step_seconds = Since(start) - callback_seconds;
  if (!log.diverged) log.sim_time = data_->time;
  state_.WarningCounts(log.warnings);
  return log;
}

}  // namespace hyperfit
