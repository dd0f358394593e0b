#include "scheme/scheme.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

namespace hf {
namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The squared distances of the link ends a fit has committed to the curve, summed as
// MeasureShape sums them (the same order and values); stops the fit once `cost` <= w2 x the sum, as the final
// sum can only be larger (decision 22: the whole-robot test is then decided).
class LinkEndSum : public FitObserver {
 public:
  LinkEndSum(const Chain& chain, const Pose& X_WB, const Backbone& curve, double covered, int links, double cost,
             double w2)
      : chain_(chain), X_WB_(X_WB), curve_(curve), links_(links), cost_(cost), w2_(w2), data_(chain) {
    last_ = std::max(1, std::min(curve.size() - 1, curve.IndexAtArc(covered + 1e-12)));
  }
  bool Continue(int fitted, const double* q) override {
    ForwardKinematics(chain_, X_WB_, q, &data_);
    for (; done_ < std::min(fitted, links_); ++done_) {
      const double d = curve_.Nearest(data_.frames[done_ + 1].p, 0, last_).distance;
      sum_ += d * d;
    }
    return !(cost_ <= w2_ * sum_);
  }
  double sum() const { return sum_; }

 private:
  const Chain& chain_;
  const Pose& X_WB_;
  const Backbone& curve_;
  int links_, last_ = 1, done_ = 0;
  double cost_, w2_, sum_ = 0;
  ChainData data_;
};

int HardwareThreads() {
  const unsigned h = std::thread::hardware_concurrency();
  return h ? static_cast<int>(h) : 1;
}

}  // namespace

Scheme::Scheme(Chain chain, SchemeParams params) : chain_(std::move(chain)), params_(params) {
  const int threads = params_.threads > 0 ? params_.threads : HardwareThreads();
  pool_ = std::make_unique<ThreadPool>(threads);
  controllers_.resize(threads);
}

