#include "hyperfit/io/keyframe.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <Eigen/Geometry>

namespace hyperfit {

namespace {

std::string Exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string XmlAttribute(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// Text for an XML comment: no double hyphen, no line breaks.
std::string CommentText(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  for (size_t k; (k = s.find("--")) != std::string::npos;) s.replace(k, 2, "- -");
  if (!s.empty() && s.back() == '-') s += ' ';
  return s;
}

std::string PoseText(const Pose& X) {
  const Eigen::Quaterniond q(X.R);
  return "pos " + Exact(X.p.x()) + " " + Exact(X.p.y()) + " " + Exact(X.p.z()) + ", quat " + Exact(q.w()) + " " +
         Exact(q.x()) + " " + Exact(q.y()) + " " + Exact(q.z());
}

}  // namespace

bool BaseIsModelBase(const Chain& chain, const Pose& base) {
  const Pose& m = chain.model_base();
  return (base.p - m.p).norm() <= 1e-9 * (1 + m.p.norm()) && (base.R - m.R).norm() <= 1e-9;
}

std::string KeyframeXml(const mjModel* model, const Chain& chain, const std::vector<double>& q,
                        const std::string& name, const Pose& base) {
  if (!model) throw std::invalid_argument("KeyframeXml: no model");
  if (static_cast<int>(q.size()) != chain.joints())
    throw std::invalid_argument("KeyframeXml: " + std::to_string(q.size()) + " values for a chain of " +
                                std::to_string(chain.joints()) + " joints");
  std::vector<double> qpos(model->qpos0, model->qpos0 + model->nq);
  for (int i = 0; i < chain.joints(); ++i) {
    const int a = chain.qpos_adr(i);
    if (a < 0 || a >= model->nq) throw std::invalid_argument("KeyframeXml: joint '" + chain.joint_name(i) + "' has no qpos address in the model");
    if (!std::isfinite(q[i])) throw std::invalid_argument("KeyframeXml: joint '" + chain.joint_name(i) + "': value is not finite");
    qpos[a] = q[i];
  }
  const int others = model->nq - chain.joints();
  std::string x = "<!-- " +
                  CommentText("hyperfit solve: key '" + name + "', " + std::to_string(chain.joints()) +
                              " hinge values at their qpos addresses" +
                              (others > 0 ? ", the other " + std::to_string(others) + " of nq = " +
                                                std::to_string(model->nq) + " at the model's qpos0"
                                          : " (nq = " + std::to_string(model->nq) + ")") +
                              ". Include it after the model.") +
                  " -->\n";
  if (!BaseIsModelBase(chain, base)) {
    const Pose& m = chain.model_base();
    const double angle = Eigen::AngleAxisd(m.R.transpose() * base.R).angle();
    x += "<!-- " +
         CommentText("The solve's base (" + PoseText(base) + ") is not the model's own root body pose (" +
                     PoseText(m) + "): " + Exact((base.p - m.p).norm()) + " apart, turned by " + Exact(angle) +
                     " rad. A keyframe holds joint positions only and the base is fixed, so this key shows q "
                     "at the model's base, not at the solve's.") +
         " -->\n";
  }
  x += "<mujoco>\n  <keyframe>\n    <key name=\"" + XmlAttribute(name) + "\" qpos=\"";
  for (int i = 0; i < model->nq; ++i) x += (i ? " " : "") + Exact(qpos[i]);
  x += "\"/>\n  </keyframe>\n</mujoco>\n";
  return x;
}

}  // namespace hyperfit
