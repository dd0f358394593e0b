#include "hyperfit/scheme/wholebody/shooting.h"

#include <algorithm>
#include <cmath>

namespace hyperfit::wholebody {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

constexpr double kBoundTolerance = 1e-12;  // a joint this near a limit is at it (rad)

// the projector across the curve at its nearest point (the identity at the curve's ends, where
// the distance is to the end point itself)
Eigen::Matrix3d Across(const Backbone& curve, const NearestPoint& np) {
  Eigen::Matrix3d N = Eigen::Matrix3d::Identity();
  if (np.arc > 0 && np.arc < curve.length()) {
    const Eigen::Vector3d t = (curve.point(np.segment + 1) - curve.point(np.segment)).normalized();
    N -= t * t.transpose();
  }
  return N;
}

// the tip's offset from the smooth curve through the points (found from the polyline's nearest
// point np) and the projector across that curve there (the identity at the curve's ends)
void TipOffset(const Backbone& curve, const Eigen::Vector3d& p, const NearestPoint& np, Eigen::Vector3d* d,
               Eigen::Matrix3d* N) {
  const SmoothPoint sp = curve.NearestSmooth(p, np);
  *d = p - sp.point;
  *N = Eigen::Matrix3d::Identity();
  if (!sp.end) *N -= sp.tangent * sp.tangent.transpose();
}

}  // namespace

Pose Retract(const Pose& X, const NodeVector& xi) {
  const Eigen::Vector3d w = xi.tail<3>();
  const double angle = w.norm();
  Pose Y;
  Y.R = angle > 0 ? Eigen::Matrix3d(X.R * AxisRotation(w / angle, angle)) : X.R;
  Y.p = X.p + X.R * xi.head<3>();
  return Y;
}

NodeVector Difference(const Pose& X, const Pose& Y) {
  NodeVector d;
  d.head<3>() = X.R.transpose() * (Y.p - X.p);
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(X.R.transpose() * Y.R));
  d.tail<3>() = aa.angle() * aa.axis();
  return d;
}

ShootingModule::ShootingModule(ShootingTask task)
    : task_(std::move(task)), data_(task_.chain), J_(6, task_.chain.joints()), Jp_(3, task_.chain.joints()) {}

void ShootingModule::InitNear(const Backbone& curve, int from, ShootingState* s) {
  ForwardKinematics(task_.chain, s->start, s->q.data(), &data_);
  int prev = std::clamp(from, 0, curve.size() - 2);
  for (int i = 0; i < task_.active; ++i) {
    // a link end lies within twice its length (along the curve) of the one before it
    const double reach = 2 * task_.chain.link_length(i) + curve.max_spacing();
    const int hi = std::min(curve.size() - 1, curve.IndexAtArc(curve.arc(prev) + reach) + 1);
    prev = curve.Nearest(data_.frames[i + 1].p, prev, hi).segment;
    s->near[i] = prev;
  }
}

void ShootingModule::Residuals(const Backbone& curve, ShootingState* s, ModuleModel* m, bool jacobians) {
  const int a = task_.active, nv = 6 + a;
  ForwardKinematics(task_.chain, s->start, s->q.data(), &data_);
  m->cost = m->shape = 0;
  if (jacobians) {
    m->H.setZero(nv, nv);
    m->b.setZero(nv);
  }
  const int last = curve.size() - 1;
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxModuleVars> row(3, nv);
  for (int i = 0; i < a; ++i) {
    const Eigen::Vector3d& p = data_.frames[i + 1].p;
    const NearestPoint np = curve.NearestFrom(p, s->near[i], 0, last);
    s->near[i] = np.segment;
    // the distance across the curve; at its ends, to the end point itself. The tip's to the
    // smooth curve through the points: where it ends up, exactly on the curve
    const bool tip = task_.last && i == a - 1;
    Eigen::Vector3d d = p - np.point;
    Eigen::Matrix3d N = Across(curve, np);
    if (tip) TipOffset(curve, p, np, &d, &N);
    const double w = tip ? task_.tip_scale : 1.0;
    const Eigen::Vector3d r = w * (N * d);
    m->shape += d.squaredNorm();
    m->cost += 0.5 * r.squaredNorm();
    if (tip) m->tip_distance = d.norm();
    if (!jacobians) continue;
    // d p / d(start perturbation) = [R, -R [p_local]x]; d p / dq: the point Jacobian
    PointJacobian(task_.chain, data_, i, Jp_);
    const Eigen::Vector3d p_local = s->start.R.transpose() * (p - s->start.p);
    row.leftCols<3>() = w * N * s->start.R;
    row.middleCols<3>(3) = -w * N * s->start.R * Skew(p_local);
    row.rightCols(a) = w * N * Jp_.leftCols(a);
    m->H.selfadjointView<Eigen::Upper>().rankUpdate(row.transpose());
    m->b.noalias() += row.transpose() * r;
  }
  if (jacobians) m->H.triangularView<Eigen::StrictlyLower>() = m->H.transpose();
  if (s->proximal > 0) {
    const ModuleVector dq = s->q.head(a) - s->q_prev.head(a);
    m->cost += 0.5 * s->proximal * dq.squaredNorm();
    if (jacobians) {
      m->H.bottomRightCorner(a, a).diagonal().array() += s->proximal;
      m->b.tail(a) += s->proximal * dq;
    }
  }
}