SchemeResult Scheme::Solve(const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous,
                           int inject_fault_module) {
  const auto t0 = std::chrono::steady_clock::now();
  SchemeResult r;
  r.method = params_.method;
  r.base = X_WB;
  const bool plan = params_.method == Method::kModular && params_.junctions.feasible;
  r.segmentation = Segment(chain_, curve, X_WB, params_, !plan);  // the planner builds the segments
  Segmentation& seg = r.segmentation;
  // the curve the planner's coarse fits and the whole-robot test's reference fit read
  const int every = ShapeEvery(curve, params_.junctions);
  Backbone thinned;
  if (plan && every > 1) thinned = curve.Thinned(every);
  if (plan) {
    r.plan = PlanJunctions(curve, params_, pool_.get(), &seg, every > 1 ? &thinned : nullptr);
    r.base = seg.frames[0] * chain_.root_offset().Inverse();  // the base roll may have turned
    if (!r.plan.planned) BuildSegments(curve, &seg);  // no plan: Eq. 1's junctions
  }
  r.segment_seconds = Seconds(t0);
  const int n = chain_.joints();
  const int m = static_cast<int>(seg.tasks.size());
  r.q.assign(n, 0.0);
  r.modules.resize(m);

  // the extra starts wait for the whole robot's shape (decision 22), unless it is not measurable
  // against the single controller's (more joints than one grid fit takes)
  const bool defer_starts = params_.method == Method::kModular && params_.refine.starts > 0 &&
                            params_.refine.starts_within > 0 && n <= kMaxModuleJoints;
  // configure the module tasks for the method
  for (ModuleTask& t : seg.tasks) {
    t.fit_params = params_.fit;
    t.wln_params = params_.wln;
    t.refine_params = params_.refine;
    t.fit = params_.method != Method::kWlnOnly;
    t.wln = params_.method != Method::kFitOnly;
    t.refine = params_.method == Method::kModular;
    if (params_.method == Method::kPaper) t.wln_params.bounded = false;
    t.q_start.setZero(t.chain.joints());
    t.inject_fault = t.index == inject_fault_module;
    t.defer_starts = defer_starts;
  }

  std::vector<ModuleSolution> sols(m);
  auto solve_one = [&](ModuleController& mc, const ModuleTask& task) {
    try {
      return mc.Solve(task);
    } catch (const std::exception& e) {
      // a failed controller: keep the module's previous target and say so
      ModuleSolution s;
      s.index = task.index;
      s.status = SolveStatus::kFailed;
      s.message = e.what();
      const int nm = task.chain.joints();
      s.q.setZero(nm);
      if (previous && static_cast<int>(previous->size()) == n)
        for (int i = 0; i < nm; ++i) s.q(i) = (*previous)[task.first_joint + i];
      s.q_fit = s.q;
      return s;
    }
  };

  const auto tm = std::chrono::steady_clock::now();
  if (params_.method == Method::kSingle) {
    // the heavy baseline: one grid fit of every joint along the whole covered curve
    r.q = FitWhole(curve, seg.frames[0]);
    for (int j = 0; j < m; ++j) {
      ModuleSolution& mj = sols[j];
      mj.index = j;
      const int nm = seg.tasks[j].chain.joints();
      mj.q = Eigen::Map<const Eigen::VectorXd>(r.q.data() + seg.tasks[j].first_joint, nm);
      mj.q_fit = mj.q;
      mj.status = SolveStatus::kNotRun;
    }
    sols[0].fit_evaluations = whole_fit_.evaluations;
    sols[0].fit_cost = whole_fit_.cost;
    sols[0].seconds = sols[0].fit_seconds = Seconds(tm);
    r.modules_seconds = Seconds(tm);
  } else {
    // module controllers: independent tasks, in parallel
    // the whole-robot test's reference (decision 22) does not depend on the modules: with more
    // than one thread it runs beside them, else only when a module asks for starts
    int links = 0;
    for (const ModuleTask& t : seg.tasks)
      if (t.kind != ModuleKind::kUncontrolled) links = t.first_joint + t.chain.joints();
    // the single controller's fit, on the curve thinned as for the planner's coarse fits (the
    // same RMS as on the full curve on the 100 study curves, at less cost); returns the sum of
    // its link ends' squared distances to the curve, and whether `cost` <= w2 x that sum was
    // decided before the fit's end (the sum is then partial)
    const double w2 = params_.refine.starts_within * params_.refine.starts_within;
    auto reference = [&](double cost, bool* partial) {
      if (every > 1 && thinned.size() == 0) thinned = curve.Thinned(every);
      LinkEndSum sum(chain_, X_WB, curve, seg.covered_length, links, cost, w2);
      const std::vector<double> whole = FitWhole(every > 1 ? thinned : curve, X_WB * chain_.root_offset(), &sum);
      *partial = whole_fit_.stopped;
      if (!*partial) sum.Continue(links, whole.data());  // the link ends of the last window
      return sum.sum();
    };
    double reference_sum = NAN;
    bool reference_partial = false;
    const bool beside = defer_starts && pool_->threads() > 1 && links > 0;
    pool_->Run(m + (beside ? 1 : 0), [&](int worker, int j) {
      if (j < m) {
        sols[j] = solve_one(controllers_[worker], seg.tasks[j]);
        return;
      }
      try {
        reference_sum = reference(INFINITY, &reference_partial);
      } catch (const std::exception&) {
        reference_sum = NAN;  // (out of memory) no reference: the starts run
      }
    });
    r.modules_seconds = Seconds(tm);
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < seg.tasks[j].chain.joints(); ++i) r.q[seg.tasks[j].first_joint + i] = sols[j].q(i);

    // the extra starts, where a module's shape is well above its fit's, but only if the whole
    // robot's shape is not already within starts_within of the single controller's: a module's
    // fit is a poor reference for what its end constraints allow, the whole robot's is the
    // issue's own (decision 22). Before the repair, which re-solves a module (starts included,
    // inside its controller) from the frame its upstream modules actually reach.
    if (defer_starts) {
      const auto ts = std::chrono::steady_clock::now();
      std::vector<int> need;
      double cost = 0;       // the modules' shape costs
      bool ends_met = true;  // every full module met its end frame (its last link end is then on
                             // the curve, and the costs leave nothing out)
      for (int j = 0; j < m; ++j) {
        const ModuleTask& t = seg.tasks[j];
        if (t.kind == ModuleKind::kUncontrolled) continue;
        if (ModuleController::NeedsStarts(t, sols[j])) need.push_back(j);
        if (t.kind == ModuleKind::kFull && sols[j].status != SolveStatus::kConverged) ends_met = false;
        cost += sols[j].shape_cost;
      }
      bool run = !need.empty();
      // a module that missed its end frame runs its starts whatever the shape (they are its
      // chance to meet it), as before this test
      if (run && ends_met && links > 0) {
        // each link end's distance to its own segment is at least its distance to the curve,
        // so this cost is at least the whole robot's
        // (serially, the reference fit stops as soon as the sum decides the test)
        if (!beside) {
          try {
            reference_sum = reference(cost, &reference_partial);
          } catch (const std::exception&) {
            reference_sum = NAN;  // (out of memory) no reference: the starts run
          }
        }
        r.reference_rms = std::sqrt(reference_sum / links);
        r.reference_partial = reference_partial;
        run = !(cost <= w2 * reference_sum);
      }
      if (run) {
        pool_->Run(static_cast<int>(need.size()), [&](int worker, int i) {
          try {
            controllers_[worker].ExtraStarts(seg.tasks[need[i]], &sols[need[i]]);
          } catch (const std::exception&) {
            // (out of memory) the module keeps the best configuration found so far: every one
            // ExtraStarts keeps meets the module's end constraints
          }
        });
        for (int j : need)
          for (int i = 0; i < seg.tasks[j].chain.joints(); ++i) r.q[seg.tasks[j].first_joint + i] = sols[j].q(i);
        r.start_modules = static_cast<int>(need.size());
      }
      r.starts_seconds = Seconds(ts);
      r.modules_seconds += r.starts_seconds;
    }

    // downstream repair: a module whose base frame was not reached is re-solved from the
    // frame actually reached (serial: it depends on the upstream result)
    if (params_.method == Method::kModular && params_.repair) {
      const auto tr = std::chrono::steady_clock::now();
      ChainData data(chain_);
      // the frame module j's base actually reaches, and whether it is off the planned one
      auto reached = [&](int j) {
        ForwardKinematics(chain_, r.base, r.q.data(), &data);
        return data.frames[seg.tasks[j].first_joint];
      };
      auto off = [&](int j, const Pose& X) {
        return (X.p - seg.frames[j].p).norm() > 10 * params_.wln.tol_pos ||
               RotationAngle(X.R, seg.frames[j].R) > 10 * params_.wln.tol_rot;
      };
      auto drifted = [&](int j) { return off(j, reached(j)); };
      auto resolve = [&](int j, double weight) {
        ModuleTask& t = seg.tasks[j];
        const Pose X = reached(j);
        // the planner's fit is from the planned base: a module whose base was not reached fits
        // its own (decision 23)
        if (off(j, X)) t.q_fit_seed.resize(0);
        RebaseTask(curve, seg, X, &t);
        t.refine_params.orientation_weight = weight;
        t.defer_starts = false;
        sols[j] = solve_one(controllers_[0], t);
        sols[j].repaired = j > 0;
        for (int i = 0; i < t.chain.joints(); ++i) r.q[t.first_joint + i] = sols[j].q(i);
      };
      int last = -1;
      for (int j = 0; j < m; ++j)
        if (seg.tasks[j].kind != ModuleKind::kUncontrolled) last = j;
      for (int j = 1; j <= last; ++j)
        if (drifted(j)) resolve(j, params_.refine.orientation_weight);
      // an unreachable end frame upstream can leave the last module out of reach: weigh the
      // upstream orientation errors more, until the last module meets its constraints
      auto tip_miss = [&] { return sols[last].pos_error + sols[last].rot_error; };
      if (last > 0 && seg.tasks[last].kind == ModuleKind::kFull && sols[last].status != SolveStatus::kConverged) {
        std::vector<double> best_q = r.q;
        std::vector<ModuleSolution> best_sols = sols;
        double best_miss = tip_miss();
        for (double w = 2 * params_.refine.orientation_weight; w <= 16 * params_.refine.orientation_weight; w *= 2) {
          int j0 = 0;
          while (j0 < last && sols[j0].status != SolveStatus::kUnreachable) ++j0;
          if (j0 >= last) break;
          for (int j = j0; j <= last; ++j) resolve(j, w);
          ++r.escalations;
          if (tip_miss() < best_miss) {
            best_miss = tip_miss();
            best_q = r.q;
            best_sols = sols;
          }
          if (sols[last].status == SolveStatus::kConverged) break;
        }
        r.q = best_q;
        sols = best_sols;
      }
      for (const ModuleSolution& s : sols) r.repaired += s.repaired ? 1 : 0;
      r.repair_seconds = Seconds(tr);
    }
  }
  for (int j = 0; j < m; ++j) {
    r.modules[j].kind = seg.tasks[j].kind;
    r.modules[j].solution = std::move(sols[j]);
  }
  r.seconds = Seconds(t0);  // the metrics below are not part of the controller's work
  Finish(curve, &r);
  return r;
}

