#include "scheme/module_controller.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/QR>

namespace hf {
namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

double ShapeCost(const Chain& chain, const Backbone& curve, const double* q, ChainData* data, bool include_end,
                 int last) {
  return ShapeCost(chain, Pose(), curve, 0, last, q, data, include_end);
}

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

ModuleSolution ModuleController::Solve(const ModuleTask& task) {
  const auto t0 = std::chrono::steady_clock::now();
  const Chain& chain = task.chain;
  const int n = chain.joints();
  ModuleSolution sol;
  sol.index = task.index;
  sol.q_fit.setZero(n);
  sol.q.setZero(n);
  if (task.inject_fault) throw std::runtime_error("injected fault in module " + std::to_string(task.index + 1));
  if (task.kind == ModuleKind::kUncontrolled) {
    sol.status = SolveStatus::kNotRun;
    sol.message = "beyond the curve: held straight";
    return sol;
  }
  ChainData data(chain);

  // 1. bracketing + grid fit (Eqs. 2-3); a planned module takes the planner's coarse fit and
  // starts from its tested configuration, which reaches the end frame
  const bool planned = task.fit && task.kind == ModuleKind::kFull && task.q_fit_seed.size() == n && task.q_seed.size() == n;
  if (planned) {
    sol.q_fit = task.q_fit_seed;
  } else if (task.fit) {
    const auto tf = std::chrono::steady_clock::now();
    // a partial segment: fit the links it covers, the rest stay straight
    const int joints_to_fit = task.kind == ModuleKind::kPartial ? chain.JointsCovering(task.segment.length()) : n;
    const FitStats fs = fitter_.Fit(chain, task.segment, task.fit_params, sol.q_fit.data(), joints_to_fit,
                                    task.kind == ModuleKind::kFull && task.wln ? &task.target : nullptr);
    sol.fit_cost = fs.cost;
    sol.fit_evaluations = fs.evaluations;
    sol.fit_seconds = Seconds(tf);
  } else if (task.q_start.size() == n) {
    sol.q_fit = task.q_start;
  }
  sol.q = planned ? task.q_seed : sol.q_fit;
  sol.shape_cost_fit = ShapeCost(chain, task.segment, sol.q_fit.data(), &data, task.kind == ModuleKind::kPartial);
  if (planned) sol.fit_cost = sol.shape_cost_fit;

  if (task.kind == ModuleKind::kPartial || !task.wln) {
    sol.shape_cost = sol.shape_cost_fit;
    // report how far the end is from the target even when not enforced
    ForwardKinematics(chain, Pose(), sol.q.data(), &data);
    sol.pos_error = (data.frames[n].p - task.target.p).norm();
    sol.rot_error = RotationAngle(data.frames[n].R, task.target.R);
    sol.status = task.kind == ModuleKind::kPartial ? SolveStatus::kNotRun
                 : (sol.pos_error <= task.wln_params.tol_pos && sol.rot_error <= task.wln_params.tol_rot)
                     ? SolveStatus::kConverged
                     : SolveStatus::kNotRun;
    if (task.kind == ModuleKind::kPartial) sol.message = "curve ends inside the module: fitted, end unconstrained";
    sol.seconds = Seconds(t0);
    return sol;
  }

  // 2. weighted least norm from the fitted angles (Eqs. 4-8)
  {
    const auto tw = std::chrono::steady_clock::now();
    WlnSolver wln(chain);
    WlnResult r = wln.Solve(chain, task.target, task.wln_params, sol.q_fit.data(), sol.q.data());
    if (r.status != SolveStatus::kConverged && task.q_seed.size() == n && !planned) {
      // the planner reached this end from another start: try from there
      ModuleVector q = task.q_seed;
      const WlnResult s = wln.Solve(chain, task.target, task.wln_params, sol.q_fit.data(), q.data());
      if (s.status == SolveStatus::kConverged) {
        r = s;
        sol.q = q;
      }
    }
    sol.wln_status = r.status;
    sol.wln_iterations = r.iterations;
    sol.pos_error = r.pos_error;
    sol.rot_error = r.rot_error;
    sol.wln_seconds = Seconds(tw);
  }

  // 3. shape refinement in the null space of the end constraints
  if (task.refine && task.refine_params.iterations > 0 && n > 6) {
    const auto tr = std::chrono::steady_clock::now();
    const bool position_only = sol.wln_status != SolveStatus::kConverged;
    sol.refine_iterations = Refine(task, position_only, sol.q.data());
    WlnSolver wln(chain);
    WlnResult r = wln.Solve(chain, task.target, task.wln_params, sol.q.data(), sol.q.data(),
                            position_only ? TaskMode::kPosition : TaskMode::kPose);
    if (position_only && r.status == SolveStatus::kConverged) {
      // the position is met; the orientation stays as the refinement left it
      ForwardKinematics(chain, Pose(), sol.q.data(), &data);
      r.rot_error = RotationAngle(task.target.R, data.frames[n].R);
      r.status = r.rot_error <= task.wln_params.tol_rot ? SolveStatus::kConverged : SolveStatus::kUnreachable;
    }
    sol.wln_iterations += r.iterations;
    sol.pos_error = r.pos_error;
    sol.rot_error = r.rot_error;
    sol.wln_status = r.status;
    sol.refine_seconds = Seconds(tr);
  }
  Conclude(task, &sol, &data);
  if (!task.defer_starts) ExtraStarts(task, &sol);
  sol.seconds = Seconds(t0);
  return sol;
}

void ModuleController::Conclude(const ModuleTask& task, ModuleSolution* sol, ChainData* data) {
  sol->status = sol->wln_status;
  sol->shape_cost = ShapeCost(task.chain, task.segment, sol->q.data(), data);
  sol->message.clear();
  if (sol->status != SolveStatus::kConverged) {
    sol->message = std::string("end constraints ") + ToString(sol->status) + ": position error " +
                   std::to_string(sol->pos_error) + ", orientation error " + std::to_string(sol->rot_error) + " rad";
  }
}

bool ModuleController::NeedsStarts(const ModuleTask& task, const ModuleSolution& sol) {
  if (task.kind != ModuleKind::kFull || !task.wln || !task.refine || task.refine_params.iterations <= 0 ||
      task.chain.joints() <= 6 || sol.status == SolveStatus::kFailed)
    return false;
  if (task.refine_params.starts <= 0 && !(task.refine_params.seed_start && task.q_seed.size() == task.chain.joints()))
    return false;
  const double best = sol.wln_status == SolveStatus::kConverged ? sol.shape_cost : INFINITY;
  return !(best <= task.refine_params.starts_above * sol.shape_cost_fit);
}

void ModuleController::ExtraStarts(const ModuleTask& task, ModuleSolution* out) {
  if (!NeedsStarts(task, *out)) return;  // (its workspaces are not free)
  const auto tr = std::chrono::steady_clock::now();
  const Chain& chain = task.chain;
  const int n = chain.joints();
  ModuleSolution& sol = *out;
  ChainData data(chain);
  WlnSolver wln(chain);
  double best = sol.wln_status == SolveStatus::kConverged ? sol.shape_cost : INFINITY;  // (Conclude's)
  // more starts, only when the shape is well above the unconstrained fit's: the junction
  // planner's configuration (which reaches the end), then random ones (deterministic per
  // module: half anywhere in the limits, half near straight); each is put on the end
  // constraints by WLN, refined start_iterations and kept if its shape is the best so far
  bool from_start = false;  // the best so far came from one of these starts
  auto try_start = [&](ModuleVector q) {
    WlnResult s = wln.Solve(chain, task.target, task.wln_params, q.data(), q.data());
    sol.wln_iterations += s.iterations;
    if (s.status != SolveStatus::kConverged) return;
    sol.refine_iterations += Refine(task, false, q.data(), std::min(task.refine_params.iterations, task.refine_params.start_iterations));
    s = wln.Solve(chain, task.target, task.wln_params, q.data(), q.data());
    sol.wln_iterations += s.iterations;
    if (s.status != SolveStatus::kConverged) return;
    const double c = ShapeCost(chain, task.segment, q.data(), &data);
    if (c < best) {
      best = c;
      from_start = true;
      sol.q = q;
      sol.pos_error = s.pos_error;
      sol.rot_error = s.rot_error;
      sol.wln_status = s.status;
    }
  };
  if (task.refine_params.seed_start && task.q_seed.size() == n) try_start(task.q_seed);
  std::seed_seq seq{0x68667374u, static_cast<unsigned>(task.index)};  // not BoundShape's stream
  std::mt19937 rng(seq);
  for (int k = 0; k < task.refine_params.starts; ++k) {
    // none when the shape already is, and enough once a start has brought it, within
    // starts_above of the fit's
    if (best <= task.refine_params.starts_above * sol.shape_cost_fit) break;
    ModuleVector q(n);
    const double scale = k % 2 ? 1.0 : 0.3;
    for (int i = 0; i < n; ++i) q(i) = scale * std::uniform_real_distribution<double>(chain.lower(i), chain.upper(i))(rng);
    try_start(q);
  }
  if (from_start && task.refine_params.start_iterations < task.refine_params.iterations) {
    // the winner gets the rest of the refinement
    ModuleVector q = sol.q;
    sol.refine_iterations += Refine(task, false, q.data(), task.refine_params.iterations - task.refine_params.start_iterations,
                                    task.refine_params.finish_min_gain);
    const WlnResult s = wln.Solve(chain, task.target, task.wln_params, q.data(), q.data());
    if (s.status == SolveStatus::kConverged && ShapeCost(chain, task.segment, q.data(), &data) <= best) {
      sol.q = q;
      sol.pos_error = s.pos_error;
      sol.rot_error = s.rot_error;
    }
  }
  sol.refine_seconds += Seconds(tr);
  sol.seconds += Seconds(tr);
  Conclude(task, &sol, &data);
}

int ModuleController::Refine(const ModuleTask& task, bool position_only, double* q, int iterations, double min_gain) {
  if (iterations < 0) iterations = task.refine_params.iterations;
  const Chain& chain = task.chain;
  const Backbone& curve = task.segment;
  const int n = chain.joints();
  const int links = n - 1;  // the last link end is fixed by the end constraint
  // an unreachable end frame: keep the position exact and weigh the orientation error into the
  // cost as the displacement it causes one link further on
  const int extra = position_only ? 3 : 0;
  const double w_rot = task.refine_params.orientation_weight * chain.link_length(n - 1);
  const int rows = position_only ? 3 : 6;
  using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3 * kMaxModuleJoints + 3, kMaxModuleJoints>;
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3 * kMaxModuleJoints + 3, 1>;
  using Sq = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxModuleJoints, kMaxModuleJoints>;
  ChainData data(chain);
  WlnSolver wln(chain);
  WlnParams wp = task.wln_params;
  wp.max_iterations = 30;
  const TaskMode mode = position_only ? TaskMode::kPosition : TaskMode::kPose;
  Mat A(3 * links + extra, n), Jp(3, n);
  Vec r(3 * links + extra);
  ModuleJacobian J6(6, n);
  ModuleVector qn(n), dq(n);
  int hint[kMaxModuleJoints];
  std::fill(hint, hint + n, 0);
  const int win = task.refine_params.search_window;

  // cost with nearest points searched near the previous ones
  auto evaluate = [&](const double* qq, bool fill) {
    ForwardKinematics(chain, Pose(), qq, &data);
    double cost = 0;
    for (int c = 0; c < links; ++c) {
      const Eigen::Vector3d& p = data.frames[c + 1].p;
      const NearestPoint np = win > 0 ? curve.Nearest(p, hint[c] - win, hint[c] + win) : curve.Nearest(p);
      cost += np.distance * np.distance;
      if (fill) {
        hint[c] = np.segment;
        r.segment<3>(3 * c) = p - np.point;
        PointJacobian(chain, data, c, Jp);
        A.middleRows<3>(3 * c) = Jp;
      }
    }
    if (position_only || fill) FrameJacobian(chain, data, n - 1, J6);
    if (position_only) {
      const Eigen::Vector3d eo = OrientationError(task.target.R, data.frames[n].R);
      cost += w_rot * w_rot * eo.squaredNorm();
      if (fill) {
        r.tail<3>() = -w_rot * eo;
        A.bottomRows<3>() = w_rot * J6.bottomRows<3>();
      }
    }
    return cost;
  };
  // seed the search hints with a full search
  ForwardKinematics(chain, Pose(), q, &data);
  for (int c = 0; c < links; ++c) hint[c] = curve.Nearest(data.frames[c + 1].p).segment;

  // the end errors a refined configuration must not exceed
  const WlnResult base = wln.Solve(chain, task.target, wp, q, q, mode);
  double cost = evaluate(q, true);
  int it = 0;
  for (; it < iterations; ++it) {
    const Pose& E = data.frames[n];
    Eigen::Matrix<double, 6, 1> e6;
    e6.head<3>() = task.target.p - E.p;
    e6.tail<3>() = OrientationError(task.target.R, E.R);
    const auto J = J6.topRows(rows);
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
    H.diagonal().array() += task.refine_params.damping;
    const ModuleVector g = AQ2.transpose() * (r + A * dq0);
    const ModuleVector z = -H.ldlt().solve(g);
    dq = dq0 + Q2 * z;
    if (!dq.allFinite()) break;
    // line search; each trial is projected back onto the constraints by WLN
    bool accepted = false;
    double gain = 0;
    for (double alpha = 1.0; alpha >= 0.124; alpha *= 0.5) {
      for (int i = 0; i < n; ++i) qn(i) = std::clamp(q[i] + alpha * dq(i), chain.lower(i), chain.upper(i));
      const WlnResult wr = wln.Solve(chain, task.target, wp, qn.data(), qn.data(), mode);
      const bool ends_ok = wr.status == SolveStatus::kConverged ||
                           (wr.pos_error <= base.pos_error * (1 + 1e-6) + 1e-12 &&
                            wr.rot_error <= base.rot_error * (1 + 1e-6) + 1e-12);
      if (!ends_ok) continue;
      const double c_new = evaluate(qn.data(), false);
      if (c_new < cost - 1e-12 * std::max(1.0, cost)) {
        std::copy(qn.data(), qn.data() + n, q);
        gain = (cost - c_new) / std::max(cost, 1e-300);
        cost = evaluate(q, true);
        accepted = true;
        break;
      }
    }
    if (!accepted) break;
    if (gain < min_gain) {
      ++it;
      break;
    }
  }
  return it;
}

}  // namespace hf