void ShootingModule::PlaceTip(const Backbone& curve, double tolerance, ShootingState* s) {
  constexpr int kSteps = 20;  // Newton steps: the tip starts within the weight's reach of the curve
  const int a = task_.active;
  for (int it = 0; it < kSteps; ++it) {
    ForwardKinematics(task_.chain, s->start, s->q.data(), &data_);
    const Eigen::Vector3d& p = data_.frames[a].p;
    const NearestPoint np = curve.NearestFrom(p, s->near[a - 1], 0, curve.size() - 1);
    s->near[a - 1] = np.segment;
    Eigen::Vector3d d;
    Eigen::Matrix3d N;
    TipOffset(curve, p, np, &d, &N);
    if (d.norm() <= tolerance) return;
    PointJacobian(task_.chain, data_, a - 1, Jp_);
    Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxModuleJoints> NJ = N * Jp_.leftCols(a);
    for (int i = 0; i < a; ++i)
      if (s->q(i) <= task_.chain.lower(i) || s->q(i) >= task_.chain.upper(i)) NJ.col(i).setZero();
    // the least change (to first order) that puts the tip on the curve; a hair of damping for
    // the direction along the curve, which N removes
    Eigen::Matrix3d S = NJ * NJ.transpose();
    S.diagonal().array() += 1e-12 * (1 + S.trace());
    const ModuleVector dq = NJ.transpose() * S.ldlt().solve(-(N * d));
    for (int i = 0; i < a; ++i) s->q(i) = std::clamp(s->q(i) + dq(i), task_.chain.lower(i), task_.chain.upper(i));
  }
}

void ShootingModule::Evaluate(const Backbone& curve, ShootingState* s, ModuleModel* m) {
  Residuals(curve, s, m, false);
  if (!task_.last) m->gap = Difference(s->end, data_.frames.back());
}

void ShootingModule::Linearise(const Backbone& curve, ShootingState* s, ModuleModel* m) {
  Residuals(curve, s, m, true);
  if (task_.last) return;
  const int n = task_.chain.joints(), a = task_.active;
  const Pose& E = data_.frames.back();
  m->gap = Difference(s->end, E);
  // the end's own perturbation: from the start's (through the module) and from the joints
  const Pose local = s->start.Inverse() * E;
  NodeMatrix F = NodeMatrix::Zero();
  F.topLeftCorner<3, 3>() = local.R.transpose();
  F.topRightCorner<3, 3>() = -local.R.transpose() * Skew(local.p);
  F.bottomRightCorner<3, 3>() = local.R.transpose();
  FrameJacobian(task_.chain, data_, n - 1, J_);
  ModuleJacobian G(6, a);
  G.topRows<3>() = E.R.transpose() * J_.topLeftCorner(3, a);
  G.bottomRows<3>() = E.R.transpose() * J_.bottomLeftCorner(3, a);
  // ... seen from the end node: xi_next = gap + D (end's perturbation), D = X_next' E
  const Eigen::Matrix3d D = s->end.R.transpose() * E.R;
  m->F.topRows<3>() = D * F.topRows<3>();
  m->F.bottomRows<3>() = D * F.bottomRows<3>();
  m->G.resize(6, a);
  m->G.topRows<3>() = D * G.topRows<3>();
  m->G.bottomRows<3>() = D * G.bottomRows<3>();
}