std::vector<double> Scheme::FitWhole(const Backbone& curve, const Pose& frame0, FitObserver* observer) {
  const int n = chain_.joints();
  if (n > kMaxModuleJoints)
    throw std::invalid_argument("method single fits all " + std::to_string(n) +
                                " joints as one controller: at most " + std::to_string(kMaxModuleJoints) +
                                " joints are supported");
  const int last = std::min(curve.size() - 1, curve.IndexAtArc(chain_.length()) + 1);
  // a curve shorter than the robot: the links it covers are fitted, the rest stay straight
  const int fitted = chain_.JointsCovering(curve.arc(last) - curve.arc(0));
  std::vector<double> q(n, 0.0);
  whole_fit_ = whole_fitter_.Fit(chain_.Sub(0, n), curve, 0, last, frame0, params_.fit, q.data(), fitted, nullptr,
                                 observer);
  return q;
}

void Scheme::Finish(const Backbone& curve, SchemeResult* r) const {
  const Segmentation& seg = r->segmentation;
  const int m = static_cast<int>(r->modules.size());
  ChainData data(chain_);
  ForwardKinematics(chain_, r->base, r->q.data(), &data);
  int links = 0, last_full = -1;
  r->all_met = true;
  for (int j = 0; j < m; ++j) {
    ModuleReport& mr = r->modules[j];
    const ModuleSolution& s = mr.solution;
    r->cpu_seconds += s.seconds;
    r->max_module_seconds = std::max(r->max_module_seconds, s.seconds);
    r->fit_evaluations += s.fit_evaluations;
    r->max_module_evaluations = std::max(r->max_module_evaluations, s.fit_evaluations);
    if (mr.kind == ModuleKind::kUncontrolled) continue;
    const int end_joint = seg.tasks[j].first_joint + seg.tasks[j].chain.joints();
    const Pose& E = data.frames[end_joint];
    if (mr.kind == ModuleKind::kFull) {
      mr.junction_pos_error = (E.p - seg.frames[j + 1].p).norm();
      mr.junction_rot_error = RotationAngle(E.R, seg.frames[j + 1].R);
      mr.junction_curve_distance = curve.Nearest(E.p, 0, seg.end_index[j]).distance;
      if (mr.junction_pos_error > 1e-6 || mr.junction_rot_error > 1e-6) r->all_met = false;
      last_full = j;
      links = end_joint;
    } else {
      links = end_joint;
    }
  }
  if (last_full >= 0) {
    const int end_joint = seg.tasks[last_full].first_joint + seg.tasks[last_full].chain.joints();
    const int idx = seg.end_index[last_full];
    r->tip_error = (data.frames[end_joint].p - curve.point(idx)).norm();
    const double c = std::clamp(data.frames[end_joint].R.col(0).dot(curve.tangent(idx)), -1.0, 1.0);
    r->tip_angle_error = std::acos(c);
  } else {
    r->all_met = false;
  }
  r->shape = MeasureShape(chain_, r->base, r->q.data(), curve, seg.covered_length, links);
}

