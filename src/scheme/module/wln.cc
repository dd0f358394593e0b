#include "hyperfit/scheme/module/wln.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/QR>

namespace hyperfit {
namespace {

constexpr double kLambda0 = 1e-3;         // initial Levenberg-Marquardt damping (bounded step)
constexpr double kPriorityWeight = 1e-3;  // orientation weight of the position-first pass that
                                          // follows an unreachable pose: the junction stays on
                                          // the curve, the orientation as close as it can be

}  // namespace

void WlnSolver::Evaluate(const Chain& chain, const Pose& target, TaskMode mode, double rot_weight, const double* q,
                         bool jacobian) {
  const int n = chain.joints();
  ForwardKinematics(chain, Pose(), q, &data_);
  evaluations_ += n;
  const Pose& E = data_.frames[n];
  const Eigen::Vector3d ep = target.p - E.p;
  pos_err_ = ep.norm();
  const int rows = mode == TaskMode::kPose ? 6 : mode == TaskMode::kPositionAxis ? 5 : 3;
  e_.resize(rows);
  e_.head<3>() = ep;
  // basis of the plane normal to the desired approach axis (kPositionAxis)
  const Eigen::Vector3d xd = target.R.col(0);
  const Eigen::Vector3d b1 = xd.unitOrthogonal(), b2 = xd.cross(b1);
  if (mode == TaskMode::kPose) {
    const Eigen::Vector3d eo = OrientationError(target.R, E.R);
    rot_err_ = RotationAngle(target.R, E.R);
    e_.tail<3>() = rot_weight * eo;
  } else if (mode == TaskMode::kPositionAxis) {
    const Eigen::Vector3d x = E.R.col(0);
    const Eigen::Vector3d ea = x.cross(xd);  // rotation turning x onto xd (small angles)
    rot_err_ = std::atan2(ea.norm(), x.dot(xd));
    e_(3) = rot_weight * b1.dot(ea);
    e_(4) = rot_weight * b2.dot(ea);
  } else {
    rot_err_ = 0.0;
  }
  if (jacobian) Jacobian(chain, target, mode, rot_weight);
}

void WlnSolver::Jacobian(const Chain& chain, const Pose& target, TaskMode mode, double rot_weight) {
  // task Jacobian at the configuration of the last forward kinematics (data_)
  const int n = chain.joints();
  const int rows = mode == TaskMode::kPose ? 6 : mode == TaskMode::kPositionAxis ? 5 : 3;
  const Eigen::Vector3d xd = target.R.col(0);
  const Eigen::Vector3d b1 = xd.unitOrthogonal(), b2 = xd.cross(b1);
  J6_.resize(6, n);
  FrameJacobian(chain, data_, n - 1, J6_);
  J_.resize(rows, n);
  J_.topRows<3>() = J6_.topRows<3>();
  if (mode == TaskMode::kPose) {
    J_.bottomRows<3>() = rot_weight * J6_.bottomRows<3>();
  } else if (mode == TaskMode::kPositionAxis) {
    J_.row(3) = rot_weight * b1.transpose() * J6_.bottomRows<3>();
    J_.row(4) = rot_weight * b2.transpose() * J6_.bottomRows<3>();
  }
}

void WlnSolver::Weights(const Chain& chain, const WlnParams& params, const double* q_fit, const double* q) {
  // Eq. 7 with Eq. 8 as written, dH/dq_i = (q_i - q_i,fit)^2: w_i = 1 + |dH/dq_i| while
  // |dH/dq_i| grows, else 1
  const int n = chain.joints();
  for (int i = 0; i < n; ++i) {
    const double d = q[i] - q_fit[i];
    const double dh = d * d;
    const double w = !params.weighted ? 1.0 : (dh - dh_prev_(i) >= 0.0) ? 1.0 + dh : 1.0;
    winv_(i) = 1.0 / w;
    dh_prev_(i) = dh;
  }
}

WlnResult WlnSolver::Solve(const Chain& chain, const Pose& target, const WlnParams& params, const double* q_fit,
                           double* q, TaskMode mode) {
  const int n = chain.joints();
  winv_.setOnes(n);
  dh_prev_.setZero(n);
  dq_.setZero(n);
  qc_.setZero(n);
  evaluations_ = 0;
  WlnResult r;
  if (!params.bounded) {
    r = Literal(chain, target, params, q_fit, q, mode);
  } else {
    r = Bounded(chain, target, params, q_fit, q, mode, 1.0);
    // (a reachability test, which may give up, needs no second pass)
    if (r.status == SolveStatus::kUnreachable && mode != TaskMode::kPosition && params.give_up_iteration == 0 &&
        r.pos_error > params.tol_pos) {
      // position first: the junction stays on the curve, orientation as close as it can be
      dh_prev_.setZero(n);
      WlnResult p = Bounded(chain, target, params, q_fit, q, mode, kPriorityWeight);
      p.iterations += r.iterations;
      p.singular = p.singular || r.singular;
      if (p.status == SolveStatus::kConverged) p.status = SolveStatus::kUnreachable;
      r = p;
    }
  }
  r.evaluations = evaluations_;
  return r;
}

WlnResult WlnSolver::Bounded(const Chain& chain, const Pose& target, const WlnParams& params, const double* q_fit,
                             double* q, TaskMode mode, double rot_weight) {
  const int n = chain.joints();
  WlnResult res;
  for (int i = 0; i < n; ++i) q[i] = std::clamp(q[i], chain.lower(i), chain.upper(i));
  Evaluate(chain, target, mode, rot_weight, q, true);
  double f = e_.squaredNorm();
  double lambda2 = kLambda0;
  int stall = 0;
  const double tol_rot = rot_weight < 1.0 ? INFINITY : params.tol_rot;  // position-first pass
  for (res.iterations = 0; res.iterations < params.max_iterations; ++res.iterations) {
    if (pos_err_ <= params.tol_pos && rot_err_ <= tol_rot) {
      res.status = SolveStatus::kConverged;
      break;
    }
    // (the position-first pass leaves the orientation unmet: only its position counts)
    if (res.iterations == params.give_up_iteration && res.iterations > 0 &&
        std::max(pos_err_, rot_weight < 1.0 ? 0.0 : rot_err_) > params.give_up_error) {
      res.status = SolveStatus::kUnreachable;
      break;
    }
    Weights(chain, params, q_fit, q);
    if (!ActiveSetStep(chain, q, lambda2)) res.singular = true;
    Accept(chain, target, mode, rot_weight, q, &f, &lambda2, &stall);
    if (stall >= 12 || lambda2 > 1e10) {
      res.status = SolveStatus::kUnreachable;
      ++res.iterations;
      break;
    }
  }
  if (res.status == SolveStatus::kNotRun) {
    res.status = (pos_err_ <= params.tol_pos && rot_err_ <= tol_rot) ? SolveStatus::kConverged
                                                                   : SolveStatus::kMaxIterations;
  }
  // report the unweighted errors
  Evaluate(chain, target, mode, 1.0, q, false);
  res.pos_error = pos_err_;
  res.rot_error = rot_err_;
  return res;
}

bool WlnSolver::ActiveSetStep(const Chain& chain, const double* q, double lambda2) {
  const int n = chain.joints();
  bool free_joint[kMaxModuleJoints];
  // active set: joints that would cross a limit go onto it and leave the step
  std::fill(free_joint, free_joint + n, true);
  dq_.setZero(n);
  const int rows = static_cast<int>(e_.size());
  for (int pass = 0; pass <= n; ++pass) {
    TaskVector rhs = e_;
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6> M(rows, rows);
    M.setIdentity();
    M *= lambda2;
    for (int i = 0; i < n; ++i) {
      if (free_joint[i]) {
        M.noalias() += winv_(i) * J_.col(i) * J_.col(i).transpose();
      } else {
        rhs.noalias() -= J_.col(i) * dq_(i);
      }
    }
    Eigen::LDLT<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>> ldlt(M);
    const TaskVector y = ldlt.solve(rhs);
    if (!y.allFinite()) return false;
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      if (!free_joint[i]) continue;
      dq_(i) = winv_(i) * J_.col(i).dot(y);
      const double next = q[i] + dq_(i);
      if (next > chain.upper(i) || next < chain.lower(i)) {
        free_joint[i] = false;
        dq_(i) = std::clamp(next, chain.lower(i), chain.upper(i)) - q[i];
        changed = true;
      }
    }
    if (!changed) break;
  }
  return true;
}