namespace {

// the joints' step k and gain K of min 1/2 dq'Qqq dq + dq'(qq + Qqx xi), with an active set: a
// joint at a bound whose step would pass it is frozen (its row and column made the identity's,
// its step 0) and the system solved again
template <typename QA, typename XA, typename VA>
void ActiveSetStep(const QA& Qqq, const VA& qq, const XA& Qqx, const ShootingTask& task, const ModuleVector& q,
                   XA* K, VA* k) {
  const int a = task.active;
  bool frozen[kMaxModuleJoints] = {};
  for (int pass = 0; pass <= a; ++pass) {
    QA Qf = Qqq;
    VA qf = qq;
    XA Xf = Qqx;
    for (int i = 0; i < a; ++i) {
      if (!frozen[i]) continue;
      Qf.row(i).setZero();
      Qf.col(i).setZero();
      Qf(i, i) = 1;
      qf(i) = 0;
      Xf.row(i).setZero();
    }
    const Eigen::LLT<QA> llt(Qf);  // positive definite but for rounding (mu > 0)
    if (llt.info() == Eigen::Success) {
      *k = -llt.solve(qf);
      *K = -llt.solve(Xf);
    } else {
      const Eigen::LDLT<QA> ldlt(Qf);
      *k = -ldlt.solve(qf);
      *K = -ldlt.solve(Xf);
    }
    bool froze = false;
    for (int i = 0; i < a; ++i) {
      const bool out = (q(i) <= task.chain.lower(i) + kBoundTolerance && (*k)(i) < 0) ||
                       (q(i) >= task.chain.upper(i) - kBoundTolerance && (*k)(i) > 0);
      if (out && !frozen[i]) frozen[i] = froze = true;
    }
    if (!froze) return;
  }
}

// module j's backward step: its joints' gains and its start node's value, from the value of its
// end node (none for the last module). A: the module's joints at compile time (Dynamic: any)
template <int A>
void Backward(const ShootingTask& task, const ModuleModel& m, const ModuleVector& q, const NodeValue* end, double mu,
              ModuleStep* out) {
  constexpr int kMax = A == Eigen::Dynamic ? kMaxModuleJoints : A;
  using QA = Eigen::Matrix<double, A, A, 0, kMax, kMax>;
  using XA = Eigen::Matrix<double, A, 6, 0, kMax, 6>;
  using VA = Eigen::Matrix<double, A, 1, 0, kMax, 1>;
  using GA = Eigen::Matrix<double, 6, A, 0, 6, kMax>;
  const int a = task.active;
  NodeMatrix Qxx = m.H.topLeftCorner<6, 6>();
  XA Qqx = m.H.bottomLeftCorner(a, 6);
  QA Qqq = m.H.bottomRightCorner(a, a);
  Qqq.diagonal().array() += mu;
  NodeVector qx = m.b.head<6>();
  VA qq = m.b.tail(a);
  if (end) {
    const GA G = m.G;
    const NodeVector Pg = end->Vxx * m.gap + end->vx;
    const NodeMatrix PF = end->Vxx * m.F;
    const GA PG = end->Vxx * G;
    Qxx.noalias() += m.F.transpose() * PF;
    Qqx.noalias() += G.transpose() * PF;
    Qqq.noalias() += G.transpose() * PG;
    qx.noalias() += m.F.transpose() * Pg;
    qq.noalias() += G.transpose() * Pg;
  }
  XA K;
  VA k;
  ActiveSetStep(Qqq, qq, Qqx, task, q, &K, &k);
  out->K = K;
  out->k = k;
  out->predicted = k.dot(qq) + 0.5 * k.dot(Qqq * k);
  const NodeMatrix V = Qxx + Qqx.transpose() * K;
  out->start.Vxx = 0.5 * (V + V.transpose());
  out->start.vx = qx + Qqx.transpose() * k;
}

}  // namespace

void Condense(const ShootingTask& task, const ModuleModel& m, const ShootingState& s, const NodeValue* end, double mu,
              ModuleStep* out) {
  // the shipped modules' joints at compile time: their small products unrolled
  constexpr int kShipped = 8;
  if (task.active == kShipped)
    Backward<kShipped>(task, m, s.q, end, mu, out);
  else
    Backward<Eigen::Dynamic>(task, m, s.q, end, mu, out);
}

void Forward(const std::vector<ModuleModel>& models, RiccatiStep* step) {
  const int M = static_cast<int>(models.size());
  step->dq.resize(M);
  step->dx.resize(M);
  step->lambda.resize(M);
  step->predicted = 0;
  for (int j = M - 1; j >= 0; --j) step->predicted += step->modules[j].predicted;  // in the recursion's order
  NodeVector dx = NodeVector::Zero();
  for (int j = 0; j < M; ++j) {
    const ModuleStep& ms = step->modules[j];
    step->dx[j] = dx;
    step->dq[j] = ms.k + ms.K * dx;
    step->lambda[j] = ms.start.Vxx * dx + ms.start.vx;
    if (j + 1 < M) dx = models[j].gap + models[j].F * dx + models[j].G * step->dq[j];
  }
}

}  // namespace hyperfit::wholebody