TipMoveResult Scheme::MoveTip(const std::vector<double>& q, const Pose& X_WB, const Eigen::Vector3d& tip_W,
                              const Eigen::Vector3d* approach_W) {
  const int n = chain_.joints();
  if (static_cast<int>(q.size()) != n) throw std::invalid_argument("MoveTip: q has the wrong size");
  const int nm = params_.module_joints;
  const int first = n - nm;
  const Chain module = chain_.Sub(first, nm);
  ChainData data(chain_);
  ForwardKinematics(chain_, X_WB, q.data(), &data);
  const Pose base = data.frames[first];
  const std::vector<Pose> before = data.frames;
  Pose target;
  target.p = base.Inverse() * tip_W;
  if (approach_W) target.R = MinimalRotation(Eigen::Vector3d::UnitX(), base.R.transpose() * approach_W->normalized());
  TipMoveResult out;
  out.q = q;
  ModuleVector qm(nm), qfit(nm);
  for (int i = 0; i < nm; ++i) qm(i) = qfit(i) = q[first + i];
  WlnSolver wln(module);
  out.wln = wln.Solve(module, target, params_.wln, qfit.data(), qm.data(),
                      approach_W ? TaskMode::kPositionAxis : TaskMode::kPosition);
  for (int i = 0; i < nm; ++i) out.q[first + i] = qm(i);
  ForwardKinematics(chain_, X_WB, out.q.data(), &data);
  out.tip_error = (data.frames[n].p - tip_W).norm();
  double change = 0;
  for (int i = 0; i < n; ++i) change += (out.q[i] - q[i]) * (out.q[i] - q[i]);
  out.config_change = std::sqrt(change);
  for (int c = 0; c <= first; ++c)
    out.max_body_motion = std::max(out.max_body_motion, (data.frames[c].p - before[c].p).norm());
  return out;
}

