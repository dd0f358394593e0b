// Weighted least norm (Eqs. 4-8) on one 8-joint module against Orocos KDL's
// ChainIkSolverPos_NR_JL + ChainIkSolverVel_wdls on the same chain (built from the same
// Chain read from the MJCF), from the same start, to the same 6-D tolerance, fixed seeds.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>

#include "common.h"
#include "hyperfit/scheme/module/wln.h"

namespace hyperfit::bench {
namespace {

constexpr int kProblems = 200;
constexpr int kMaxIter = 200;   // iteration budget of both solvers (WlnParams default)

/// The KDL chain of a hyperfit Chain: joint i turns about u_i through the origin of E_{i-1},
/// then link L_i (Segment: joint pose * f_tip).
KDL::Chain ToKdl(const Chain& c) {
  KDL::Chain k;
  for (int i = 0; i < c.joints(); ++i) {
    const Eigen::Vector3d& u = c.axis(i);
    const Pose& L = c.link(i);
    const KDL::Rotation R(L.R(0, 0), L.R(0, 1), L.R(0, 2), L.R(1, 0), L.R(1, 1), L.R(1, 2), L.R(2, 0), L.R(2, 1),
                          L.R(2, 2));
    k.addSegment(KDL::Segment(KDL::Joint(KDL::Vector::Zero(), KDL::Vector(u.x(), u.y(), u.z()), KDL::Joint::RotAxis),
                              KDL::Frame(R, KDL::Vector(L.p.x(), L.p.y(), L.p.z()))));
  }
  return k;
}

KDL::Frame ToKdl(const Pose& X) {
  return KDL::Frame(KDL::Rotation(X.R(0, 0), X.R(0, 1), X.R(0, 2), X.R(1, 0), X.R(1, 1), X.R(1, 2), X.R(2, 0),
                                  X.R(2, 1), X.R(2, 2)),
                    KDL::Vector(X.p.x(), X.p.y(), X.p.z()));
}

/// Forward kinematics that counts its calls (NR_JL calls it once per iteration, plus once).
class CountingFk : public KDL::ChainFkSolverPos {
 public:
  explicit CountingFk(const KDL::Chain& c) : inner_(c) {}
  int JntToCart(const KDL::JntArray& q, KDL::Frame& out, int seg = -1) override {
    ++calls;
    return inner_.JntToCart(q, out, seg);
  }
  int JntToCart(const KDL::JntArray& q, std::vector<KDL::Frame>& out, int seg = -1) override {
    ++calls;
    return inner_.JntToCart(q, out, seg);
  }
  void updateInternalDataStructures() override { inner_.updateInternalDataStructures(); }
  long calls = 0;

 private:
  KDL::ChainFkSolverPos_recursive inner_;
};

/// ChainIkSolverVel_wdls with Eq. 7's weights recomputed at every step from q_fit (the same rule
/// as WlnSolver with h_as_written); KDL's joint-space weight is W^-1/2. weighted = false: W = I.
class Eq7Wdls : public KDL::ChainIkSolverVel {
 public:
  Eq7Wdls(const KDL::Chain& c, bool weighted)
      : inner_(c), weighted_(weighted), n_(c.getNrOfJoints()), mq_(Eigen::MatrixXd::Identity(n_, n_)),
        dh_prev_(Eigen::VectorXd::Zero(n_)) {}
  void Reset(const double* q_fit) {
    q_fit_ = q_fit;
    dh_prev_.setZero();
  }
  int CartToJnt(const KDL::JntArray& q, const KDL::Twist& v, KDL::JntArray& qdot) override {
    if (weighted_) {
      for (int i = 0; i < n_; ++i) {
        const double d = q(i) - q_fit_[i];
        const double dh = d * d;
        const double w = dh - dh_prev_(i) >= 0.0 ? 1.0 + dh : 1.0;
        mq_(i, i) = 1.0 / std::sqrt(w);
        dh_prev_(i) = dh;
      }
      inner_.setWeightJS(mq_);
    }
    return inner_.CartToJnt(q, v, qdot);
  }
  int CartToJnt(const KDL::JntArray&, const KDL::FrameVel&, KDL::JntArrayVel&) override { return -1; }
  void updateInternalDataStructures() override { inner_.updateInternalDataStructures(); }

