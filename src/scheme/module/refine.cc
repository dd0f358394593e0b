#include "hyperfit/scheme/module/refine.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/QR>

namespace hyperfit {
namespace {

constexpr double kDamping = 1e-4;           // Levenberg damping of the shape Hessian
constexpr int kSearchWindow = 60;           // nearest points searched +- this many curve points
constexpr double kOrientationWeight = 1.0;  // unreachable end frame: its orientation error
                                            // weighs as lengths of the module's last link
constexpr int kProjectIterations = 30;      // WLN iterations putting a trial back on the constraints

}  // namespace

double ShapeCost(const Chain& chain, const Pose& base, const Backbone& curve, int first, int last, const double* q,
                 ChainData* data, bool include_end) {
  ForwardKinematics(chain, base, q, data);
  const int n = chain.joints() - (include_end ? 0 : 1);
  double cost = 0;
  for (int c = 0; c < n; ++c) {
    const double d = curve.Nearest(data->frames[c + 1].p, first, last).distance;
    cost += d * d;
  }
  return cost;
}

NearestPoint Refiner::Near(const SegmentView& segment, const Eigen::Vector3d& p, int hint) const {
  const Backbone& curve = segment.curve;
  if (walk_) return curve.NearestFrom(p, hint, segment.first, segment.last);
  return curve.Nearest(p, std::max(segment.first, hint - kSearchWindow), std::min(segment.last, hint + kSearchWindow));
}

void Refiner::SearchNear(const SegmentView& segment, const ModuleVector& arcs) {
  walk_ = true;
  hints_ = static_cast<int>(arcs.size());
  const double s0 = segment.curve.arc(segment.first);
  for (int c = 0; c < hints_; ++c)
    hint_[c] = std::clamp(segment.curve.IndexAtArc(s0 + arcs(c)), segment.first, segment.last);
}

double Refiner::Cost(const Chain& chain, const SegmentView& segment, const double* q) {
  const int links = chain.joints() - 1;
  if (hints_ != links) return segment.Cost(chain, q, &data_);
  ForwardKinematics(chain, segment.base, q, &data_);
  double cost = 0;
  for (int c = 0; c < links; ++c) {
    const NearestPoint np = Near(segment, data_.frames[c + 1].p, hint_[c]);
    hint_[c] = np.segment;
    cost += np.distance * np.distance;
  }
  return cost;
}

void Refiner::Locate(const Chain& chain, const SegmentView& segment, const double* q) {
  hints_ = chain.joints() - 1;
  ForwardKinematics(chain, Pose(), q, &data_);
  evaluations_ += chain.joints();
  for (int c = 0; c < hints_; ++c)
    hint_[c] = segment.curve.Nearest(segment.base * data_.frames[c + 1].p, segment.first, segment.last).segment;
}

ModuleVector Refiner::NearArcs(const SegmentView& segment) const {
  ModuleVector arcs(hints_);
  for (int c = 0; c < hints_; ++c) arcs(c) = segment.curve.arc(hint_[c]) - segment.curve.arc(segment.first);
  return arcs;
}

// One Run's problem: the end constraints kept, the shape residuals and their Jacobians, in
// workspaces sized for the largest module.
struct Refiner::Problem {
  using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3 * kMaxModuleJoints + 3, kMaxModuleJoints>;
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3 * kMaxModuleJoints + 3, 1>;
  using Sq = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxModuleJoints, kMaxModuleJoints>;

  Problem(Refiner& refiner, const Chain& chain, const SegmentView& segment, const Pose& target, TaskMode mode);
  // the cost of qq, its nearest points searched near the previous ones; `fill`: also the
  // residuals (in the base frame) and Jacobians of a step from qq, and the hints moved
  double Evaluate(const double* qq, bool fill);
  // the step from the last filled configuration: the minimum-norm correction of the end error
  // plus the damped shape step in the null space of the end Jacobian
  ModuleVector Step();
  // trials along dq from q, each put back on the constraints by WLN and kept to the end errors
  // of `base`; the first that lowers `cost` replaces q (true, `gain`: its relative gain)
  bool LineSearch(const WlnParams& wp, const WlnResult& base, const ModuleVector& dq, double cost, double* q,
                  double* gain);