ShapeBound BoundShape(const Scheme& scheme, const Backbone& curve, const SchemeResult& r, int starts, unsigned seed) {
  ShapeBound b;
  b.starts = starts;
  b.q = r.q;
  std::vector<double> q_random = r.q;
  const Segmentation& seg = r.segmentation;
  ModuleController mc;
  std::mt19937 rng(seed);
  int links = 0;
  for (size_t j = 0; j < seg.tasks.size(); ++j) {
    ModuleTask t = seg.tasks[j];
    if (t.kind == ModuleKind::kUncontrolled) continue;
    const int n = t.chain.joints();
    links = t.first_joint + n;
    if (t.kind != ModuleKind::kFull) continue;
    ++b.modules;
    t.fit_params = scheme.params().fit;
    t.wln_params = scheme.params().wln;
    t.refine_params = scheme.params().refine;
    t.fit = false;
    t.wln = t.refine = true;
    t.inject_fault = false;
    t.q_seed.resize(0);
    t.q_fit_seed.resize(0);
    ChainData data(t.chain);
    ModuleVector own(n);
    for (int i = 0; i < n; ++i) own(i) = r.q[t.first_joint + i];
    const double own_cost = ShapeCost(t.chain, t.segment, own.data(), &data);
    b.method_cost.push_back(own_cost);
    double best = INFINITY;
    ModuleVector best_q = own;
    t.q_start.resize(n);
    for (int s = 0; s < starts; ++s) {
      // half the starts anywhere in the limits, half near the straight pose
      const double scale = s % 2 ? 1.0 : 0.3;
      for (int i = 0; i < n; ++i) {
        std::uniform_real_distribution<double> u(t.chain.lower(i), t.chain.upper(i));
        t.q_start(i) = scale * u(rng);
      }
      const ModuleSolution sol = mc.Solve(t);
      if (sol.status == SolveStatus::kConverged && sol.shape_cost < best) {
        best = sol.shape_cost;
        best_q = sol.q;
      }
    }
    b.module_cost.push_back(best);
    if (std::isfinite(best)) {
      ++b.modules_met;
      for (int i = 0; i < n; ++i) q_random[t.first_joint + i] = best_q(i);
      if (best < own_cost)
        for (int i = 0; i < n; ++i) b.q[t.first_joint + i] = best_q(i);
    }
  }
  b.shape = MeasureShape(scheme.chain(), r.base, b.q.data(), curve, seg.covered_length, links);
  b.random_shape = MeasureShape(scheme.chain(), r.base, q_random.data(), curve, seg.covered_length, links);
  return b;
}

