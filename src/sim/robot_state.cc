#include "hyperfit/sim/robot_state.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

namespace hyperfit {

namespace {

Eigen::Vector3d Vec(const mjtNum* p) { return Eigen::Vector3d(p[0], p[1], p[2]); }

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
    if (m->actuator_trntype[a] != mjTRN_JOINT || IsRateMotor(m, a)) continue;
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

MjModelPtr SimulationModel(const mjModel* model, const Chain& chain, const Pose& base, bool gravity,
                           const std::string& who) {
  MjModelPtr m(mj_copyModel(nullptr, model));
  if (!m) throw std::runtime_error(who + ": cannot copy the model");
  m->opt.gravity[0] = m->opt.gravity[1] = 0;
  m->opt.gravity[2] = gravity ? -9.81 : 0.0;
  PlaceBase(m.get(), chain, base);
  return m;
}

RobotState::RobotState(const mjModel* m, mjData* d, const Chain& chain, int module_joints)
    : m_(m), d_(d), tip_site_(chain.tip_site()), nm_(module_joints), modules_(chain.joints() / module_joints) {
  FindServos(m, chain, &joint_id_, &actuator_);
  for (int i = 0; i < chain.joints(); ++i) {
    qpos_adr_.push_back(chain.qpos_adr(i));
    dof_adr_.push_back(chain.dof_adr(i));
    rate_motor_.push_back(RateMotorOf(m, joint_id_[i]));
  }
  const int ij = chain.insertion_joint();
  if (ij < 0) return;
  for (int a = 0; a < m->nu && insertion_actuator_ < 0; ++a)
    if (m->actuator_trntype[a] == mjTRN_JOINT && m->actuator_trnid[2 * a] == ij && !IsRateMotor(m, a))
      insertion_actuator_ = a;
  insertion_rate_motor_ = RateMotorOf(m, ij);
  insertion_qpos_ = m->jnt_qposadr[ij];
  insertion_dof_ = m->jnt_dofadr[ij];
}

Eigen::Vector3d RobotState::JointAnchor(int i) const { return Vec(d_->xanchor + 3 * joint_id_[i]); }

Eigen::Vector3d RobotState::JointAxis(int i) const { return Vec(d_->xaxis + 3 * joint_id_[i]); }

Eigen::Vector3d RobotState::TipPosition() const { return Vec(d_->site_xpos + 3 * tip_site_); }

Eigen::Vector3d RobotState::JunctionPosition(int j) const {
  // the end of module j is the base frame of joint j*nm, whose origin is that joint's anchor
  return j >= modules_ ? TipPosition() : JointAnchor(j * nm_);
}

Eigen::Vector3d RobotState::LinkEnd(int c) const { return c + 1 < joints() ? JointAnchor(c + 1) : TipPosition(); }

void RobotState::set_rate(int i, double v) {
  if (rate_motor_[i] >= 0) d_->ctrl[rate_motor_[i]] = v;
}

void RobotState::set_insertion_rate(double v) {
  if (insertion_rate_motor_ >= 0) d_->ctrl[insertion_rate_motor_] = v;
}

double RobotState::LogTime() const { return std::round(d_->time * 1e9) * 1e-9; }

void RobotState::SetInertialFeedForward(mjData* scratch, const std::vector<double>& q,
                                        const std::vector<double>& qacc, double insertion, double insertion_acc) {
  mju_copy(scratch->qpos, d_->qpos, m_->nq);
  std::vector<double> acc(m_->nv, 0.0);
  for (size_t i = 0; i < qpos_adr_.size(); ++i) {
    scratch->qpos[qpos_adr_[i]] = q[i];
    acc[dof_adr_[i]] = qacc[i];
  }
  if (insertion_dof_ >= 0) {
    scratch->qpos[insertion_qpos_] = insertion;
    acc[insertion_dof_] = insertion_acc;
  }
  mj_fwdPosition(m_, scratch);  // the joint-space mass matrix at the targets
  feed_forward_.assign(m_->nv, 0.0);
  mj_mulM(m_, scratch, feed_forward_.data(), acc.data());
}

StepHealth RobotState::Step(bool gravity_compensation) {
  const int bad_before = BadStateWarnings(d_);
  mj_step1(m_, d_);
  if (gravity_compensation) mju_copy(d_->qfrc_applied, d_->qfrc_bias, m_->nv);
  if (!feed_forward_.empty()) {
    if (!gravity_compensation) mju_zero(d_->qfrc_applied, m_->nv);
    mju_addTo(d_->qfrc_applied, feed_forward_.data(), m_->nv);
  }
  mj_step2(m_, d_);
  bool finite = std::isfinite(d_->time);
  for (int k = 0; k < m_->nq && finite; ++k) finite = std::isfinite(d_->qpos[k]);
  for (int k = 0; k < m_->nv && finite; ++k) finite = std::isfinite(d_->qvel[k]);
  if (!finite) return StepHealth::kNonFinite;
  return BadStateWarnings(d_) > bad_before ? StepHealth::kBadWarning : StepHealth::kOk;
}

void RobotState::WarningCounts(int (&count)[mjNWARNING]) const {
  for (int w = 0; w < mjNWARNING; ++w) count[w] = d_->warning[w].number;
}

CurveDistances DistancesToCurve(const Backbone& curve, double covered, int links,
                                const std::function<Eigen::Vector3d(int)>& link_end) {
  const int last = std::max(1, std::min(curve.size() - 1, curve.IndexAtArc(covered + 1e-12)));
  CurveDistances d;
  for (int c = 0; c < links; ++c) {
    const double e = curve.Nearest(link_end(c), 0, last).distance;
    d.rms += e * e;
    d.max = std::max(d.max, e);
  }
  d.rms = links > 0 ? std::sqrt(d.rms / links) : 0.0;
  return d;
}

}  // namespace hyperfit
