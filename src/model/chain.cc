#include "hyperfit/model/chain.h"

#include <cmath>
#include <stdexcept>

namespace hyperfit {
namespace {

std::string BodyName(const mjModel* m, int b) {
  const char* n = mj_id2name(m, mjOBJ_BODY, b);
  return n && *n ? std::string("body '") + n + "'" : "body #" + std::to_string(b);
}

std::string JointName(const mjModel* m, int j) {
  const char* n = mj_id2name(m, mjOBJ_JOINT, j);
  return n && *n ? n : "#" + std::to_string(j);
}

Pose BodyPose(const mjModel* m, int b) { return Pose::FromPosQuat(m->body_pos + 3 * b, m->body_quat + 4 * b); }

const char* JointTypeName(int type) {
  switch (type) {
    case mjJNT_FREE: return "free";
    case mjJNT_BALL: return "ball";
    case mjJNT_SLIDE: return "slide";
    default: return "hinge";
  }
}

[[noreturn]] void Fail(const std::string& source, const std::string& what) {
  throw std::runtime_error(source + ": " + what);
}

Eigen::Vector3d JointAxis(const mjModel* m, int j) {
  return Eigen::Vector3d(m->jnt_axis[3 * j], m->jnt_axis[3 * j + 1], m->jnt_axis[3 * j + 2]).normalized();
}

// joint j must be limited, with a non-empty range
void CheckRange(const mjModel* m, int j, const std::string& source) {
  if (!m->jnt_limited[j])
    Fail(source, std::string("joint '") + JointName(m, j) + "' has no limits (set limited=\"true\" and a range)");
  if (!(m->jnt_range[2 * j] < m->jnt_range[2 * j + 1]))
    Fail(source, std::string("joint '") + JointName(m, j) + "' has an empty range");
}

// the jointed bodies, in tree order; each must hold exactly one hinge, except one insertion
// carriage before the first hinge (`carriage`: its body, or -1; checked by CarriageFrame: an
// ancestor of the first hinge)
std::vector<int> JointedBodies(const mjModel* m, const std::string& source, int* carriage) {
  std::vector<int> bodies;
  *carriage = -1;
  for (int b = 1; b < m->nbody; ++b) {
    if (m->body_jntnum[b] == 0) continue;
    if (m->body_jntnum[b] > 1)
      Fail(source, BodyName(m, b) + " has " + std::to_string(m->body_jntnum[b]) +
                       " joints; a serial chain needs one hinge per body");
    const int j = m->body_jntadr[b];
    if (m->jnt_type[j] == mjJNT_SLIDE && bodies.empty()) {
      if (*carriage >= 0)
        Fail(source, std::string("joints '") + JointName(m, m->body_jntadr[*carriage]) + "' and '" + JointName(m, j) +
                         "' are both slide joints; at most one slide joint (the insertion) may carry the chain");
      *carriage = b;
      continue;
    }
    if (m->jnt_type[j] != mjJNT_HINGE)
      Fail(source, std::string("joint '") + JointName(m, j) + "' is a " + JointTypeName(m->jnt_type[j]) +
                       " joint; only hinge joints are supported" +
                       (m->jnt_type[j] == mjJNT_SLIDE
                            ? " (a slide joint only as the insertion: on a jointless ancestor of the first hinge's body)"
                            : ""));
    bodies.push_back(b);
  }
  if (bodies.empty())  // a slide joint carrying no chain is just a slide joint
    Fail(source, std::string("joint '") + JointName(m, m->body_jntadr[*carriage]) +
                     "' is a slide joint; only hinge joints are supported");
  return bodies;
}

// the nearest jointed ancestor of body b (0: the world) and b's pose in it
int JointedAncestor(const mjModel* m, int b, Pose* X_AB) {
  Pose X = BodyPose(m, b);
  int a = m->body_parentid[b];
  while (a != 0 && m->body_jntnum[a] == 0) {
    X = BodyPose(m, a) * X;
    a = m->body_parentid[a];
  }
  *X_AB = X;
  return a;
}

// the carriage's world pose at insertion 0 (slide qpos 0: its body pose moved by -ref along the
// axis); the first hinge must hang under it through jointless bodies (and it under the world the
// same way: any jointed body above it would come first in tree order, and was rejected)
Pose CarriageFrame(const mjModel* m, const std::string& source, int carriage, int first) {
  const int js = m->body_jntadr[carriage];
  Pose X_AC;
  JointedAncestor(m, carriage, &X_AC);
  Pose X_CR;
  if (JointedAncestor(m, first, &X_CR) != carriage)
    Fail(source, std::string("slide joint '") + JointName(m, js) + "' is not on an ancestor of the first hinge's body (" +
                     BodyName(m, first) + "); a slide joint is accepted only as the insertion carrying the chain");
  CheckRange(m, js, source);
  return X_AC * Pose::Translation(-m->qpos0[m->jnt_qposadr[js]] * JointAxis(m, js));
}

// each jointed body's pose in the previous one (the first's: in the carriage or the world); the
// nearest jointed ancestor of each must be the previous one (no branches)
std::vector<Pose> ParentToBody(const mjModel* m, const std::string& source, const std::vector<int>& bodies,
                               int carriage) {
  std::vector<Pose> parent_to_body(bodies.size());
  for (size_t i = 0; i < bodies.size(); ++i) {
    const int expected = i == 0 ? (carriage >= 0 ? carriage : 0) : bodies[i - 1];
    const int a = JointedAncestor(m, bodies[i], &parent_to_body[i]);
    if (a != expected) {
      Fail(source, i == 0 ? BodyName(m, bodies[i]) + " is under jointed " + BodyName(m, a) + " out of chain order"
                          : "the chain branches: " + BodyName(m, bodies[i]) + " hangs from " +
                                (a == 0 ? std::string("the world") : BodyName(m, a)) + ", not from " +
                                BodyName(m, bodies[i - 1]));
    }
  }
  return parent_to_body;
}

// the tip site (`tip`: its id) and its pose in the last jointed body: on that body or on a
// jointless body fixed to it
Pose TipPose(const mjModel* m, const std::string& source, int last, int* tip) {
  *tip = mj_name2id(m, mjOBJ_SITE, "tip");
  if (*tip < 0) Fail(source, "no site named 'tip' (the chain's distal end)");
  Pose X_tip = Pose::FromPosQuat(m->site_pos + 3 * *tip, m->site_quat + 4 * *tip);
  int b = m->site_bodyid[*tip];
  while (b != 0 && b != last && m->body_jntnum[b] == 0) {
    X_tip = BodyPose(m, b) * X_tip;
    b = m->body_parentid[b];
  }
  if (b != last) Fail(source, "site 'tip' is not on the last link (" + BodyName(m, last) + ")");
  return X_tip;
}

}  // namespace

Chain Chain::FromModel(const mjModel* m, const std::string& source) {
  if (m->njnt < 1) Fail(source, "model has no joints; hyperfit needs a serial chain of hinge joints");
  int carriage = -1;
  const std::vector<int> bodies = JointedBodies(m, source, &carriage);
  const Pose X_WC = carriage >= 0 ? CarriageFrame(m, source, carriage, bodies[0]) : Pose();
  const std::vector<Pose> parent_to_body = ParentToBody(m, source, bodies, carriage);
  int tip = -1;
  const Pose X_tip = TipPose(m, source, bodies.back(), &tip);

  Chain c;
  const int n = static_cast<int>(bodies.size());
  for (int i = 0; i < n; ++i) {
    const int j = m->body_jntadr[bodies[i]];
    CheckRange(m, j, source);
    c.axis_.push_back(JointAxis(m, j));
    c.anchor_.emplace_back(m->jnt_pos[3 * j], m->jnt_pos[3 * j + 1], m->jnt_pos[3 * j + 2]);
    c.lower_.push_back(m->jnt_range[2 * j]);
    c.upper_.push_back(m->jnt_range[2 * j + 1]);
    c.qpos_adr_.push_back(m->jnt_qposadr[j]);
    c.dof_adr_.push_back(m->jnt_dofadr[j]);
    c.body_.push_back(bodies[i]);
    c.name_.push_back(JointName(m, j));
  }
  // E_{-1} = root body * Trans(a_0);  L_i = Trans(-a_i) * (body i -> body i+1) * Trans(a_{i+1})
  // parent_to_body[0] is the root body in the carriage frame when there is one
  c.model_base_ = carriage >= 0 ? X_WC * parent_to_body[0] : parent_to_body[0];
  if (carriage >= 0) {
    const int js = m->body_jntadr[carriage];
    c.insertion_joint_ = js;
    c.insertion_qpos_adr_ = m->jnt_qposadr[js];
    c.insertion_dof_adr_ = m->jnt_dofadr[js];
    c.insertion_body_ = carriage;
    c.insertion_axis_ = JointAxis(m, js);
    c.insertion_frame_ = X_WC;
    c.insertion_lower_ = m->jnt_range[2 * js];
    c.insertion_upper_ = m->jnt_range[2 * js + 1];
  }
  c.root_offset_ = Pose::Translation(c.anchor_[0]);
  for (int i = 0; i < n; ++i) {
    const Pose next = i + 1 < n ? parent_to_body[i + 1] * Pose::Translation(c.anchor_[i + 1]) : X_tip;
    c.link_.push_back(Pose::Translation(-c.anchor_[i]) * next);
  }
  c.root_body_ = bodies[0];
  c.tip_site_ = tip;
  return c;
}

Chain Chain::FromParts(std::vector<Eigen::Vector3d> axes, std::vector<Pose> links, std::vector<double> lower,
                       std::vector<double> upper) {
  const size_t n = axes.size();
  if (links.size() != n || lower.size() != n || upper.size() != n)
    throw std::invalid_argument("Chain::FromParts: axes, links and limits differ in count");
  for (size_t i = 0; i < n; ++i) {
    if (!axes[i].allFinite() || std::abs(axes[i].norm() - 1) > 1e-9)
      throw std::invalid_argument("Chain::FromParts: axis " + std::to_string(i) + " is not a unit vector");
    if (!(lower[i] < upper[i]) || !std::isfinite(lower[i]) || !std::isfinite(upper[i]))
      throw std::invalid_argument("Chain::FromParts: joint " + std::to_string(i) + " has an empty range");
    if (!links[i].p.allFinite() || !links[i].R.allFinite())
      throw std::invalid_argument("Chain::FromParts: link " + std::to_string(i) + " is not finite");
  }
  Chain c;
  c.axis_ = std::move(axes);
  c.link_ = std::move(links);
  c.lower_ = std::move(lower);
  c.upper_ = std::move(upper);
  c.anchor_.assign(n, Eigen::Vector3d::Zero());
  c.qpos_adr_.assign(n, -1);
  c.dof_adr_.assign(n, -1);
  c.body_.assign(n, -1);
  c.name_.assign(n, std::string());
  return c;
}

Chain Chain::Sub(int first, int count) const {
  if (first < 0 || count < 1 || first + count > joints())
    throw std::out_of_range("Chain::Sub: joints [" + std::to_string(first) + ", " +
                            std::to_string(first + count) + ") outside the chain");
  Chain s;
  auto slice = [&](const auto& v) { return std::decay_t<decltype(v)>(v.begin() + first, v.begin() + first + count); };
  s.axis_ = slice(axis_);
  s.anchor_ = slice(anchor_);
  s.link_ = slice(link_);
  s.lower_ = slice(lower_);
  s.upper_ = slice(upper_);
  s.qpos_adr_ = slice(qpos_adr_);
  s.dof_adr_ = slice(dof_adr_);
  s.body_ = slice(body_);
  s.name_ = slice(name_);
  return s;  // base: identity root offset, i.e. the module's own frame E_{first-1}
}

Chain Chain::Concat(const Chain& a, const Chain& b) {
  Chain c;
  auto join = [](auto& out, const auto& x, const auto& y) {
    out = x;
    out.insert(out.end(), y.begin(), y.end());
  };
  join(c.axis_, a.axis_, b.axis_);
  join(c.anchor_, a.anchor_, b.anchor_);
  join(c.link_, a.link_, b.link_);
  join(c.lower_, a.lower_, b.lower_);
  join(c.upper_, a.upper_, b.upper_);
  join(c.name_, a.name_, b.name_);
  const int n = a.joints() + b.joints();
  c.qpos_adr_.assign(n, -1);
  c.dof_adr_.assign(n, -1);
  c.body_.assign(n, -1);
  c.root_offset_ = a.root_offset_;
  c.model_base_ = a.model_base_;
  return c;
}

Pose Chain::BaseAtInsertion(const Pose& X_WB0, double s) const {
  if (insertion_joint_ < 0) return X_WB0;
  return Pose::Translation(s * (insertion_frame_.R * insertion_axis_)) * X_WB0;
}

double Chain::length() const {
  double l = 0.0;
  for (int i = 0; i < joints(); ++i) l += link_length(i);
  return l;
}

int Chain::JointsCovering(double arc) const {
  int j = 0;
  for (double l = 0; j < joints() && l + 0.5 * link_length(j) <= arc;) l += link_length(j++);
  return j;
}

void ForwardKinematics(const Chain& chain, const Pose& X_RB, const double* q, ChainData* data) {
  data->frames[0] = X_RB * chain.root_offset();
  ForwardKinematicsFrom(chain, q, 0, chain.joints(), data);
}

void ForwardKinematicsFrom(const Chain& chain, const double* q, int first, int last, ChainData* data) {
  std::vector<Pose>& f = data->frames;
  for (int i = first; i < last; ++i) {
    const Pose& L = chain.link(i);
    const Eigen::Matrix3d R = f[i].R * AxisRotation(chain.axis(i), q[i]);
    f[i + 1].R.noalias() = R * L.R;
    f[i + 1].p = f[i].p + R * L.p;
  }
}

void PointJacobian(const Chain& chain, const ChainData& data, int c, Eigen::Ref<Eigen::MatrixXd> J) {
  const std::vector<Pose>& f = data.frames;
  const Eigen::Vector3d& p = f[c + 1].p;
  J.setZero();
  for (int j = 0; j <= c; ++j) {
    const Eigen::Vector3d w = f[j].R * chain.axis(j);
    J.col(j) = w.cross(p - f[j].p);
  }
}

void FrameJacobian(const Chain& chain, const ChainData& data, int c, Eigen::Ref<Eigen::MatrixXd> J) {
  const std::vector<Pose>& f = data.frames;
  const Eigen::Vector3d& p = f[c + 1].p;
  J.setZero();
  for (int j = 0; j <= c; ++j) {
    const Eigen::Vector3d w = f[j].R * chain.axis(j);
    J.block<3, 1>(0, j) = w.cross(p - f[j].p);
    J.block<3, 1>(3, j) = w;
  }
}

}  // namespace hyperfit