ShapeMetrics MeasureShape(const Chain& chain, const Pose& X_WB, const double* q, const Backbone& curve, double covered,
                          int links) {
  ShapeMetrics s;
  ChainData data(chain);
  ForwardKinematics(chain, X_WB, q, &data);
  const int last = std::min(curve.size() - 1, curve.IndexAtArc(covered + 1e-12));
  double sum2 = 0, sum = 0;
  std::vector<Eigen::Vector3d> robot{data.frames[0].p};
  for (int c = 0; c < links; ++c) {
    const double d = curve.Nearest(data.frames[c + 1].p, 0, std::max(last, 1)).distance;
    sum2 += d * d;
    sum += d;
    s.max = std::max(s.max, d);
    robot.push_back(data.frames[c + 1].p);
  }
  s.points = links;
  if (links > 0) {
    s.rms = std::sqrt(sum2 / links);
    s.mean = sum / links;
    // both polylines sampled at about 0.1 link length, so the discrete distance approaches the
    // continuous Fréchet distance
    const double h = 0.1 * chain.length() / std::max(1, chain.joints()) + 1e-9;  // mean link (some are 0 long)
    std::vector<Eigen::Vector3d> dense{robot[0]}, target;
    for (size_t i = 1; i < robot.size(); ++i) {
      const int pieces = std::max(1, static_cast<int>(std::ceil((robot[i] - robot[i - 1]).norm() / h)));
      for (int k = 1; k <= pieces; ++k) dense.push_back(robot[i - 1] + (robot[i] - robot[i - 1]) * (double(k) / pieces));
    }
    const double covered_len = curve.arc(std::max(last, 1));
    const int pieces = std::max(1, static_cast<int>(std::ceil(covered_len / h)));
    for (int k = 0; k <= pieces; ++k) target.push_back(curve.PointAt(covered_len * k / pieces));
    s.frechet = DiscreteFrechet(dense, target);
  }
  return s;
}

double DiscreteFrechet(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  if (a.empty() || b.empty()) return 0.0;
  const size_t nb = b.size();
  std::vector<double> prev(nb), cur(nb);
  for (size_t i = 0; i < a.size(); ++i) {
    for (size_t j = 0; j < nb; ++j) {
      const double d = (a[i] - b[j]).norm();
      if (i == 0 && j == 0) cur[j] = d;
      else if (i == 0) cur[j] = std::max(cur[j - 1], d);
      else if (j == 0) cur[j] = std::max(prev[0], d);
      else cur[j] = std::max(std::min({prev[j], prev[j - 1], cur[j - 1]}), d);
    }
    std::swap(prev, cur);
  }
  return prev[nb - 1];
}

}  // namespace hf