  Refiner& self;
  const Chain& chain;
  const SegmentView& segment;
  const Pose& target;
  TaskMode mode;
  int n, links, rows;
  bool position_only;  // an unreachable end frame (kPosition): the position exact, the
                       // orientation weighed
  double w_rot;
  Mat A, Jp;  // the shape residuals' Jacobian, one link end's
  Vec r;
  ModuleJacobian J6;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, kMaxModuleJoints> Jc;
  // the plane normal to the end frame's x axis (kPositionAxis: the axis error's two components)
  Eigen::Vector3d xd, b1, b2;
  ModuleVector qn;
};

Refiner::Problem::Problem(Refiner& refiner, const Chain& chain, const SegmentView& segment, const Pose& target,
                          TaskMode mode)
    : self(refiner),
      chain(chain),
      segment(segment),
      target(target),
      mode(mode),
      n(chain.joints()),
      links(n - 1),  // the last link end is fixed by the end constraint
      rows(mode == TaskMode::kPose ? 6 : mode == TaskMode::kPositionAxis ? 5 : 3),
      position_only(mode == TaskMode::kPosition),
      w_rot(kOrientationWeight * chain.link_length(n - 1)),
      A(3 * links + (position_only ? 3 : 0), n),
      Jp(3, n),
      r(3 * links + (position_only ? 3 : 0)),
      J6(6, n),
      Jc(rows, n),
      xd(target.R.col(0)),
      b1(xd.unitOrthogonal()),
      b2(xd.cross(b1)),
      qn(n) {}

double Refiner::Problem::Evaluate(const double* qq, bool fill) {
  const Pose& X = segment.base;
  ForwardKinematics(chain, Pose(), qq, &self.data_);
  self.evaluations_ += n;
  double cost = 0;
  for (int c = 0; c < links; ++c) {
    const Eigen::Vector3d p = X * self.data_.frames[c + 1].p;  // where the curve is
    const NearestPoint np = self.Near(segment, p, self.hint_[c]);
    cost += np.distance * np.distance;
    if (fill) {
      self.hint_[c] = np.segment;
      r.segment<3>(3 * c) = X.R.transpose() * (p - np.point);
      PointJacobian(chain, self.data_, c, Jp);
      A.middleRows<3>(3 * c) = Jp;
    }
  }
  if (position_only || fill) FrameJacobian(chain, self.data_, n - 1, J6);
  if (position_only) {
    const Eigen::Vector3d eo = OrientationError(target.R, self.data_.frames[n].R);
    cost += w_rot * w_rot * eo.squaredNorm();
    if (fill) {
      r.tail<3>() = -w_rot * eo;
      A.bottomRows<3>() = w_rot * J6.bottomRows<3>();
    }
  }
  return cost;
}

ModuleVector Refiner::Problem::Step() {
  const Pose& E = self.data_.frames[n];
  // the end constraints' error and Jacobian
  Eigen::Matrix<double, 6, 1> e6;
  e6.head<3>() = target.p - E.p;
  Jc.topRows(3) = J6.topRows(3);
  if (mode == TaskMode::kPose) {
    e6.tail<3>() = OrientationError(target.R, E.R);
    Jc.bottomRows(3) = J6.bottomRows(3);
  } else if (mode == TaskMode::kPositionAxis) {
    const Eigen::Vector3d ea = E.R.col(0).cross(xd);
    e6(3) = b1.dot(ea);
    e6(4) = b2.dot(ea);
    Jc.row(3) = b1.transpose() * J6.bottomRows<3>();
    Jc.row(4) = b2.transpose() * J6.bottomRows<3>();
  }
  const auto& J = Jc;
  const auto e = e6.head(rows);
  // null space of J from the QR of J^T: J^T = Q [R; 0]
  Eigen::HouseholderQR<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxModuleJoints, 6>> qr(J.transpose());
  const Sq Q = qr.householderQ();
  const auto Q1 = Q.leftCols(rows);
  const auto Q2 = Q.rightCols(n - rows);
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6> R =
      qr.matrixQR().topRows(rows).template triangularView<Eigen::Upper>();
  // minimum-norm correction of the end error: J dq0 = e
  const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1> y = R.transpose().template triangularView<Eigen::Lower>().solve(e);
  const ModuleVector dq0 = Q1 * y;
  // shape step in the null space: min |r + A (dq0 + Q2 z)|^2 + mu |z|^2
  const Mat AQ2 = A * Q2;
  Sq H = AQ2.transpose() * AQ2;
  H.diagonal().array() += kDamping;
  const ModuleVector g = AQ2.transpose() * (r + A * dq0);
  const ModuleVector z = -H.ldlt().solve(g);
  ModuleVector dq(n);
  dq = dq0 + Q2 * z;
  return dq;
}

bool Refiner::Problem::LineSearch(const WlnParams& wp, const WlnResult& base, const ModuleVector& dq, double cost,
                                  double* q, double* gain) {
  for (double alpha = 1.0; alpha >= 0.124; alpha *= 0.5) {
    for (int i = 0; i < n; ++i) qn(i) = std::clamp(q[i] + alpha * dq(i), chain.lower(i), chain.upper(i));
    const WlnResult wr = self.wln_.Solve(chain, target, wp, qn.data(), qn.data(), mode);
    self.evaluations_ += wr.evaluations;
    const bool ends_ok = wr.status == SolveStatus::kConverged ||
                         (wr.pos_error <= base.pos_error * (1 + 1e-6) + 1e-12 &&
                          wr.rot_error <= base.rot_error * (1 + 1e-6) + 1e-12);
    if (!ends_ok) continue;
    const double c_new = Evaluate(qn.data(), false);
    if (c_new < cost - 1e-12 * std::max(1.0, cost)) {
      std::copy(qn.data(), qn.data() + n, q);
      *gain = (cost - c_new) / std::max(cost, 1e-300);
      return true;
    }
  }
  return false;
}

int Refiner::Run(const Chain& chain, const SegmentView& segment, const Pose& target, const WlnParams& wln_params,
                 TaskMode mode, double* q, int iterations, double min_gain) {
  if (iterations <= 0 || chain.joints() <= 6) return 0;
  Problem problem(*this, chain, segment, target, mode);
  WlnParams wp = wln_params;
  wp.max_iterations = kProjectIterations;
  // the search hints: the ones given, else from a full search
  if (!walk_ || hints_ != problem.links) Locate(chain, segment, q);

  // the end errors a refined configuration must not exceed
  const WlnResult base = wln_.Solve(chain, target, wp, q, q, mode);
  evaluations_ += base.evaluations;
  double cost = problem.Evaluate(q, true);
  int it = 0;
  for (; it < iterations; ++it) {
    const ModuleVector dq = problem.Step();
    if (!dq.allFinite()) break;
    // line search; each trial is projected back onto the constraints by WLN
    double gain = 0;
    if (!problem.LineSearch(wp, base, dq, cost, q, &gain)) break;
    if (gain < min_gain) {
      ++it;
      break;
    }
    if (it + 1 < iterations) cost = problem.Evaluate(q, true);  // residuals and Jacobians for the next step
  }
  return it;
}

}  // namespace hyperfit