void WlnSolver::Accept(const Chain& chain, const Pose& target, TaskMode mode, double rot_weight, double* q, double* f,
                       double* lambda2, int* stall) {
  const int n = chain.joints();
  for (int i = 0; i < n; ++i) qc_(i) = std::clamp(q[i] + dq_(i), chain.lower(i), chain.upper(i));
  // accept only an improving step (Levenberg-Marquardt)
  const double pos_before = pos_err_, rot_before = rot_err_;
  const TaskVector e_before = e_;  // J_ is kept: a rejected step restores both for free
  Evaluate(chain, target, mode, rot_weight, qc_.data(), false);
  const double f_new = e_.squaredNorm();
  if (f_new < *f) {
    const double gain = (*f - f_new) / std::max(*f, 1e-300);
    std::copy(qc_.data(), qc_.data() + n, q);
    *f = f_new;
    *lambda2 = std::max(*lambda2 * 0.1, 1e-14);
    *stall = gain < 1e-9 ? *stall + 1 : 0;
    Jacobian(chain, target, mode, rot_weight);  // data_ holds the kinematics of q = qc_
  } else {
    *lambda2 *= 10.0;
    ++*stall;
    pos_err_ = pos_before;
    rot_err_ = rot_before;
    e_ = e_before;
  }
}

WlnResult WlnSolver::Literal(const Chain& chain, const Pose& target, const WlnParams& params, const double* q_fit,
                             double* q, TaskMode mode) {
  const int n = chain.joints();
  WlnResult res;
  Evaluate(chain, target, mode, 1.0, q, true);
  for (res.iterations = 0; res.iterations < params.max_iterations; ++res.iterations) {
    if (pos_err_ <= params.tol_pos && rot_err_ <= params.tol_rot) {
      res.status = SolveStatus::kConverged;
      break;
    }
    Weights(chain, params, q_fit, q);
    // Eq. 5: dq = W^-1 J^T (J W^-1 J^T)^-1 dX, then clamp to the limits
    const TaskJacobian JW = J_ * winv_.asDiagonal();
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6> M = JW * J_.transpose();
    Eigen::LDLT<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>> ldlt(M);
    TaskVector y = ldlt.solve(e_);
    if (ldlt.info() != Eigen::Success || !y.allFinite() || ldlt.rcond() < 1e-14) {
      res.singular = true;
      y = M.completeOrthogonalDecomposition().solve(e_);
      if (!y.allFinite()) break;
    }
    dq_ = JW.transpose() * y;
    for (int i = 0; i < n; ++i) q[i] = std::clamp(q[i] + dq_(i), chain.lower(i), chain.upper(i));
    Evaluate(chain, target, mode, 1.0, q, true);
  }
  res.status = (pos_err_ <= params.tol_pos && rot_err_ <= params.tol_rot) ? SolveStatus::kConverged
                                                                         : SolveStatus::kMaxIterations;
  res.pos_error = pos_err_;
  res.rot_error = rot_err_;
  return res;
}

}  // namespace hyperfit