 private:
  KDL::ChainIkSolverVel_wdls inner_;
  bool weighted_;
  int n_;
  Eigen::MatrixXd mq_;
  Eigen::VectorXd dh_prev_;
  const double* q_fit_ = nullptr;
};

struct WlnProblem {
  ModuleVector q_fit;  // start (a perturbed solution, as a grid fit would give)
  Pose target;         // reachable: the end frame of a random configuration
};

const Chain& Module() {
  static const Chain m = Paper(2).chain.Sub(0, 8);
  return m;
}

const std::vector<WlnProblem>& Problems() {
  static const std::vector<WlnProblem> problems = [] {
    const Chain& c = Module();
    std::mt19937 rng(20240501);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    ChainData data(c);
    std::vector<WlnProblem> out;
    for (int s = 0; s < kProblems; ++s) {
      ModuleVector q(c.joints()), q0(c.joints());
      for (int i = 0; i < c.joints(); ++i) {
        q(i) = 0.8 * c.upper(i) * unit(rng);  // within 80 % of the +-70 deg limits
        q0(i) = std::clamp(q(i) + 20 * kDeg * unit(rng), c.lower(i), c.upper(i));  // +-20 deg away
      }
      ForwardKinematics(c, Pose(), q.data(), &data);
      out.push_back(WlnProblem{q0, data.frames[c.joints()]});
    }
    return out;
  }();
  return problems;
}

/// Outcome of one solve, judged identically for both solvers from the final q.
struct Outcome {
  double seconds = 0;
  int iterations = 0;
  bool success = false;
  bool reported = false;   // the solver's own verdict (converged / E_NOERROR)
  double pos_error = 0, rot_error = 0;
  double deviation = 0;  // |q - q_fit| (rad, 2-norm)
};

// tol: |position error| and orientation angle; 1e-9 is the WlnParams default
Outcome Judge(const Chain& c, const WlnProblem& p, const double* q, double seconds, int iterations, bool reported,
              double tol) {
  ChainData data(c);
  ForwardKinematics(c, Pose(), q, &data);
  const Pose& E = data.frames[c.joints()];
  Outcome o;
  o.seconds = seconds;
  o.iterations = iterations;
  o.reported = reported;
  o.pos_error = (E.p - p.target.p).norm();
  o.rot_error = RotationAngle(E.R, p.target.R);
  o.success = o.pos_error <= tol && o.rot_error <= tol;
  double d2 = 0;
  for (int i = 0; i < c.joints(); ++i) d2 += (q[i] - p.q_fit(i)) * (q[i] - p.q_fit(i));
  o.deviation = std::sqrt(d2);
  return o;
}

void Report(benchmark::State& state, std::vector<Outcome>& all, double tol) {
  std::vector<double> t;
  double succ = 0, iters = 0, dev = 0, reported = 0;
  std::vector<double> pe, re;
  for (const Outcome& o : all) {
    reported += o.reported;
    pe.push_back(o.pos_error);
    re.push_back(o.rot_error);
    t.push_back(o.seconds);
    succ += o.success;
    iters += o.iterations;
    dev += o.deviation;
  }
  std::sort(t.begin(), t.end());
  const double n = static_cast<double>(all.size());
  state.counters["problems"] = kProblems;
  state.counters["tol"] = tol;
  state.counters["success_rate"] = succ / n;
  state.counters["reported_success_rate"] = reported / n;
  std::sort(pe.begin(), pe.end());
  std::sort(re.begin(), re.end());
  state.counters["median_pos_error"] = pe[pe.size() / 2];
  state.counters["median_rot_error"] = re[re.size() / 2];
  state.counters["median_us"] = 1e6 * t[t.size() / 2];
  state.counters["p95_us"] = 1e6 * t[static_cast<size_t>(0.95 * (t.size() - 1))];
  state.counters["mean_us"] = 1e6 * [&] { double s = 0; for (double x : t) s += x; return s / n; }();
  state.counters["mean_iterations"] = iters / n;
  state.counters["mean_deviation_rad"] = dev / n;
}

void Ours(benchmark::State& state, bool weighted, double tol) {
  const Chain& c = Module();
  const std::vector<WlnProblem>& probs = Problems();
  WlnParams params;
  params.tol_pos = params.tol_rot = tol;
  params.max_iterations = kMaxIter;
  params.weighted = weighted;
  WlnSolver solver(c);
  std::vector<Outcome> all;
  all.reserve(kProblems * 64);
  ModuleVector q(c.joints());
  for (auto _ : state) {
    for (const WlnProblem& p : probs) {
      q = p.q_fit;
      const auto t0 = std::chrono::steady_clock::now();
      const WlnResult r = solver.Solve(c, p.target, params, p.q_fit.data(), q.data());
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      benchmark::DoNotOptimize(q.data());
      all.push_back(Judge(c, p, q.data(), s, r.iterations, r.status == SolveStatus::kConverged, tol));  // timed by hand above
    }
  }
  Report(state, all, tol);
}

void Kdl(benchmark::State& state, bool weighted, double tol) {
  const Chain& c = Module();
  const std::vector<WlnProblem>& probs = Problems();
  const KDL::Chain kc = ToKdl(c);
  const unsigned n = kc.getNrOfJoints();
  KDL::JntArray qmin(n), qmax(n), q0(n), q(n);
  for (unsigned i = 0; i < n; ++i) {
    qmin(i) = c.lower(i);
    qmax(i) = c.upper(i);
  }
  // the chains agree: KDL's FK of a problem's start equals ours
  {
    KDL::ChainFkSolverPos_recursive fk(kc);
    KDL::Frame f;
    for (unsigned i = 0; i < n; ++i) q0(i) = probs[0].q_fit(i);
    fk.JntToCart(q0, f);
    ChainData data(c);
    ForwardKinematics(c, Pose(), probs[0].q_fit.data(), &data);
    const Eigen::Vector3d& p = data.frames[n].p;
    if (std::abs(f.p.x() - p.x()) + std::abs(f.p.y() - p.y()) + std::abs(f.p.z() - p.z()) > 1e-9)
      throw std::runtime_error("KDL chain disagrees with hyperfit's forward kinematics");
  }
  CountingFk fk(kc);
  Eq7Wdls vel(kc, weighted);
  // NR_JL stops when every twist component is within eps: eps = tol / sqrt(3) makes that imply
  // |position error| <= tol and orientation angle <= tol (the success test of both)
  // (KDL's diff() reads rotations below about KDL::epsilon = 1e-6 as none: Rotation::GetRotAngle
  // treats a nearly symmetric matrix as the identity, so at tol 1e-9 KDL may stop early)
  KDL::ChainIkSolverPos_NR_JL ik(kc, qmin, qmax, fk, vel, kMaxIter, tol / std::sqrt(3.0));
  std::vector<Outcome> all;
  all.reserve(kProblems * 64);
  for (auto _ : state) {
    for (const WlnProblem& p : probs) {
      for (unsigned i = 0; i < n; ++i) q0(i) = p.q_fit(i);
      const KDL::Frame target = ToKdl(p.target);
      vel.Reset(p.q_fit.data());
      const long calls0 = fk.calls;
      const auto t0 = std::chrono::steady_clock::now();
      const int rc = ik.CartToJnt(q0, target, q);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      benchmark::DoNotOptimize(q.data.data());
      const int iters = rc >= 0 ? static_cast<int>(fk.calls - calls0 - 1) : kMaxIter;
      all.push_back(Judge(c, p, q.data.data(), s, iters, rc >= 0, tol));  // timed by hand above
    }
  }
  Report(state, all, tol);
}

}  // namespace

void RegisterWlnBenchmarks() {
  for (double tol : {1e-9, 1e-6}) {
    const std::string t = tol < 1e-7 ? "/tol:1e-9" : "/tol:1e-6";
    for (bool w : {true, false}) {
      const std::string suffix = (w ? "eq7_weights" : "identity_weights") + t;
      benchmark::RegisterBenchmark(("wln/ours/" + suffix).c_str(), [=](benchmark::State& s) { Ours(s, w, tol); })
          ->Unit(benchmark::kMillisecond)
          ->MinTime(0.5);
      benchmark::RegisterBenchmark(("wln/kdl/" + suffix).c_str(), [=](benchmark::State& s) { Kdl(s, w, tol); })
          ->Unit(benchmark::kMillisecond)
          ->MinTime(0.5);
    }
  }
}

}  // namespace hyperfit::bench
